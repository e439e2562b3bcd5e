// Hydro: the passes composed once for the scene's smoothing, kernel and terms
// (hydro_passes.hpp), and the order they run in.
#include "sphdisc/hydro.hpp"

#include <algorithm>
#include <cmath>

#include "hydro_passes.hpp"

namespace sphdisc {

void ViscousState::resize(std::size_t n) {
  for (auto* v : {&sxx, &syy, &szz, &sxy, &sxz, &syz, &nu}) v->assign(n, 0.0);
}

namespace {

using namespace hydro_detail;

template <class S, class Terms>
Hydro::PassOn<typename S::Search> force_of(const S& s, const HydroConfig& c) {
  using Search = typename S::Search;
  return [s, c](Particles& p, const Search& g, ViscousState& vs, const ActiveSet* a) {
    force_pass<S, Terms>(p, g, s, vs, c, a);
  };
}

// The force pass with pressure and the scene's viscosities, and with or
// without the dissipation rate.
template <class S, bool Dissipation>
Hydro::PassOn<typename S::Search> pressure_force(const S& s, const HydroConfig& c, bool in_step) {
  if (c.artificial_viscosity && in_step) return force_of<S, TermSet<true, true, true, Dissipation>>(s, c);
  if (c.artificial_viscosity) return force_of<S, TermSet<true, true, false, Dissipation>>(s, c);
  if (in_step) return force_of<S, TermSet<true, false, true, Dissipation>>(s, c);
  return force_of<S, TermSet<true, false, false, Dissipation>>(s, c);
}

// The scene's passes for smoothing policy S, chosen once: the stress pass only
// under physical viscosity, the force pass with exactly the scene's terms.
// Split viscosity takes the physical viscosity out of the hydro passes and
// into a stress pass and a force pass of that term alone.
template <class S>
void compose(const HydroConfig& c, Hydro::DensityPassOn<typename S::Search>& density,
             Hydro::PassOn<typename S::Search>& gradient, Hydro::PassOn<typename S::Search>& force,
             Hydro::PassOn<typename S::Search>& viscous_gradient, Hydro::PassOn<typename S::Search>& viscous_force) {
  using Search = typename S::Search;
  const S s(c);
  density = [s, c](Particles& p, const Search& g, const ActiveSet* a, HydroFloors& fl) {
    density_pass<S>(p, g, s, c, a, fl);
  };
  Hydro::PassOn<Search> stress = [s, c](Particles& p, const Search& g, ViscousState& vs, const ActiveSet* a) {
    gradient_pass<S>(p, g, s, vs, c, a);
  };
  const bool in_step = c.physical_viscosity && !c.viscous_split;
  gradient = in_step ? stress : nullptr;
  viscous_gradient = nullptr;
  viscous_force = nullptr;
  if (c.physical_viscosity && c.viscous_split) {
    viscous_gradient = stress;
    viscous_force = force_of<S, TermSet<false, false, true>>(s, c);
  }
  if (c.dissipation_rate) force = pressure_force<S, true>(s, c, in_step);
  else force = pressure_force<S, false>(s, c, in_step);
}

// The kernel of the scene (the 1-D Wendland function differs from the 2-D/3-D one).
template <template <class> class Smoothing, class Search>
void compose_kernel(const HydroConfig& c, Hydro::DensityPassOn<Search>& density, Hydro::PassOn<Search>& gradient,
                    Hydro::PassOn<Search>& force, Hydro::PassOn<Search>& vgrad, Hydro::PassOn<Search>& vforce) {
  if (c.kernel == KernelKind::kM4CubicSpline)
    compose<Smoothing<M4CubicSpline>>(c, density, gradient, force, vgrad, vforce);
  else if (c.dimensions == 1) compose<Smoothing<WendlandC2Line>>(c, density, gradient, force, vgrad, vforce);
  else compose<Smoothing<WendlandC2>>(c, density, gradient, force, vgrad, vforce);
}

}  // namespace

Hydro::Hydro(const HydroConfig& c) : cfg_(c) {
  list_.set_domain(cfg_.domain);
  compose_passes();
}

void Hydro::compose_passes() {
  const HydroConfig& c = cfg_;
  if (c.adaptive_h)
    compose_kernel<AdaptiveH>(c, adaptive_density_, adaptive_gradient_, adaptive_force_, adaptive_viscous_gradient_,
                              adaptive_viscous_force_);
  else compose_kernel<FixedH>(c, density_pass_, gradient_pass_, force_pass_, viscous_gradient_, viscous_force_);
}

void Hydro::set_limiter_clock(double tick, double ratio) {
  if (tick == cfg_.limiter_tick && ratio == cfg_.limiter_ratio) return;
  cfg_.limiter_tick = tick;
  cfg_.limiter_ratio = ratio;
  compose_passes();  // they hold the configuration by value
}

std::vector<SharedField> Hydro::density_fields(Particles& p) const {
  std::vector<SharedField> f{SharedField(p.density), SharedField(p.pressure), SharedField(p.sound_speed)};
  if (cfg_.adaptive_h) f.insert(f.end(), {SharedField(p.smoothing_length), SharedField(p.grad_h)});
  return f;
}

std::vector<SharedField> Hydro::force_fields(Particles& p) const {
  std::vector<SharedField> f{SharedField(p.ax), SharedField(p.ay), SharedField(p.az), SharedField(p.du_dt),
                             SharedField(p.dt_limit)};
  if (cfg_.dissipation_rate) f.emplace_back(p.heating);
  if (cfg_.limiter) f.emplace_back(p.tick_neighbour);
  return f;
}

std::vector<SharedField> Hydro::stress_fields() {
  return {SharedField(visc_.sxx), SharedField(visc_.syy), SharedField(visc_.szz), SharedField(visc_.sxy),
          SharedField(visc_.sxz), SharedField(visc_.syz), SharedField(visc_.nu)};
}

std::vector<SharedField> Hydro::rate_fields() {
  return {SharedField(visc_.ax), SharedField(visc_.ay), SharedField(visc_.az), SharedField(visc_.du)};
}

void Hydro::compute_viscous(Particles& p, const NeighbourGrid& grid, const HydroShare* share) {
  compute_viscous_stress(p, grid, share);
  compute_viscous_rates(p, grid, share);
}

void Hydro::compute_viscous_stress(Particles& p, const NeighbourGrid& grid, const HydroShare* share) {
  // No density pass here to record lists (and the last ones may be of other
  // positions or another grid): emptied, so both passes search, unless the
  // super-step recorded its own.
  if (!viscous_listed_) list_.reset(p.size());
  const ActiveSet* mine = share ? &share->mine : nullptr;
  if (cfg_.adaptive_h) {
    levels_.build(p, cfg_.domain);  // from the h of the last density pass: exact
    adaptive_viscous_gradient_(p, ListedLevels{levels_, list_}, visc_, mine);
  } else {
    viscous_gradient_(p, ListedGrid{grid, list_}, visc_, mine);
  }
  if (share) share->exchange(stress_fields(), false);
}

void Hydro::record_viscous_lists(const Particles& p, const NeighbourGrid& grid, const HydroShare* share) {
  if (cfg_.adaptive_h) return;
  list_.reset(p.size());
  const ActiveSet* mine = share ? &share->mine : nullptr;
  const std::size_t n = mine ? mine->size() : p.size();
  team_for(n, [&](std::size_t k) { list_.record(grid, p, mine ? (*mine)[k] : k); }, 256);
  viscous_listed_ = true;
}

void Hydro::forget_viscous_lists(const Particles& p) {
  if (!viscous_listed_) return;
  list_.reset(p.size());
  viscous_listed_ = false;
}

void Hydro::compute_viscous_rates(Particles& p, const NeighbourGrid& grid, const HydroShare* share) {
  const ActiveSet* mine = share ? &share->mine : nullptr;
  if (cfg_.adaptive_h) adaptive_viscous_force_(p, ListedLevels{levels_, list_}, visc_, mine);
  else viscous_force_(p, ListedGrid{grid, list_}, visc_, mine);
  if (share) share->exchange(rate_fields(), false);
}

void Hydro::compute_density(Particles& p, const NeighbourGrid& grid) {
  floors_ = {};
  viscous_listed_ = false;  // each branch resets list_
  if (cfg_.adaptive_h) {
    levels_.build(p, cfg_.domain);
    list_.reset(p.size());
    adaptive_density_(p, ListedLevels{levels_, list_}, nullptr, floors_);
    return;
  }
  list_.reset(p.size());
  density_pass_(p, ListedGrid{grid, list_}, nullptr, floors_);
}

void Hydro::compute(Particles& p, const NeighbourGrid& grid, const ActiveSet* active, const HydroShare* share) {
  floors_ = {};
  viscous_listed_ = false;  // each branch resets list_
  // Shared: each pass on this process's cut, then every cut's results to all.
  const ActiveSet* mine = share ? &share->mine : active;
  // The stress pass runs on every particle (below), but on this process's
  // part alone, exchanged, where that part covers all of them (an evaluation
  // of every particle: no `active`).
  const bool whole_stress = !share || active;
  auto passed = [&](int pass) {
    if (share) share->exchange(pass == 0 ? density_fields(p) : force_fields(p), pass == 1);
  };
  if (cfg_.adaptive_h) {
    // Levels from the h of the last step (a good guess); after the density
    // pass has moved h, each level's support is refreshed so the pair search
    // stays exact. On global steps with a list skin the pairs are in key
    // order (ListedLevels), and on one process they come from the kept lists
    // while those reach: rebuilt where some particle's first gather (1.1 x
    // 2 h) plus twice the largest displacement no longer fits its reach. (A
    // process of many scans at every evaluation and puts the pairs in key
    // order: the one-process pairs. Without a skin, the scan's order.)
    const SpreadFigures* run = share ? share->figures : nullptr;
    ListedLevels g{levels_, list_};
    g.keyed = !active && cfg_.adaptive_list_skin > 0;
    g.domain = &cfg_.domain;
    g.by_index = g.keyed && std::is_sorted(p.order_key.begin(), p.order_key.end());
    const bool kept = g.keyed && !share;
    bool built = false;  // levels_ of these positions
    if (kept) {
      const double reach_per_h = 2.2 + cfg_.adaptive_list_skin;
      g.slack = kept_.moved(p);
      if (!(g.slack < HUGE_VAL) || !kept_.reach_holds(p, g.slack, 2.2)) {
        levels_.build(p, cfg_.domain, reach_per_h);
        kept_.build(levels_, p, cfg_.domain, reach_per_h);
        g.slack = kept_.moved(p);
        built = true;
      }
      g.kept = &kept_;
      outgrown_.assign(p.size(), 0);
      g.outgrown = outgrown_.data();
    } else {
      levels_.build(p, cfg_.domain, 2.0, run);
      built = true;
    }
    list_.reset(p.size());
    adaptive_density_(p, g, mine, floors_);
    if (kept) {
      // Those whose iteration outgrew their reach, solved again from a scan
      // (the same pairs: the results do not depend on which).
      ActiveSet redo;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (outgrown_[i]) redo.push_back(i);
      rescans_ += redo.size();
      if (!redo.empty()) {
        if (!built) levels_.build(p, cfg_.domain, 2.0);
        built = true;
        ListedLevels again = g;
        again.kept = nullptr;
        again.outgrown = nullptr;
        adaptive_density_(p, again, &redo, floors_);
      }
      g.outgrown = nullptr;
    } else {
      passed(0);
      levels_.update_support(p, run);
    }
    if (g.keyed) {
      double h_top = 0;  // a maximum: exact in any order
      const std::size_t n = p.size();
#pragma omp parallel for schedule(static) reduction(max : h_top) if (n >= kSortTeamFrom)
      for (std::size_t i = 0; i < n; ++i) h_top = std::max(h_top, p.smoothing_length[i]);
      g.widest = 2.0 * h_top;
    }
    if (kept) {
      // The j whose support reaches i from beyond its list are among i's
      // candidates where the widest support plus the slack is within i's
      // reach (beyond_list); the levels' scatter search for the others.
      g.kept_beyond = true;
      if (!(g.widest * (1 + 1e-9) + g.slack <= kept_.smallest_reach())) {
        if (!built) levels_.build(p, cfg_.domain, 2.0);  // at the new h: exact as built
        else levels_.update_support(p);
      }
    }
    if (adaptive_gradient_) {
      adaptive_gradient_(p, g, visc_, whole_stress ? nullptr : mine);
      if (!whole_stress) share->exchange(stress_fields(), false);
    }
    adaptive_force_(p, g, visc_, mine);
    passed(1);
    return;
  }
  // The density pass records the neighbour lists the other two read (the
  // inactive particles of a block substep, which it skips, are scanned).
  // With kept lists (global steps) it takes them from the candidates, built
  // here when they no longer hold (on a process of many: at every
  // evaluation, for its own particles, within the support alone, as its
  // halo is one support deep; the same pairs in the same order).
  const bool kept = cfg_.list_skin > 0 && !active;
  if (kept && !(kept_hold_ && !share))
    kept_.build(grid, p, cfg_.domain, support_radius(), share ? 0.0 : cfg_.list_skin, share ? &share->mine : nullptr);
  kept_hold_ = false;
  const ListedGrid g{grid, list_, kept ? &kept_ : nullptr};
  list_.reset(p.size());
  density_pass_(p, g, mine, floors_);
  passed(0);
  // The stress of every particle is recomputed (from its current, predicted
  // velocity): active particles need their inactive neighbours' stresses, and
  // per-index state would not survive the removals between block substeps.
  if (gradient_pass_) {
    gradient_pass_(p, g, visc_, whole_stress ? nullptr : mine);
    if (!whole_stress) share->exchange(stress_fields(), false);
  }
  force_pass_(p, g, visc_, mine);
  passed(1);
}

bool Hydro::lists_hold(const Particles& p) {
  kept_hold_ = cfg_.list_skin > 0 && !cfg_.adaptive_h && kept_.hold(p);
  return kept_hold_;
}

double Hydro::kernel_w(double r) const {
  if (cfg_.kernel == KernelKind::kM4CubicSpline) return Kernel<M4CubicSpline>(cfg_.h, cfg_.dimensions).W(r);
  if (cfg_.dimensions == 1) return Kernel<WendlandC2Line>(cfg_.h, cfg_.dimensions).W(r);
  return Kernel<WendlandC2>(cfg_.h, cfg_.dimensions).W(r);
}

}  // namespace sphdisc
