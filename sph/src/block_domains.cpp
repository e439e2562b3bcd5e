// Block steps on domains ([time] block_domains, under mpirun; fixed h): each
// process holds the particles of its domain alone, and at each substep
// imports as ghosts the others' particles that its active particles read.
//
// At a big step's start the particles go to their owners (the Morton domains
// of domain_decomposition.cpp, rebalanced by cost) and the array is reordered
// as on one process; they stay with that owner to the big step's end,
// wherever they move. Within it every process takes every substep (the next
// one is the all-reduced earliest step end). A substep's active particles are
// a process's own whose steps end; their positions go to every process, and
// each sends back its particles binned in the grid cells around them (the
// cells a single process would touch: their neighbours, and the neighbours'
// neighbours under the in-step viscosity), positions, velocities and energies
// predicted at the substep's time. The density pass then runs on the active
// particles, the new densities of those that are ghosts elsewhere are sent
// there, the force pass runs, and the ghosts' limiter signals go back to their
// owners (the minimum). Accretion and ejection are tested by the owner at the
// step's end; every process tests the injectors against every process's
// particles near them (all gathered), and the owner of the injector's place
// makes the particle. The counts are summed at the big step's end and the
// clamps when the particles are gathered.
//
// The answers are those of one process to round-off, not bit for bit: each
// process bins its own particles and the ghosts in grids of its own, so a
// particle's neighbour sums are added in another order (docs/performance.md).
#include <algorithm>

#include "domain_decomposition.hpp"
#include "sphdisc/simulation.hpp"

namespace sphdisc {

void Simulation::begin_big_step_on_domains() {
  const bool reorder = scene_.reorder_every > 0 && steps_ % scene_.reorder_every == 0;
  dd_->exchange(p_, hydro_.support_radius(), 0, reorder, grid_);  // a halo only for the reorder
  dd_->drop_halo(p_);
}

void Simulation::end_big_step_on_domains(const BoundaryCounts& before) {
  counts_.accreted = before.accreted + dd_->sum_all(counts_.accreted - before.accreted);
  counts_.ejected = before.ejected + dd_->sum_all(counts_.ejected - before.ejected);
  dt_next_ = dd_->min_all(dt_next_);
}

void Simulation::import_ghosts(std::uint64_t now, double tick_dt, const ActiveSet& active, int rings) {
  SubstepState& b = sub_;
  const int me = dd_->rank();
  std::vector<double> mine;
  mine.reserve(4 * active.size());
  for (std::size_t i : active) mine.insert(mine.end(), {p_.x[i], p_.y[i], p_.z[i], static_cast<double>(me)});
  const std::vector<double> all = dd_->all_gather(mine);
  std::vector<std::vector<std::size_t>> exports(dd_->size());
  const auto& order = grid_.cell_order();
  int last = -1;
  for (std::size_t k = 0; k < all.size(); k += 4) {
    const int r = static_cast<int>(all[k + 3]);
    if (r == me) continue;
    if (r != last) {  // a new destination: the cells marked afresh
      last = r;
      if (++b.mark == 0) {
        std::fill(b.cell_mark.begin(), b.cell_mark.end(), 0u);
        b.mark = 1;
      }
    }
    grid_.for_each_cell_around(all[k], all[k + 1], all[k + 2], rings, [&](std::size_t c) {
      if (b.cell_mark[c] == b.mark) return;
      b.cell_mark[c] = b.mark;
      for (std::size_t s = grid_.cell_begin(c); s < grid_.cell_end(c); ++s)
        if (!b.gone[order[s]]) exports[r].push_back(order[s]);
    });
  }
  const bool periodic = domain_.periodic[0] || domain_.periodic[1] || domain_.periodic[2];
  for (const auto& e : exports)
    for (std::size_t i : e) predict_one(i, now, tick_dt, periodic, true);
  const std::size_t own = p_.size();
  dd_->import_ghosts(p_, exports, now);
  std::vector<std::size_t> subset = b.touched;
  for (std::size_t g = own; g < p_.size(); ++g) subset.push_back(g);
  ghost_grid_.build(p_, hydro_.support_radius(), domain_, &subset, 0.0);
}

}  // namespace sphdisc
