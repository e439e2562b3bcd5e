#include "sphdisc/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "domain_decomposition.hpp"
#include "half_kick.hpp"
#include "parallel_filter.hpp"
#include "team.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/processes.hpp"

namespace sphdisc {

namespace {
Units units_of(const Scene& s) {
  return Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma, s.mean_molecular_weight);
}

// Particles [from, to) back into the box along the domain's periodic axes.
void wrap_range(const Domain& d, Particles& p, std::size_t from, std::size_t to) {
  double* const c[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (int k = 0; k < 3; ++k)
    if (d.periodic[k]) {
      const double lo = d.box_min[k], len = d.box_max[k] - d.box_min[k];
      // floor(q) = 0 for q in [0, 1), where x - len 0 = x: the call skipped there.
      for (std::size_t i = from; i < to; ++i) {
        const double q = (c[k][i] - lo) / len;
        if (q < 0 || q >= 1) c[k][i] -= len * std::floor(q);
      }
    }
}
}  // namespace

Simulation::Simulation(const Scene& s, Spread spread)
    : Simulation(s, make_initial_particles(s, units_of(s)), spread) {}

Simulation::Simulation(const Scene& s, Particles initial, Spread spread)
    : scene_(s), units_(units_of(s)), binary_{s.q()}, domain_(scene_domain(s)),
      hydro_(HydroConfig::from_scene(s)), p_(std::move(initial)) {
  init(spread);
}

Simulation::Simulation(const Scene& s, Particles saved, const SimulationState& st, Spread spread)
    : scene_(s), units_(units_of(s)), binary_{s.q()}, domain_(scene_domain(s)),
      hydro_(HydroConfig::from_scene(s)), p_(std::move(saved)) {
  init_frame();
  spread_over_processes(spread);
  time_ = st.time;
  steps_ = st.steps;
  dt_next_ = st.dt_next;
  counts_ = st.counts;
  next_id_ = st.next_id;
  particle_mass_ = st.particle_mass;
  clamps_ = st.clamps;
  clamps_summed_ = clamps_;
}

SimulationState Simulation::state() const {
  return {time_, steps_, dt_next_, counts_, next_id_, particle_mass_, clamps_};
}

void Simulation::init_frame() {
  coriolis_ = scene_.frame == Frame::kBinary;
  u_injection_ = units_.internal_energy_from_temperature(scene_.injection_temperature_K);
  if (scene_.injection) {
    const double v_inj = scene_.injection_velocity_kms * cgs::km / units_.velocity_cms();
    injectors_ = make_injectors(scene_, binary_, v_inj);
  }
  particle_mass_ = injected_particle_mass(scene_, injectors_.size());
}

void Simulation::spread_over_processes(Spread spread) {
  if (spread != Spread::kAllProcesses || processes::size() < 2) return;
  // Block substeps keep their neighbour grid (and its in-cell order) across
  // substeps, and the split viscosity's stages each read the last stage's
  // stress of every neighbour: these run whole on every process, the force
  // work cut (ForceShare), bitwise the single process. Or, asked for, block
  // steps on domains (block_domains.cpp): memory split, the answers to
  // round-off. Global steps, fixed or adaptive h, run on domains, bitwise.
  const bool domains = scene_.block_steps && scene_.block_domains;
  if (domains && (scene_.adaptive_h || hydro_.config().viscous_split))
    throw InputError(scene_.source + ": [time] block_domains = true takes fixed h and the explicit viscosity " +
                     "(not [sph] smoothing = \"adaptive\" nor [viscosity] integrator = \"rkl2\")");
  if (!domains && (scene_.block_steps || hydro_.config().viscous_split)) {
    share_ = std::make_shared<ForceShare>();
    return;
  }
  dd_ = std::make_shared<DomainDecomposition>(domain_);
  dd_->keep_share(p_);
}

void Simulation::gather_particles() {
  if (!dd_) return;
  dd_->gather_to_root(p_);
  // Each process counted the clamps of its own particles: summed.
#define SPHDISC_SUM_CLAMP(name, ...) \
  clamps_.name = clamps_summed_.name + dd_->sum_all(clamps_.name - clamps_summed_.name);
  SPHDISC_CLAMPS(SPHDISC_SUM_CLAMP)
#undef SPHDISC_SUM_CLAMP
  clamps_summed_ = clamps_;
}

std::size_t Simulation::total_particles() const { return dd_ ? dd_->total() : p_.size(); }

const DecompositionCounts* Simulation::decomposition() const {
  return dd_ ? &dd_->counts() : share_ ? &share_->counts() : nullptr;
}

void Simulation::compute_hydro(const ActiveSet* active) {
  if (dd_ && active) {  // a block substep on domains (block_domains.cpp)
    HydroShare s;
    s.mine = *active;
    s.exchange = [this](const std::vector<SharedField>& written, bool last) {
      if (!last) dd_->refresh_ghosts(p_, written);
    };
    hydro_.compute(p_, ghost_grid_, active, &s);
    if (hydro_.config().limiter) dd_->keep_signals(p_);  // sent with the next substep's time
    dd_->drop_ghosts(p_);
    return;
  }
  if (!share_) {
    hydro_.compute(p_, grid_, active);
    return;
  }
  const HydroShare s = share_of(active);
  hydro_.compute(p_, grid_, active, &s);
  // The limiter's signals reach the neighbours of the active particles: those
  // a fixed-h substep touched, or any.
  if (hydro_.config().limiter)
    share_->min_signal(p_, active && !hydro_.adaptive_h() ? &sub_.touched : nullptr);
}

HydroShare Simulation::share_of(const ActiveSet* active) {
  HydroShare s;
  s.mine = share_->cut(p_, active, domain_.dimensions);
  s.exchange = [this](const std::vector<SharedField>& written, bool last) {
    share_->exchange(written, last ? &hydro_ : nullptr);
  };
  return s;
}

void Simulation::init(Spread spread) {
  init_frame();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.smoothing_length[i] = scene_.h;
    next_id_ = std::max<std::uint64_t>(next_id_, p_.id[i] + 1);
    p_.order_key[i] = i;
  }
  spread_over_processes(spread);
  apply_boundaries();
  compute_forces();
}

void Simulation::external_acceleration(const ActiveSet* active) {
  const std::size_t n = active ? active->size() : p_.size();
  auto each = [&](auto&& f) { team_for(n, [&](std::size_t k) { f(active ? (*active)[k] : k); }); };
  if (scene_.frame == Frame::kBinary) {
    each([&](std::size_t i) {
      // Eq. 2 without the Coriolis term (applied in the kicks): -grad Phi_eff.
      const Vec3 g = -binary_.effective_potential_gradient(Vec3(p_.x[i], p_.y[i], p_.z[i]));
      p_.ax[i] += g.x();
      p_.ay[i] += g.y();
      p_.az[i] += g.z();
    });
  } else if (scene_.frame == Frame::kPointMass) {
    each([&](std::size_t i) {
      const double r2 = p_.x[i] * p_.x[i] + p_.y[i] * p_.y[i] + p_.z[i] * p_.z[i];
      const double f = -1.0 / (r2 * std::sqrt(r2));
      p_.ax[i] += f * p_.x[i];
      p_.ay[i] += f * p_.y[i];
      p_.az[i] += f * p_.z[i];
    });
  }
}

void Simulation::compute_forces() {
  const double support = hydro_.support_radius();
  // Cell order keeps neighbours close in memory (cache-friendly loops).
  const bool reorder = scene_.reorder_every > 0 && steps_ % scene_.reorder_every == 0;
  if (dd_) {
    // A halo one support deep (adaptive h: each particle's own): the passes
    // run on the owned particles, and what a pass wrote of them reaches their
    // halo copies before the next pass reads it (density -> forces, density
    // -> stress -> forces). Adaptive h: the density pass redone on a deeper
    // halo where an h iteration gathered beyond it (h grew by a tenth).
    const Hydro* adaptive = hydro_.adaptive_h() ? &hydro_ : nullptr;
    // (A redone exchange does not reorder again: the first one renumbered the keys.)
    for (bool reorder_now = reorder;; reorder_now = false) {
      dd_->exchange(p_, support, adaptive ? 0 : 1, reorder_now, grid_, adaptive);
      HydroShare s;
      s.mine = dd_->owned();
      bool density = adaptive != nullptr;
      s.exchange = [this, &density](const std::vector<SharedField>& written, bool last) {
        if (density && !dd_->halo_held(p_, hydro_)) throw DomainDecomposition::HaloOutgrown{};
        density = false;
        if (!last) dd_->refresh(written);
      };
      if (adaptive) s.figures = &dd_->figures();
      try {
        hydro_.compute(p_, grid_, nullptr, &s);
        break;
      } catch (const DomainDecomposition::HaloOutgrown&) {
      }
    }
    dd_->finish(p_, hydro_);
  } else {
    if (reorder && p_.size() > 1) {
      grid_.build(p_, support, domain_);
      assign_cell_order(grid_, p_);
      p_.permute(grid_.cell_order());
    }
    // Kept pair lists that still hold need no grid (one process only: a
    // share's cut of the work moves between evaluations).
    const bool kept = !hydro_.adaptive_h() && !share_ && hydro_.lists_hold(p_);
    if (!hydro_.adaptive_h() && !kept) grid_.build(p_, support, domain_);
    compute_hydro(nullptr);
  }
  add_hydro_clamps();
  particle_updates_ += p_.size();
  external_acceleration();
  time_step_limits(nullptr);
  if (dd_) dt_next_ = dd_->min_all(dt_next_);  // a minimum: exact in any order
  check_update_limit();
}

void Simulation::compute_forces(const ActiveSet& active) {
  compute_hydro(&active);
  add_hydro_clamps();
  particle_updates_ += active.size();
  external_acceleration(&active);
  time_step_limits(&active);
  check_update_limit();
}

void Simulation::add_hydro_clamps() {
  HydroFloors f = hydro_.floors();
  if (share_ && hydro_.adaptive_h()) {  // each process counted its own cut (zero with fixed h)
    std::uint64_t v[3] = {f.omega_floor, f.h_max, f.h_min};
    ForceShare::sum_all(v, 3);
    f = {v[0], v[1], v[2]};
  }
  clamps_.omega_floor += f.omega_floor;
  clamps_.h_max += f.h_max;
  clamps_.h_min += f.h_min;
}

std::string describe_clamps(const ClampCounts& c) {
  std::string out;
#define SPHDISC_DESCRIBE_CLAMP(name, column, attribute, what) \
  if (c.name > 0) out += std::string(column) + " = " + std::to_string(c.name) + ": " + what + "\n";
  SPHDISC_CLAMPS(SPHDISC_DESCRIBE_CLAMP)
#undef SPHDISC_DESCRIBE_CLAMP
  return out;
}

void Simulation::check_update_limit() const {
  if (update_limit_ == 0 || particle_updates_ + particle_drifts_ <= update_limit_ || p_.size() == 0) return;
  std::size_t k = 0;
  for (std::size_t i = 1; i < p_.size(); ++i)
    if (p_.dt_limit[i] < p_.dt_limit[k]) k = i;
  char b[240];
  std::snprintf(b, sizeof b,
                "work limit: %llu particle-updates and %llu particle-drifts reached at t = %.6g; smallest "
                "particle step %.3g",
                static_cast<unsigned long long>(particle_updates_), static_cast<unsigned long long>(particle_drifts_),
                time_, p_.dt_limit[k]);
  throw RuntimeError(std::string(b) + " (particle id " + std::to_string(p_.id[k]) + ", set by the " +
                     step_limiter(k) + " limit)");
}

std::string Simulation::step_limiter(std::size_t i) const {
  // Recompute the candidate limits of time_step_limits() and the hydro and
  // name the one equal to the particle's limit.
  const double dt = p_.dt_limit[i], h = p_.smoothing_length[i];
  double ax = p_.ax[i], ay = p_.ay[i], az = p_.az[i];
  if (coriolis_) {
    ax += 2.0 * p_.vy[i];
    ay -= 2.0 * p_.vx[i];
  }
  const double a = std::sqrt(ax * ax + ay * ay + az * az);
  if (a > 0 && scene_.force_factor * std::sqrt(h / a) == dt) return "force";
  if (p_.du_dt[i] != 0 && scene_.energy_factor * p_.internal_energy[i] / std::abs(p_.du_dt[i]) == dt) return "energy";
  const auto& nu = hydro_.viscous().nu;
  if (i < nu.size() && nu[i] > 0 && scene_.viscous_factor * h * h / nu[i] == dt) return "viscous";
  return "Courant";
}

void Simulation::time_step_limits(const ActiveSet* active) {
  // Courant and viscous limits come from the hydro; add the force
  // (C_f sqrt(h / |a|)) and energy-change (C_u eps / |d eps/dt|) limits.
  const std::size_t n = active ? active->size() : p_.size();
  // The particle's limit, from its own fields only.
  auto limit = [&](std::size_t k) {
    const std::size_t i = active ? (*active)[k] : k;
    double ax = p_.ax[i], ay = p_.ay[i], az = p_.az[i];
    if (coriolis_) {  // -2 Omega x v
      ax += 2.0 * p_.vy[i];
      ay -= 2.0 * p_.vx[i];
    }
    const double a = std::sqrt(ax * ax + ay * ay + az * az);
    double dt = p_.dt_limit[i];
    if (a > 0) dt = std::min(dt, scene_.force_factor * std::sqrt(p_.smoothing_length[i] / a));
    if (p_.du_dt[i] != 0)
      dt = std::min(dt, scene_.energy_factor * p_.internal_energy[i] / std::abs(p_.du_dt[i]));
    p_.dt_limit[i] = dt;
    return dt;
  };
  double dt_min = scene_.max_dt;
  if (team_runs(n)) {
    // Each thread's minimum (a minimum: exact in any order).
    PerThread<double> least(dt_min);
    team_for(n, [&](std::size_t k) {
      double& d = least.mine();
      d = std::min(d, limit(k));
    });
    least.each([&](double d) { dt_min = std::min(dt_min, d); });
  } else {
    for (std::size_t k = 0; k < n; ++k) dt_min = std::min(dt_min, limit(k));
  }
  dt_next_ = dt_min;
}

double Simulation::step(double t_stop) {
  if (scene_.block_steps) return step_block(t_stop);
  double dt = std::min(dt_next_, t_stop - time_);
  if (!(dt > 0)) throw RuntimeError("time-step collapsed to " + std::to_string(dt) + " at t = " + std::to_string(time_));
  const double half = 0.5 * dt;
  // Split viscosity: Strang's P(dt/2) H(dt) P(dt/2) (super_time_stepping.cpp).
  viscous_substep(half);
  // Kick (half): v_{n+1/2}, eps_{n+1/2}, in one region.
  std::size_t n = p_.size();
  auto kick = [&](std::size_t i) {
    p_.vhx[i] = p_.vx[i];
    p_.vhy[i] = p_.vy[i];
    p_.vhz[i] = p_.vz[i];
    half_kick(half, coriolis_, p_.ax[i], p_.ay[i], p_.az[i], p_.vhx[i], p_.vhy[i], p_.vhz[i]);
    p_.u_half[i] = p_.internal_energy[i] + half * p_.du_dt[i];
  };
  // Where the boundaries neither take nor make particles (no central mass, no
  // injectors), the kick, the drift, the periodic wrap and the prediction
  // (close_step(false) below) run in one region, block by block (each
  // block's four loops stay vectorised and its arrays in the core's cache):
  // each particle's operations as in four loops over all, in their order
  // (the same bits), and the arrays read from memory once instead of four times.
  const bool same_particles = scene_.frame == Frame::kNone && injectors_.empty();
  if (same_particles) {
    particle_drifts_ += n;
    constexpr std::size_t kBlock = 512;
    team_for((n + kBlock - 1) / kBlock, [&](std::size_t b) {
      const std::size_t lo = b * kBlock, hi = std::min(n, lo + kBlock);
      for (std::size_t i = lo; i < hi; ++i) kick(i);
      for (std::size_t i = lo; i < hi; ++i) {
        p_.x[i] += dt * p_.vhx[i];
        p_.y[i] += dt * p_.vhy[i];
        p_.z[i] += dt * p_.vhz[i];
      }
      wrap_range(domain_, p_, lo, hi);
      for (std::size_t i = lo; i < hi; ++i) closing_kick(p_, i, half, coriolis_);
    });
  } else {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) kick(i);
    drift(dt);
  }
  time_ = (t_stop - time_ - dt) <= 1e-14 * std::max(1.0, std::abs(t_stop)) ? t_stop : time_ + dt;
  // Accretion, ejection and injection at the new positions, before the forces,
  // so that new particles get forces in this step.
  apply_boundaries();
  n = p_.size();
  // v and eps at the end of the step from the half-step values and the current
  // accelerations. Particles injected in this step (ids from first_injected_id_
  // on, wherever the force evaluation's reorder put them) start now: they keep
  // their injection state and get their first half kick when the next step
  // opens, as under block steps.
  auto close_step = [&](bool closing) {
    n = p_.size();  // spread: the force evaluation hands particles to other processes
    std::uint64_t floored = 0;
#pragma omp parallel for reduction(+ : floored) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      floored += closing_kick(p_, i, half, coriolis_);
    }
    // Only in steps that injected (an `if` clause would still open a region).
    if (next_id_ > first_injected_id_) {
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < n; ++i) {
        if (p_.id[i] < first_injected_id_) continue;
        p_.vx[i] = p_.vhx[i];
        p_.vy[i] = p_.vhy[i];
        p_.vz[i] = p_.vhz[i];
        p_.internal_energy[i] = p_.u_half[i];
      }
    }
    if (closing) clamps_.energy_floor += floored;
  };
  // First predicted with the old accelerations, for the velocity-dependent
  // terms (viscosities) and the pressure; then closed with the new ones.
  if (!same_particles) close_step(false);
  compute_forces();
  close_step(true);
  viscous_substep(half);
  ++steps_;
  return dt;
}

void Simulation::drift(double dt) {
  const std::size_t n = p_.size();
  particle_drifts_ += n;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] += dt * p_.vhx[i];
    p_.y[i] += dt * p_.vhy[i];
    p_.z[i] += dt * p_.vhz[i];
  }
  wrap_periodic();
}

void Simulation::wrap_periodic() {
  if (!domain_.periodic[0] && !domain_.periodic[1] && !domain_.periodic[2]) return;
  constexpr std::size_t kBlock = 512;
  const std::size_t n = p_.size();
  team_for((n + kBlock - 1) / kBlock,
           [&](std::size_t b) { wrap_range(domain_, p_, b * kBlock, std::min(n, b * kBlock + kBlock)); });
}

void Simulation::advance_to(double t) {
  while (time_ < t) step(t);
}

void Simulation::apply_boundaries() {
  const std::size_t n = p_.size();
  const bool central = scene_.frame != Frame::kNone;
  if (central) {
    const double r_acc2 = scene_.accretion_radius() * scene_.accretion_radius();
    const double r_out2 = scene_.outer_radius * scene_.outer_radius;
    std::vector<char> keep(n, 1);
    std::size_t acc = 0, ej = 0;
#pragma omp parallel for reduction(+ : acc, ej) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double r2 = p_.x[i] * p_.x[i] + p_.y[i] * p_.y[i] + p_.z[i] * p_.z[i];
      if (r2 < r_acc2) {
        keep[i] = 0;
        ++acc;
      } else if (r2 > r_out2) {
        keep[i] = 0;
        ++ej;
      }
    }
    if (acc + ej > 0) p_.compact(keep);  // serial, but only when particles leave
    if (dd_) {
      std::vector<double> v = {static_cast<double>(acc), static_cast<double>(ej)};
      dd_->reduce_all(v, 0);  // one call
      acc = static_cast<std::size_t>(v[0]);
      ej = static_cast<std::size_t>(v[1]);
    }
    counts_.accreted += acc;
    counts_.ejected += ej;
  }
  first_injected_id_ = next_id_;
  if (injectors_.empty()) return;
  // A new particle is made at an injector whenever no particle lies within h
  // of it (Sect. 3). Only particles near L1 can matter: collect them first.
  const Vec3 l1(binary_.l1(), 0, 0);
  double reach = 0;
  for (const Injector& inj : injectors_) reach = std::max(reach, (inj.position - l1).norm());
  reach += 1.01 * scene_.h;
  std::vector<std::size_t> near_index;
  parallel_filter(p_.size(), [&](std::size_t i) {
    return (Vec3(p_.x[i], p_.y[i], p_.z[i]) - l1).squaredNorm() < reach * reach;
  }, near_index);
  std::vector<double> near;  // x, y, z of each
  for (std::size_t i : near_index) near.insert(near.end(), {p_.x[i], p_.y[i], p_.z[i]});
  // Spread: every process tests all near particles and so decides alike; rank
  // 0 makes the new ones (the next force evaluation hands them to their owners).
  if (dd_) near = dd_->all_gather(near);
  const bool maker = !dd_ || dd_->rank() == 0;
  const double h2 = scene_.h * scene_.h;
  for (const Injector& inj : injectors_) {
    bool free = true;
    for (std::size_t k = 0; k < near.size(); k += 3)
      if ((Vec3(near[k], near[k + 1], near[k + 2]) - inj.position).squaredNorm() < h2) {
        free = false;
        break;
      }
    if (!free) continue;
    near.insert(near.end(), {inj.position.x(), inj.position.y(), inj.position.z()});
    ++counts_.injected;
    if (!maker) {
      ++next_id_;
      continue;
    }
    const std::size_t k = p_.append();
    p_.x[k] = inj.position.x();
    p_.y[k] = inj.position.y();
    p_.z[k] = inj.position.z();
    p_.vx[k] = inj.velocity.x();
    p_.vy[k] = inj.velocity.y();
    p_.vz[k] = inj.velocity.z();
    p_.mass[k] = particle_mass_;
    p_.internal_energy[k] = u_injection_;
    p_.vhx[k] = p_.vx[k];
    p_.vhy[k] = p_.vy[k];
    p_.vhz[k] = p_.vz[k];
    p_.u_half[k] = u_injection_;
    p_.smoothing_length[k] = scene_.h;
    p_.id[k] = next_id_++;
    p_.order_key[k] = injected_order(p_.id[k]);
  }
}

Energies Simulation::energies() const {
  Energies e;
  const std::size_t n = p_.size();
  double ek = 0, et = 0, ep = 0;
#pragma omp parallel for reduction(+ : ek, et, ep) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double m = p_.mass[i];
    ek += 0.5 * m * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    et += m * p_.internal_energy[i];
    const Vec3 r(p_.x[i], p_.y[i], p_.z[i]);
    if (scene_.frame == Frame::kBinary) ep += m * binary_.effective_potential(r);
    else if (scene_.frame == Frame::kPointMass) ep -= m / r.norm();
  }
  e.kinetic = ek;
  e.thermal = et;
  e.potential = ep;
  return e;
}

Vec3 Simulation::total_momentum() const {
  Vec3 P = Vec3::Zero();
  for (std::size_t i = 0; i < p_.size(); ++i) P += p_.mass[i] * Vec3(p_.vx[i], p_.vy[i], p_.vz[i]);
  return P;
}

double Simulation::angular_momentum_about_primary() const {
  double L = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    double vx = p_.vx[i], vy = p_.vy[i];
    if (coriolis_) {  // non-rotating velocity about the primary: v + Omega x r
      vx -= p_.y[i];
      vy += p_.x[i];
    }
    L += p_.mass[i] * (p_.x[i] * vy - p_.y[i] * vx);
  }
  return L;
}

DiagnosticsRow Simulation::diagnostics(double accretion_rate) const {
  const Energies e = energies();
  double mass = 0;
  for (double m : p_.mass) mass += m;
  const double g_per_s = particle_mass_ * units_.gas_mass_g() / units_.time_s();
  return {time_, p_.size(), counts_.injected, counts_.accreted, counts_.ejected, accretion_rate,
          accretion_rate * g_per_s, mass, e.kinetic, e.thermal, e.potential,
          angular_momentum_about_primary(), clamps_};
}

}  // namespace sphdisc
