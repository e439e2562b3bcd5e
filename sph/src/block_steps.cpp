// Individual block time-steps ([time] stepping = "block"), as Phantom and
// GADGET use them: each particle steps with the largest power-of-two fraction
// of the big step that its own limit allows, so the inner disc (orbits ~100x
// faster than the outer disc and the stream) does not set the pace for all.
//
// Each particle runs its own kick-drift-kick: a half kick when its step starts,
// a drift with its half-step velocity, and forces plus the closing half kick
// when its step ends. Between, its velocity and energy are predicted linearly
// from the step's midpoint for the neighbours that need them; its density and
// pressure are those of its last force time.
//
// A substep costs what it moves (fixed h): a particle's position is x0 + (t -
// t_start) vh from its position x0 at its step's start, evaluated only for the
// particles a substep touches (those whose step ends, the particles in the
// grid cells around them, and those around the injectors), so its value does
// not depend on when or how often it was asked. The neighbour grid is kept
// across substeps with cells wider than the kernel support by a margin, and
// rebuilt (all positions evaluated) only when a bound on the largest
// displacement since the build exceeds the margin, when particles were
// injected, and at each big step's start: the searches are exact meanwhile
// (NeighbourGrid::build). A particle whose step ends is moved, at the start
// of that substep, to the cell it is in then (NeighbourGrid::rebin; a full
// cell borrows room from the cells after it), so the bound is kept per level
// of the hierarchy (all steps of a level start and end together): for each
// level its largest |vh| times the time its current step has run since the
// particle was binned, none for the levels ending now (plus what a wake-up
// moved a particle). Accretion and ejection are tested when a particle's step
// ends, as in codes with individual steps (e.g. Phantom,
// GADGET): an accreted or ejected particle is parked far away (no search
// finds it) and removed at the end of the big step. With adaptive h (its own
// neighbour levels, built on all positions) every substep evaluates all.
// Steps are counted in integer ticks (2^30 per big step), so the block
// hierarchy is exact; a particle may lengthen its step only where the new step
// is aligned on the hierarchy.
//
// The time-step limiter ([time] limiter, on by default) keeps a particle on a
// long step from missing a shock that its neighbours on short steps carry in:
// - no step starts longer than kLimiterRatio times the shortest step among the
//   particle's neighbours at its force time (Saitoh & Makino 2009, ApJ 697, L99);
// - a particle whose pair signal speed with an active neighbour asks for a
//   step kLimiterRatio times shorter than the one it is on is woken at the next
//   substep (Durier & Dalla Vecchia 2012, MNRAS 419, 465): the part of its
//   opening half kick that belongs to the time not yet elapsed is undone, its
//   drift is redone with the corrected half-step velocity, and the step ends
//   now, so that it gets forces, the closing half kick of the elapsed time and
//   a new, shorter step. The step is then an ordinary kick-drift-kick of the
//   elapsed time: no energy is created or lost by the wake-up itself.
// The force passes gather both (LimiterGather in hydro_terms.hpp), so the limiter
// adds no neighbour loop.
#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <omp.h>

#include "domain_decomposition.hpp"
#include "half_kick.hpp"
#include "parallel_filter.hpp"
#include "team.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/simulation.hpp"

namespace sphdisc {
namespace {

constexpr std::uint64_t kTicks = std::uint64_t{1} << 30;
constexpr int kLevels = 31;  // step lengths 2^0 .. 2^30 ticks
// Saitoh & Makino (2009) find a ratio of 4 between neighbours' steps enough
// for strong shocks; Durier & Dalla Vecchia (2012) wake at the same ratio.
constexpr std::uint64_t kLimiterRatio = 4;
constexpr double kNoSignal = std::numeric_limits<double>::max();
// The substep grid's cells are (1 + kMargin) supports wide: wider cells mean
// more candidates per search, a narrower margin more rebuilds (measured in
// docs/performance.md).
constexpr double kMargin = 0.5;
// Where a particle removed within a big step waits for its removal: no search
// from a real particle reaches it.
constexpr double kGone = 1e30;
// Loops over fewer particles than this run on one thread: a few memory
// passes over a handful of particles cost less than handing them to the
// team. Where each loop opens a parallel region (~3 us, and ~70 us for the
// first after a serial stretch, docs/performance.md) that is 2048 particles;
// on a team held for the big step (hold_team: a loop costs a few cache
// lines) 128, where a substep is ~200 us of work (the default scene's census).
constexpr std::size_t kTeamFromRegions = 2048, kTeamFromHeld = 128;
std::size_t team_from() { return team_held() ? kTeamFromHeld : kTeamFromRegions; }
// A substep's passes over every particle (the list of those due, a grid
// build) run on the team only in runs of at least this many particles: such
// a pass costs about a nanosecond per particle.
constexpr std::size_t kTeamForAllFrom = 16384;
// A substep lists the particles it touches by one pass over all particles,
// not by the touched cells' slots, where at least 1/kTouchedByPass of the
// particles are due (the touched cells then hold most of them).
constexpr std::size_t kTouchedByPass = 16;

// The team of the calling thread's parallel regions in a part of a block step
// (omp_set_num_threads; no result depends on it): a substep whose work is a
// few particles runs all its loops, the hydro passes' included, on one
// thread, as its parallel regions would cost more than their work (half the
// default scene's substeps move fewer than 16 particles), and so does a
// whole big step of a small run that TeamChoice puts on one thread. Restored
// when the block step ends, also on a throw.
class TeamSize {
 public:
  void use(std::size_t particles) const { omp_set_num_threads(particles >= team_from() ? all_ : 1); }
  // A held team (hold_team) takes a pass over all particles as cheaply as one over those due.
  void use_for_all(std::size_t n) const {
    omp_set_num_threads(n >= (team_held() ? kTeamFromHeld : kTeamForAllFrom) ? all_ : 1);
  }
  void all() const { omp_set_num_threads(all_); }
  void one() const { omp_set_num_threads(1); }
  TeamSize(const TeamSize&) = delete;
  TeamSize& operator=(const TeamSize&) = delete;
  TeamSize() = default;
  ~TeamSize() { omp_set_num_threads(all_); }

 private:
  const int all_ = omp_get_max_threads();
};

// SPHDISC_HOLD_TEAM=1 (or 0) in the environment: a small run's block steps
// hold the team at every big step (or never) instead of choosing by their
// times (TeamChoice), for tests and timings of one way. -1: not set.
int forced_team() {
  static const int forced = [] {
    const char* v = std::getenv("SPHDISC_HOLD_TEAM");
    return v && (v[0] == '0' || v[0] == '1') && v[1] == '\0' ? v[0] - '0' : -1;
  }();
  return forced;
}

// The longest power-of-two step (ticks) that starts at `now` on the hierarchy,
// ends by the end of the big step and does not exceed dt_limit.
std::uint64_t block_length(double dt_limit, double tick_dt, std::uint64_t now) {
  std::uint64_t len = now == 0 ? kTicks : (now & (~now + 1));  // alignment of `now`
  while (len > 1 && static_cast<double>(len) * tick_dt > dt_limit) len >>= 1;
  return len;
}

}  // namespace

// Positions at `now` of the particles in `which` (all when nullptr) that are
// still in the run.
void Simulation::drift_to(std::uint64_t now, double tick_dt, const std::vector<std::size_t>* which) {
  auto& p = p_;
  SubstepState& b = sub_;
  const std::size_t m = which ? which->size() : p.size();
  const bool periodic = domain_.periodic[0] || domain_.periodic[1] || domain_.periodic[2];
  particle_drifts_ += m;
  auto one = [&](std::size_t k) {
    const std::size_t i = which ? (*which)[k] : k;
    if (!b.gone[i]) drift_one(i, now, tick_dt, periodic);
  };
  team_for(m, one, 0, team_from());
}

void Simulation::drift_one(std::size_t i, std::uint64_t now, double tick_dt, bool periodic) {
  auto& p = p_;
  const SubstepState& b = sub_;
  const double t = static_cast<double>(now - p.tick_start[i]) * tick_dt;
  double r[3] = {b.x0[i] + t * p.vhx[i], b.y0[i] + t * p.vhy[i], b.z0[i] + t * p.vhz[i]};
  if (periodic)
    for (int d = 0; d < 3; ++d)
      if (domain_.periodic[d]) {
        const double lo = domain_.box_min[d], len = domain_.box_max[d] - domain_.box_min[d];
        r[d] -= len * std::floor((r[d] - lo) / len);
      }
  p.x[i] = r[0];
  p.y[i] = r[1];
  p.z[i] = r[2];
}

namespace {
// |(x, y, z) - r_binned| of binned particle i (minimum image along periodic
// axes), r_binned the grid's single-precision copy of where it was binned.
double from_binned(const NeighbourGrid& g, const Domain& d, std::size_t i, double x, double y, double z) {
  double r[3];
  g.binned_position(i, r);
  r[0] = x - r[0];
  r[1] = y - r[1];
  r[2] = z - r[2];
  for (int k = 0; k < 3; ++k)
    if (d.periodic[k]) {
      const double len = d.box_max[k] - d.box_min[k];
      r[k] -= len * std::round(r[k] / len);
    }
  return std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}
// An upper bound on |r_now - r_binned| of binned particle i, with what the
// binned copy's rounding can hide.
double moved(const Particles& p, const NeighbourGrid& g, const Domain& d, std::size_t i) {
  return from_binned(g, d, i, p.x[i], p.y[i], p.z[i]) + g.binned_rounding();
}
// |v_half|^2: the census keeps each level's largest, and its square root
// once (the root of the largest is the largest root: sqrt is monotonic and
// correctly rounded).
double speed_squared(const Particles& p, std::size_t i) {
  return p.vhx[i] * p.vhx[i] + p.vhy[i] * p.vhy[i] + p.vhz[i] * p.vhz[i];
}
}  // namespace

// All positions at `now`, the grid binned on them, and the displacement
// bookkeeping restarted. One pass over the particles evaluates the
// positions, keeps them as the binned ones, takes the grid's bounds (those
// NeighbourGrid::build would measure: a minimum and a maximum, exact in any
// order) and each level's census.
void Simulation::rebuild_substep_grid(std::uint64_t now, double tick_dt) {
  auto& p = p_;
  SubstepState& b = sub_;
  const std::size_t n = p.size();
  const bool periodic = domain_.periodic[0] || domain_.periodic[1] || domain_.periodic[2];
  particle_drifts_ += n;
  constexpr double kBig = std::numeric_limits<double>::max();
  double lo[3] = {kBig, kBig, kBig}, hi[3] = {-kBig, -kBig, -kBig};
  std::uint64_t count[kLevels] = {};
  double fastest[kLevels] = {};  // the largest |vh|^2 on each level
  std::size_t live_n = 0;
  // The particles still in the run, where some are gone (in index order).
  std::vector<std::size_t>& live_list = b.live;
  live_list.clear();
  auto bin = [&](std::size_t i, double* mins, double* maxs, std::uint64_t* c, double* v, std::size_t& live) {
    if (!b.gone[i]) drift_one(i, now, tick_dt, periodic);
    if (b.gone[i]) return;
    const double x = p.x[i], y = p.y[i], z = p.z[i];
    ++live;
    mins[0] = std::min(mins[0], x);
    mins[1] = std::min(mins[1], y);
    mins[2] = std::min(mins[2], z);
    maxs[0] = std::max(maxs[0], x);
    maxs[1] = std::max(maxs[1], y);
    maxs[2] = std::max(maxs[2], z);
    const int L = b.level[i];
    if (L < 0) return;
    ++c[L];
    v[L] = std::max(v[L], speed_squared(p, i));
  };
  if (team_runs(n, team_from())) {  // a region costs its futex call even for a team of one (team.hpp)
    // Each thread's bounds, census and count (minima, maxima and sums of
    // integers: exact in any order), as a team_for so that a held team
    // (hold_team) takes it too.
    struct Part {
      double lo[3] = {kBig, kBig, kBig}, hi[3] = {-kBig, -kBig, -kBig};
      std::uint64_t count[kLevels] = {};
      double fastest[kLevels] = {};
      std::size_t live = 0;
    };
    PerThread<Part> part;
    team_for(n, [&](std::size_t i) {
      Part& q = part.mine();
      bin(i, q.lo, q.hi, q.count, q.fastest, q.live);
    });
    part.each([&](const Part& q) {
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], q.lo[k]);
        hi[k] = std::max(hi[k], q.hi[k]);
      }
      for (int L = 0; L < kLevels; ++L) {
        count[L] += q.count[L];
        fastest[L] = std::max(fastest[L], q.fastest[L]);
      }
      live_n += q.live;
    });
    if (b.any_gone) parallel_filter(n, [&](std::size_t i) { return !b.gone[i]; }, live_list);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      bin(i, lo, hi, count, fastest, live_n);
      if (b.any_gone && !b.gone[i]) live_list.push_back(i);
    }
  }
  GridBounds bounds;
  bounds.n = live_n;
  for (int k = 0; k < 3; ++k) {
    bounds.lo[k] = live_n ? lo[k] : 0.0;
    bounds.hi[k] = live_n ? hi[k] : 0.0;
  }
  const double support = hydro_.support_radius();
  grid_.build(p, support, domain_, b.any_gone ? &live_list : nullptr, kMargin * support, &bounds);
  std::copy(count, count + kLevels, b.count);
  for (int L = 0; L < kLevels; ++L) {
    b.speed[L] = std::sqrt(fastest[L]);
    b.binned[L] = now;
  }
  b.shifted = 0;
  ++b.rebuilds;
  // The new grid's cells need no clearing of their marks (next_stamp).
  b.cell_mark.resize(grid_.cell_count(), 0);
  b.centre_mark.resize(grid_.cell_count(), 0);
  // The cells whose particles an injector's test can see: those around it
  // (the test radius h is within the support).
  b.injector_cells.clear();
  if (!injectors_.empty()) {
    next_stamp(b.cell_mark, b.mark);
    for (const Injector& inj : injectors_)
      grid_.for_each_cell_around(inj.position.x(), inj.position.y(), inj.position.z(), 1, [&](std::size_t c) {
        if (b.cell_mark[c] != b.mark) {
          b.cell_mark[c] = b.mark;
          b.injector_cells.push_back(c);
        }
      });
  }
}

// An upper bound on how far any particle in the run is from where the grid
// binned it, at `now` (see the top of this file).
double Simulation::substep_displacement_bound(std::uint64_t now, double tick_dt) const {
  const SubstepState& b = sub_;
  double d = 0;
  for (int L = 0; L < kLevels; ++L) {
    if (b.count[L] == 0) continue;
    // The current level-L steps started at the last multiple of 2^L before now.
    const std::uint64_t start = now == 0 ? 0 : ((now - 1) >> L) << L;
    const std::uint64_t from = std::max(start, b.binned[L]);
    if (now > from) d = std::max(d, b.speed[L] * static_cast<double>(now - from) * tick_dt);
  }
  return b.shifted + d;
}

// Every live particle's position at `now` (x0 + t vh, whether or not it was
// evaluated) within the displacement bound of where the grid binned it (the
// rounding of the binned copy allowed); std::logic_error naming the first
// that is not. O(N): for tests (SPHDISC_CHECK_SUBSTEP_BOUND).
void Simulation::check_substep_bound(std::uint64_t now, double tick_dt) const {
  const auto& p = p_;
  const SubstepState& b = sub_;
  const double bound = substep_displacement_bound(now, tick_dt) + grid_.binned_rounding();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (b.gone[i]) continue;
    const double t = static_cast<double>(now - p.tick_start[i]) * tick_dt;
    const double d = from_binned(grid_, domain_, i, b.x0[i] + t * p.vhx[i], b.y0[i] + t * p.vhy[i],
                                 b.z0[i] + t * p.vhz[i]);
    if (!(d <= bound * (1 + 1e-12))) {
      char what[160];
      std::snprintf(what, sizeof what, "block substep at tick %llu: particle %zu is %.6g from where the grid binned it, "
                    "beyond the bound %.6g", static_cast<unsigned long long>(now), i, d, bound);
      throw std::logic_error(what);
    }
  }
}

void Simulation::predict_one(std::size_t i, std::uint64_t now, double tick_dt, bool periodic, bool drift) {
  auto& p = p_;
  if (drift) drift_one(i, now, tick_dt, periodic);
  const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
  double vx = p.vhx[i], vy = p.vhy[i], vz = p.vhz[i];
  double e = half;  // time since the midpoint
  if (p.tick_start[i] + p.tick_length[i] == now) {
    half_kick(half, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);
  } else {
    e = static_cast<double>(now - p.tick_start[i]) * tick_dt - half;
    double ax = p.ax[i], ay = p.ay[i];
    if (coriolis_) {
      ax += 2.0 * vy;
      ay -= 2.0 * vx;
    }
    vx += e * ax;
    vy += e * ay;
    vz += e * p.az[i];
  }
  p.vx[i] = vx;
  p.vy[i] = vy;
  p.vz[i] = vz;
  p.internal_energy[i] = std::max(p.u_half[i] + e * p.du_dt[i], 1e-3 * p.u_half[i]);
}

// The particles that may lie within h of an injector at `now`, there.
std::vector<std::size_t> Simulation::injector_neighbours(std::uint64_t now, double tick_dt) {
  auto& p = p_;
  const SubstepState& b = sub_;
  std::vector<std::size_t> near;
  if (hydro_.adaptive_h()) {
    const Vec3 l1(binary_.l1(), 0, 0);
    double reach = 0;
    for (const Injector& inj : injectors_) reach = std::max(reach, (inj.position - l1).norm());
    reach += 1.01 * scene_.h;
    parallel_filter(p.size(), [&](std::size_t i) {
      return !b.gone[i] && (Vec3(p.x[i], p.y[i], p.z[i]) - l1).squaredNorm() < reach * reach;
    }, near);
  } else {
    const auto& order = grid_.cell_order();
    for (std::size_t c : b.injector_cells)
      for (std::size_t s = grid_.cell_begin(c); s < grid_.cell_end(c); ++s)
        if (!b.gone[order[s]]) near.push_back(order[s]);
    drift_to(now, tick_dt, &near);
  }
  return near;
}

// The injectors' test (Sect. 3) at `now`: a particle is made at an injector
// with no particle within h of it.
void Simulation::inject_block(std::uint64_t now, double tick_dt, std::vector<std::size_t>& injected) {
  auto& p = p_;
  SubstepState& b = sub_;
  // On domains every process tests every process's near particles (x, y, z,
  // gathered by gather_substep) and so decides alike; the owner of the
  // injector's place makes the particle.
  std::vector<std::size_t> near;
  std::vector<double> at;
  if (dd_) at = dd_->near_all();
  else near = injector_neighbours(now, tick_dt);
  const double h2 = scene_.h * scene_.h;
  for (const Injector& inj : injectors_) {
    bool free = true;
    if (!dd_)
      for (std::size_t i : near)
        if ((Vec3(p.x[i], p.y[i], p.z[i]) - inj.position).squaredNorm() < h2) {
          free = false;
          break;
        }
    for (std::size_t k = 0; k < at.size(); k += 3)
      if ((Vec3(at[k], at[k + 1], at[k + 2]) - inj.position).squaredNorm() < h2) {
        free = false;
        break;
      }
    if (!free) continue;
    ++counts_.injected;
    if (dd_) {
      at.insert(at.end(), {inj.position.x(), inj.position.y(), inj.position.z()});
      dd_->add_injected(inj.position.x(), inj.position.y(), inj.position.z());  // active at its owner
      if (!dd_->owns(inj.position.x(), inj.position.y(), inj.position.z())) {
        ++next_id_;
        continue;
      }
    }
    const std::size_t k = p.append();
    p.x[k] = inj.position.x();
    p.y[k] = inj.position.y();
    p.z[k] = inj.position.z();
    p.vx[k] = inj.velocity.x();
    p.vy[k] = inj.velocity.y();
    p.vz[k] = inj.velocity.z();
    p.mass[k] = particle_mass_;
    p.internal_energy[k] = u_injection_;
    p.vhx[k] = p.vx[k];
    p.vhy[k] = p.vy[k];
    p.vhz[k] = p.vz[k];
    p.u_half[k] = u_injection_;
    p.smoothing_length[k] = scene_.h;
    p.id[k] = next_id_++;
    p.order_key[k] = injected_order(p.id[k]);
    p.tick_start[k] = now;  // a step of length 0: it ends now
    b.end_zeros.push_back(static_cast<signed char>(std::countr_zero(now)));
    b.x0.push_back(p.x[k]);
    b.y0.push_back(p.y[k]);
    b.z0.push_back(p.z[k]);
    b.gone.push_back(0);
    b.level.push_back(-1);
    if (!dd_) near.push_back(k);
    injected.push_back(k);
  }
}

// The wake-up of the limiter (see the top of this file). A woken particle i
// started at s with length L and opening half kick L/2 a; now, tau = now - s
// later, its step becomes one of length tau: v(s) is recovered by the inverse
// half kick (the implicit Coriolis map with -L/2 is the exact inverse), the
// opening kick redone with tau/2, and the drift of tau redone with the new
// half-step velocity. Only particles that a force evaluation since their step
// started could signal are candidates (all when nullptr).
void Simulation::wake_up(std::uint64_t now, double tick_dt, const std::vector<std::size_t>& candidates,
                         std::vector<std::size_t>& woken) {
  auto& p = p_;
  SubstepState& b = sub_;
  const std::size_t m = candidates.size();
  const double ratio = static_cast<double>(kLimiterRatio);
  std::vector<char> wake(m, 0);
  auto one = [&](std::size_t k) {
    const std::size_t i = candidates[k];
    if (b.gone[i]) return;
    const std::uint64_t len = p.tick_length[i], start = p.tick_start[i];
    if (len == 0 || start + len <= now) return;
    if (!(static_cast<double>(len) * tick_dt > ratio * p.dt_signal[i])) return;
    const std::uint64_t tau = now - start;
    const double half_old = 0.5 * static_cast<double>(len) * tick_dt;
    const double half_new = 0.5 * static_cast<double>(tau) * tick_dt;
    double vx = p.vhx[i], vy = p.vhy[i], vz = p.vhz[i];
    half_kick(-half_old, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);  // v(s)
    half_kick(half_new, coriolis_, p.ax[i], p.ay[i], p.az[i], vx, vy, vz);
    p.vhx[i] = vx;
    p.vhy[i] = vy;
    p.vhz[i] = vz;
    p.u_half[i] -= (half_old - half_new) * p.du_dt[i];
    p.tick_length[i] = tau;
    b.end_zeros[i] = static_cast<signed char>(std::countr_zero(now));
    wake[k] = 1;
  };
  team_for(m, one, 0, team_from());
  const std::size_t first = woken.size();
  for (std::size_t k = 0; k < m; ++k)
    if (wake[k]) woken.push_back(candidates[k]);
  clamps_.limiter_wakeups += woken.size() - first;
}

double Simulation::step_block(double t_stop) {
  const double big = std::min(scene_.max_dt, t_stop - time_);
  if (!(big > 0)) throw RuntimeError("time-step collapsed to " + std::to_string(big) + " at t = " + std::to_string(time_));
  const double tick_dt = big / static_cast<double>(kTicks);
  auto& p = p_;
  SubstepState& b = sub_;
  // A small run (fixed h, one process: the substeps' loops go to a team held
  // for the big step, below). The held team pays where handing a loop and a
  // cache line to the other core is cheap; on a host where it is not, one
  // thread alone is faster (docs/performance.md). No result depends on which
  // (team.hpp), so each big step, all of it, takes the way measured faster
  // (TeamChoice).
  const bool small = !hydro_.adaptive_h() && !dd_ && p.size() < kTeamForAllFrom && omp_get_max_threads() > 1;
  const int forced = forced_team();
  const bool alone = small && !(forced >= 0 ? forced == 1 : b.team_choice.hold());
  const TeamSize whole_step;
  if (alone) whole_step.one();
  const std::uint64_t updates_before = particle_updates_;
  const auto t0 = std::chrono::steady_clock::now();
  // Split viscosity: P(big/2) on all particles at both synchronisation points
  // of the big step (super_time_stepping.cpp).
  viscous_substep(0.5 * big);
  const BoundaryCounts before = counts_;
  if (dd_) {
    begin_big_step_on_domains();  // with the reorder
  } else if (scene_.reorder_every > 0 && steps_ % scene_.reorder_every == 0 && p.size() > 1) {
    grid_.build(p, hydro_.support_radius(), domain_);
    assign_cell_order(grid_, p);  // the array's order as its keys (gathered outputs on domains)
    p.permute(grid_.cell_order());
  }
  const bool limiter = scene_.step_limiter;
  // The force passes push only the signals that wake (wake_up's test).
  if (limiter) hydro_.set_limiter_clock(tick_dt, static_cast<double>(kLimiterRatio));
  // Fixed h: substeps touch only the particles they move (top of this file).
  const bool local = !hydro_.adaptive_h();
  // The particles whose velocities and positions an active particle's forces
  // read: its neighbours, and under the in-step physical viscosity also their
  // neighbours (the stresses of Eqs. 16-19).
  const HydroConfig& hc = hydro_.config();
  const int rings = hc.physical_viscosity && !hc.viscous_split ? 2 : 1;
  const double margin = kMargin * hydro_.support_radius();
  // SPHDISC_CHECK_SUBSTEP_BOUND=1: every substep checks that no particle is
  // further from where the grid binned it than the searches reach (tests).
  const bool check_bound = local && std::getenv("SPHDISC_CHECK_SUBSTEP_BOUND") != nullptr;
  const bool central = scene_.frame != Frame::kNone;
  const double r_acc2 = scene_.accretion_radius() * scene_.accretion_radius();
  const double r_out2 = scene_.outer_radius * scene_.outer_radius;

  const std::size_t n_start = p.size();
  b.x0.resize(n_start);
  b.y0.resize(n_start);
  b.z0.resize(n_start);
  b.gone.assign(n_start, 0);
  b.level.assign(n_start, -1);
  b.end_zeros.assign(n_start, -1);
  b.any_gone = false;
  b.touched.clear();
  // Everyone starts a step now (synchronised).
  auto start_step = [&](std::size_t i, std::uint64_t now) {
    p.tick_start[i] = now;
    std::uint64_t len = block_length(p.dt_limit[i], tick_dt, now);
    // A shorter power of two stays aligned on the hierarchy.
    if (limiter && p.tick_neighbour[i] > 0 && p.tick_neighbour[i] <= kTicks / kLimiterRatio)
      len = std::min(len, kLimiterRatio * p.tick_neighbour[i]);
    // A particle with no neighbour at its force time (tick_neighbour 0) has a
    // Courant limit of its own sound speed alone, and gas on steps as long
    // as its own sees it only when one of them ends: it could cross into that
    // gas unseen and take the force of a deep overlap over its whole closing
    // half kick. Its step is bounded by the time to cross C h at its speed, so
    // it meets gas at the edge of its support (docs/verification.md,
    // "Ejections under block steps").
    if (limiter && p.tick_neighbour[i] == 0) {
      const double speed = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      if (speed > 0) len = std::min(len, block_length(scene_.courant * p.smoothing_length[i] / speed, tick_dt, now));
    }
    p.tick_length[i] = len;
    b.end_zeros[i] = static_cast<signed char>(std::countr_zero(now + len));
    b.level[i] = static_cast<signed char>(std::bit_width(len) - 1);
    p.dt_signal[i] = kNoSignal;  // its own forces now cover its neighbours' signals
    const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
    p.vhx[i] = p.vx[i];
    p.vhy[i] = p.vy[i];
    p.vhz[i] = p.vz[i];
    half_kick(half, coriolis_, p.ax[i], p.ay[i], p.az[i], p.vhx[i], p.vhy[i], p.vhz[i]);
    p.u_half[i] = p.internal_energy[i] + half * p.du_dt[i];
    b.x0[i] = p.x[i];
    b.y0[i] = p.y[i];
    b.z0[i] = p.z[i];
  };
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n_start; ++i) start_step(i, 0);
  if (local) rebuild_substep_grid(0, tick_dt);

  ActiveSet ending;
  std::vector<std::size_t> injected, woken;
  std::uint64_t now = 0;
  // Fixed h on few particles: the substeps' loops, most of them over a few
  // hundred particles due, go to a team held for the big step (team.hpp).
  // Larger runs' passes over all particles open regions of their own.
  auto substeps = [&] {
    const TeamSize team;
    const bool periodic = domain_.periodic[0] || domain_.periodic[1] || domain_.periodic[2];
    std::vector<char> fate;  // of the particles due (accretion, ejection)
    std::vector<std::size_t> cell_now;  // of the particles due
    while (now < kTicks) {
      team.use_for_all(p.size());
      std::uint64_t next = kTicks;
      if (local) {
        // Every level-L step ends on a multiple of 2^L: the shortest level ends first.
        for (int L = 0; L < kLevels; ++L)
          if (b.count[L] > 0) {
            next = ((now >> L) + 1) << L;
            break;
          }
      } else {
        const std::size_t n0 = p.size();
  #pragma omp parallel for reduction(min : next) schedule(static)
        for (std::size_t i = 0; i < n0; ++i)
          if (!b.gone[i]) next = std::min(next, p.tick_start[i] + p.tick_length[i]);
      }
      if (dd_) next = dd_->next_substep(next, p, b.touched);  // with the last substep's signals (block_domains.cpp)
      now = std::min(next, kTicks);
      if (!local) drift_to(now, tick_dt, nullptr);
      // A step ends at `now` only where its end has as many trailing zero bits:
      // the bytes tested first (a word at a time), the ticks (16 bytes a
      // particle) only then.
      const signed char due = static_cast<signed char>(std::countr_zero(now));
      parallel_filter(b.end_zeros.data(), due, p.size(), [&](std::size_t i) {
        return !b.gone[i] && p.tick_start[i] + p.tick_length[i] == now;
      }, ending);
      // Accreted (1), ejected (2) or neither (0) at the end of its step.
      auto fate_of = [&](std::size_t i) -> char {
        const double r2 = p.x[i] * p.x[i] + p.y[i] * p.y[i] + p.z[i] * p.z[i];
        return r2 < r_acc2 ? 1 : r2 > r_out2 ? 2 : 0;
      };
      if (local) {
        // Each particle due drifted and tested by its owner (drift_to's
        // loop), so that the serial test below reads one byte per particle,
        // not the positions the other core wrote.
        const OwnedByIndex owned(ending, p.size());
        particle_drifts_ += ending.size();
        fate.resize(ending.size());
        team_for(ending.size(), [&](std::size_t k) {
          const std::size_t i = ending[k];
          drift_one(i, now, tick_dt, periodic);
          fate[k] = central ? fate_of(i) : 0;
        }, 0, team_from());
      }
      // Accretion and ejection at the end of a particle's step.
      if (central) {
        std::size_t kept = 0;
        for (std::size_t k = 0; k < ending.size(); ++k) {
          const std::size_t i = ending[k];
          const char f = local ? fate[k] : fate_of(i);
          if (f == 0) {
            ending[kept++] = i;
            continue;
          }
          ++(f == 1 ? counts_.accreted : counts_.ejected);
          b.gone[i] = 1;
          b.end_zeros[i] = -1;
          b.any_gone = true;
          if (b.level[i] >= 0) --b.count[b.level[i]];
          b.level[i] = -1;
          p.x[i] = p.y[i] = p.z[i] = kGone;
        }
        ending.resize(kept);
        if (!local && b.any_gone) {
          // Adaptive h bins all particles every substep: removed at once.
          std::vector<char> keep(p.size());
          for (std::size_t i = 0; i < p.size(); ++i) keep[i] = !b.gone[i];
          p.compact(keep);
          std::size_t k = 0;
          for (std::size_t i = 0; i < keep.size(); ++i)
            if (keep[i]) {
              b.x0[k] = b.x0[i];
              b.y0[k] = b.y0[i];
              b.z0[k] = b.z0[i];
              b.level[k] = b.level[i];
              b.end_zeros[k] = b.end_zeros[i];
              ++k;
            }
          for (auto* v : {&b.x0, &b.y0, &b.z0}) v->resize(k);
          b.level.resize(k);
          b.end_zeros.resize(k);
          b.gone.assign(k, 0);
          b.any_gone = false;
          parallel_filter(p.size(), [&](std::size_t i) { return p.tick_start[i] + p.tick_length[i] == now; }, ending);
        }
      }
      if (local) {
        // The particles whose step ends are binned where they are now (their
        // forces and closing kick do not move them), before the searches:
        // every step of a level ending now ends now, so those levels count no
        // displacement, and their speeds only from the steps they start.
        // (Not at the big step's end: the next one starts with a build.)
        if (now < kTicks) {
          bool full = false;
          for (std::size_t k = 0; k < ending.size() && !full; ++k) {
            const std::size_t i = ending[k];
            full = !grid_.rebin(i, p.x[i], p.y[i], p.z[i]);
          }
          if (full) {
            rebuild_substep_grid(now, tick_dt);
          } else {
            for (int L = 0; L <= std::min(static_cast<int>(std::countr_zero(now)), kLevels - 1); ++L) {
              b.binned[L] = now;
              b.speed[L] = 0;
            }
          }
        }
        if (substep_displacement_bound(now, tick_dt) > margin) rebuild_substep_grid(now, tick_dt);
      }
      injected.clear();
      woken.clear();
      auto inject = [&] {
        if (!injectors_.empty()) inject_block(now, tick_dt, injected);
        if (local && !injected.empty()) rebuild_substep_grid(now, tick_dt);
      };
      // On domains the injectors' test reads the particles near them as placed
      // before the wake-ups (as here), gathered with the active positions after
      // them: one gather (block_domains.cpp).
      std::vector<double> near;
      if (dd_) near = injector_positions(now, tick_dt);
      else inject();
      if (limiter) {
        if (local) {
          team.use(b.touched.size());
          wake_up(now, tick_dt, b.touched, woken);
          team.use_for_all(p.size());
        } else {
          std::vector<std::size_t> all(p.size());
          std::iota(all.begin(), all.end(), std::size_t{0});
          wake_up(now, tick_dt, all, woken);
        }
        drift_to(now, tick_dt, &woken);  // the drift of tau with the corrected vh
        for (std::size_t i : woken) {
          if (b.level[i] >= 0) --b.count[b.level[i]];
          b.level[i] = -1;
        }
        if (local && !woken.empty()) {
          for (std::size_t i : woken) b.shifted = std::max(b.shifted, moved(p, grid_, domain_, i));
          if (substep_displacement_bound(now, tick_dt) > margin) rebuild_substep_grid(now, tick_dt);
        }
      }
      if (dd_) {
        gather_substep(near, ending, woken);
        inject();
      }
      if (!woken.empty() || !injected.empty()) {
        ending.insert(ending.end(), woken.begin(), woken.end());
        ending.insert(ending.end(), injected.begin(), injected.end());
        std::sort(ending.begin(), ending.end());
      }
      team.use(ending.size());
      // The particles this substep reads: those binned in the cells around the
      // ending ones.
      const std::vector<std::size_t>* touched = nullptr;
      if (local) {
        // Each particle's cell, found by its owner: where it is now (its
        // forces and closing kick do not move it).
        {
          const OwnedByIndex owned(ending, p.size());
          cell_now.resize(ending.size());
          team_for(ending.size(), [&](std::size_t k) {
            const std::size_t i = ending[k];
            cell_now[k] = grid_.cell_at(p.x[i], p.y[i], p.z[i]);
          }, 0, team_from());
        }
        // The particles of the cells around the ending ones: from the cells'
        // slots where few are due, and where many are, from one pass over
        // all particles (on the team), a byte and a cell index each, where
        // the slots cost a scattered read each. The two give the same
        // particles in another order; every reader of the list treats each
        // particle alone (the predictions, the limiter's wake-up), so no
        // result depends on which was taken.
        next_stamp(b.cell_mark, b.mark);
        next_stamp(b.centre_mark, b.centre);
        const bool by_pass = !dd_ && !share_ && ending.size() * kTouchedByPass >= p.size();
        if (by_pass) {
          // Each owner marks the cells around its ending particles (threads
          // racing on a cell store the same stamp).
          const OwnedByIndex owned(ending, p.size());
          team_for(ending.size(), [&](std::size_t k) {
            std::atomic_ref<std::uint32_t> centre(b.centre_mark[cell_now[k]]);
            if (centre.load(std::memory_order_relaxed) == b.centre) return;
            centre.store(b.centre, std::memory_order_relaxed);
            const std::size_t i = ending[k];
            grid_.for_each_cell_around(p.x[i], p.y[i], p.z[i], rings, [&](std::size_t c) {
              std::atomic_ref<std::uint32_t>(b.cell_mark[c]).store(b.mark, std::memory_order_relaxed);
            });
          }, 0, team_from());
          parallel_filter(
              p.size(), [&](std::size_t i) { return !b.gone[i] && b.cell_mark[grid_.cell_of(i)] == b.mark; },
              b.touched);
        } else {
          b.cells.clear();
          for (std::size_t k = 0; k < ending.size(); ++k) {
            const std::size_t i = ending[k];
            // The ending particles in one cell have the same cells around: the
            // first adds them (the same cells in the same order as each would).
            const std::size_t at = cell_now[k];
            if (b.centre_mark[at] == b.centre) continue;
            b.centre_mark[at] = b.centre;
            grid_.for_each_cell_around(p.x[i], p.y[i], p.z[i], rings, [&](std::size_t c) {
              if (b.cell_mark[c] != b.mark) {
                b.cell_mark[c] = b.mark;
                b.cells.push_back(c);
              }
            });
          }
          b.touched.clear();
          const auto& order = grid_.cell_order();
          for (std::size_t c : b.cells)
            for (std::size_t s = grid_.cell_begin(c); s < grid_.cell_end(c); ++s)
              if (!b.gone[order[s]]) b.touched.push_back(order[s]);
        }
        touched = &b.touched;
        particle_drifts_ += b.touched.size();
      }
      // Positions (the touched), velocities and energies at `now`: closing
      // values for the particles whose step ends, linear predictions from the
      // midpoint for the others.
      const std::size_t m = touched ? touched->size() : p.size();
      auto predict = [&](std::size_t k) {
        const std::size_t i = touched ? (*touched)[k] : k;
        if (!b.gone[i]) predict_one(i, now, tick_dt, periodic, touched != nullptr);
      };
      // On the team, the particles due and the passes over them split by the
      // particles' owners (OwnedByIndex), and each touched particle is
      // predicted by its owner: the passes then read, from the other core,
      // only the neighbours across the owners' boundary.
      const std::size_t n_now = p.size();
      if (touched && team_runs(ending.size(), team_from())) {
        // Item t of T: the touched particles that thread t owns (its share first).
        const std::size_t T = static_cast<std::size_t>(omp_get_max_threads());
        team_for(T, [&](std::size_t t) {
          const std::size_t lo = owned_from(t, T, n_now), hi = t + 1 == T ? n_now : owned_from(t + 1, T, n_now);
          for (std::size_t k = 0; k < m; ++k) {
            const std::size_t i = (*touched)[k];
            if (i >= lo && i < hi && !b.gone[i]) predict_one(i, now, tick_dt, periodic, true);
          }
        }, 1);
      } else {
        team_for(m, predict, 0, team_from());
      }
      const OwnedByIndex owned(ending, n_now);
      // The searches reach only as far beyond the support as a particle may
      // have moved since it was binned (widened by a part in 1e6 of itself and
      // of the margin for the rounding of the bound and of the positions), not
      // the whole margin: fewer candidates, the same pairs.
      if (local) grid_.set_moved(substep_displacement_bound(now, tick_dt) * (1 + 1e-6) + 1e-6 * margin);
      if (check_bound) check_substep_bound(now, tick_dt);
      if (dd_) import_ghosts(now, tick_dt, rings);
      compute_forces(ending);
      // Close the ending steps with the new forces and open the next ones,
      // each on its owner, with the level bookkeeping: the particle leaves
      // its old level's count and joins its new one, whose speed bound it may
      // raise (each thread's tallies, integers and maxima: exact in any
      // order); it was binned where it is at the substep's start.
      struct Tally {
        std::uint64_t floored = 0;
        std::int64_t count[kLevels] = {};
        double speed_squared[kLevels] = {};
      };
      PerThread<Tally> tally;
      auto close = [&](std::size_t k) {
        const std::size_t i = ending[k];
        Tally& t = tally.mine();
        if (b.level[i] >= 0) --t.count[b.level[i]];
        const double half = 0.5 * static_cast<double>(p.tick_length[i]) * tick_dt;
        t.floored += closing_kick(p, i, half, coriolis_);
        if (now == kTicks) return;
        start_step(i, now);
        const int L = b.level[i];
        ++t.count[L];
        if (!local) return;
        t.speed_squared[L] = std::max(t.speed_squared[L], speed_squared(p, i));
      };
      team_for(ending.size(), close, 0, team_from());
      tally.each([&](const Tally& t) {
        clamps_.energy_floor += t.floored;
        for (int L = 0; L < kLevels; ++L) {
          b.count[L] += static_cast<std::uint64_t>(t.count[L]);
          if (local) b.speed[L] = std::max(b.speed[L], std::sqrt(t.speed_squared[L]));
        }
      });
      team.use_for_all(p.size());
      if (now < kTicks && local) {
        // A woken particle starting a step is moved to the cell it is in now,
        // so that the grid's cells stay those of the positions (the others
        // were binned at the substep's start). The bound does not need it:
        // what the wake-up moved the particle stays in `shifted` until the
        // next build. A full cell means a new grid.
        bool full = false;
        for (std::size_t i : woken) full |= !grid_.rebin(i, p.x[i], p.y[i], p.z[i]);
        if (full) rebuild_substep_grid(now, tick_dt);
      }
    }
  };
  if (small) hold_team(substeps);  // (on one thread where the choice is one thread)
  else substeps();
  if (dd_) dd_->measure(p, hydro_);  // every particle had forces in the last substep
  if (b.any_gone) {
    std::vector<char> keep(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) keep[i] = !b.gone[i];
    p.compact(keep);
  }
  if (dd_) end_big_step_on_domains(before);
  viscous_substep(0.5 * big);
  // All steps end together at the end of the big step: the last substep gave
  // every particle its forces and limits (dt_next_ is the global minimum).
  time_ = (t_stop - time_ - big) <= 1e-14 * std::max(1.0, std::abs(t_stop)) ? t_stop : time_ + big;
  ++steps_;
  if (small) {
    const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - t0;
    b.team_choice.record(!alone, wall.count(), particle_updates_ - updates_before);
  }
  return big;
}

}  // namespace sphdisc
