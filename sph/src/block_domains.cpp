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
  dd_->drop_signals();  // every step starts afresh at the next big step
  // The next time-step and the big step's accretions and ejections, one call.
  std::vector<double> v = {dt_next_, static_cast<double>(counts_.accreted - before.accreted),
                           static_cast<double>(counts_.ejected - before.ejected)};
  dd_->reduce_all(v, 1);
  dt_next_ = v[0];
  counts_.accreted = before.accreted + static_cast<std::uint64_t>(v[1]);
  counts_.ejected = before.ejected + static_cast<std::uint64_t>(v[2]);
}

// The positions of the particles near the injectors, as the injectors' test
// reads them (inject_block, from every process's).
std::vector<double> Simulation::injector_positions(std::uint64_t now, double tick_dt) {
  std::vector<double> near;
  if (!injectors_.empty())
    for (std::size_t i : injector_neighbours(now, tick_dt)) near.insert(near.end(), {p_.x[i], p_.y[i], p_.z[i]});
  return near;
}

// Those and the active particles' positions (here and those woken) to every
// process in one gather.
void Simulation::gather_substep(const std::vector<double>& near, const ActiveSet& ending,
                                const std::vector<std::size_t>& woken) {
  ActiveSet active = ending;
  active.insert(active.end(), woken.begin(), woken.end());
  dd_->gather_substep(near, p_, active);
}

void Simulation::import_ghosts(std::uint64_t now, double tick_dt, int rings) {
  SubstepState& b = sub_;
  const int me = dd_->rank();
  std::vector<std::vector<std::size_t>> exports(dd_->size());
  const auto& order = grid_.cell_order();
  for (int r = 0; r < dd_->size(); ++r) {
    if (r == me) continue;
    next_stamp(b.cell_mark, b.mark);  // a new destination: the cells marked afresh
    const std::vector<double>& at = dd_->active_at(r);
    for (std::size_t k = 0; k < at.size(); k += 3)
      grid_.for_each_cell_around(at[k], at[k + 1], at[k + 2], rings, [&](std::size_t c) {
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
