#pragma once
// SPH hydrodynamics of the paper, Sect. 2: density by summation (Eq. 11), ideal
// gas (Eq. 4), momentum (Eq. 7) with Monaghan artificial viscosity (Eqs. 12-14),
// thermal energy (Eq. 8), and the Flebbe et al. physical viscosity (Eqs. 18-22).
//
// Three layers: pair functions (physics only, below), a per-particle loop over
// neighbours, and an OpenMP driver. The loops are templates over the kernel and
// over which terms are present; the combination is chosen once, at scene load,
// so an absent term costs nothing (not computed, not stored).
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "sphdisc/kernel.hpp"
#include "sphdisc/neighbours.hpp"
#include "sphdisc/particles.hpp"
#include "sphdisc/scene.hpp"

namespace sphdisc {

namespace pair {
// Eq. 13: mu_ij = 2 h v_ij.r_ij / ((c_si + c_sj)(r_ij^2 + xi)).
inline double av_mu(double h, double v_dot_r, double c_i, double c_j, double r2, double xi) {
  return 2.0 * h * v_dot_r / ((c_i + c_j) * (r2 + xi));
}
// Eq. 12 with the dissipative sign (docs/conventions.md): eta_ij = alpha |mu| + beta mu^2,
// applied to approaching pairs only.
inline double av_eta(double mu, double alpha, double beta) {
  return alpha * std::abs(mu) + beta * mu * mu;
}
// Eq. 14: the pressure term with artificial viscosity.
inline double pressure_term(double p_i, double rho_i, double p_j, double rho_j, double eta) {
  return (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)) * (1.0 + eta);
}
// Signal speed of a pair for the Courant limit: the sound speed raised by the
// viscous pressure (1 + eta) plus the approach speed.
inline double signal_speed(double c_i, double c_j, double eta, double approach) {
  return std::max(c_i, c_j) * std::sqrt(1.0 + eta) + approach;
}
}  // namespace pair

// Shakura & Sunyaev (paper Sect. 3): nu = alpha_ss c_s H, H = r_xy c_s / sqrt(M1 / r_xy).
inline double shakura_sunyaev_nu(double alpha_ss, double c_s, double r_xy, double m1) {
  return alpha_ss * c_s * (r_xy * c_s / std::sqrt(m1 / r_xy));
}

struct HydroConfig {
  int dimensions = 3;
  double h = 0.005;
  double gamma = 1.01;
  double alpha = 1.0, beta = 2.0;
  double xi = 0.01 * 0.005 * 0.005;  // absolute (code units of length^2)
  bool artificial_viscosity = true;
  bool physical_viscosity = false;
  // Physical viscosity split off the hydro step ([viscosity] integrator =
  // "rkl2"): compute() leaves it out (no stress pass, no term, no C_v h^2/nu
  // limit) and compute_viscous() evaluates it alone.
  bool viscous_split = false;
  ViscosityLaw viscosity_law = ViscosityLaw::kShakuraSunyaev;
  double alpha_ss = 0, nu = 0, zeta_v = 0;
  double central_mass = 1.0;  // M1 for the Shakura-Sunyaev H
  KernelKind kernel = KernelKind::kM4CubicSpline;
  double courant = 0.3, viscous_factor = 0.25;
  // Block steps with the time-step limiter: the force passes also gather each
  // active particle's shortest neighbour step (p.tick_neighbour) and push to
  // every neighbour the Courant step its pair signal speed asks for
  // (p.dt_signal, a minimum), for Simulation::step_block.
  bool limiter = false;
  // The block hierarchy's tick (time units) and the limiter's wake ratio, set
  // by Hydro::set_limiter_clock for each big step: a pair pushes its Courant
  // step dt into neighbour j only where tick_length_j limiter_tick >
  // limiter_ratio dt, the wake-up's test. Infinite: every pair pushes.
  double limiter_tick = HUGE_VAL, limiter_ratio = 4;
  // The per-particle dissipation rate (p.heating, snapshot DissipationRate):
  // summed by the force passes only where the scene asks for it.
  bool dissipation_rate = false;
  // Variable smoothing length ([sph] smoothing = "adaptive"): h_i = eta
  // (m_i / rho_i)^(1/d) solved with rho_i by Newton-Raphson, and the grad-h
  // terms Omega_i in the forces (docs/physics.md). The paper's h is fixed.
  bool adaptive_h = false;
  double xi_factor = 0.01;     // xi in units of h_ij^2 (adaptive h)
  double h_factor = 1.2;       // eta, from the target neighbour number
  double h_min = 0, h_max = 1; // absolute bounds on h_i
  double h_tolerance = 1e-4;   // relative change of h that ends the iteration
  Domain domain;               // for the adaptive neighbour levels
  // Fixed h on global steps ([sph] list_skin): the skin of the pair lists
  // kept across evaluations (VerletLists, absolute length), or 0: none, the
  // density pass records each evaluation's lists from the grid scan (and
  // always with block steps; adaptive h has its own below).
  double list_skin = 0;
  // Adaptive h on global steps: the kept lists' skin in units of each h_i
  // (VerletLists: candidates within (2.2 + skin) h_i), or 0: none.
  double adaptive_list_skin = 0;

  static HydroConfig from_scene(const Scene& s);
};

// The scene's box and periodicity as the neighbour search needs them.
Domain scene_domain(const Scene& s);
// eta of h = eta (m/rho)^(1/d) for a target neighbour number N inside the
// support 2h: N = V_d (2 eta)^d (eta = 1.2 gives 4.8, 18.1, 57.9 in 1-3 D).
double smoothing_factor(double neighbours, int dim);

// Per-particle viscous quantities, allocated only when physical viscosity is on.
// Indices of the particles whose forces are due (block time-steps); nullptr
// everywhere means all particles.
using ActiveSet = std::vector<std::size_t>;

struct ViscousState {
  // Stress t_i / rho_i^2 (symmetric: xx, yy, zz, xy, xz, yz), Eqs. 16, 19.
  std::vector<double> sxx, syy, szz, sxy, sxz, syz;
  std::vector<double> nu;  // kinematic viscosity
  // Split viscosity only (Hydro::compute_viscous): the viscous accelerations
  // (Eq. 20) and heating rate of each particle.
  std::vector<double> ax, ay, az, du;
  void resize(std::size_t n);
};

// How often the adaptive-h density pass held a particle at a floor or bound
// (reported by the run, docs/robustness.md): Omega raised to 0.1, h at h_max,
// h at h_min. Zero with fixed h.
struct HydroFloors {
  std::uint64_t omega_floor = 0, h_max = 0, h_min = 0;
};

// One per-particle array a pass writes (8-byte elements, double or uint64),
// for a share to send: its values at the indices of a cut.
struct SharedField {
  unsigned char* data;
  template <class T>
  explicit SharedField(std::vector<T>& v) : data(reinterpret_cast<unsigned char*>(v.data())) {
    static_assert(sizeof(T) == 8, "a shared field has 8-byte elements");
  }
};

// This process's part of a force evaluation spread over processes
// (Hydro::compute, Hydro::compute_viscous): a cut of the active set where every
// process holds every particle, or the owned particles of a domain with a halo.
struct HydroShare {
  ActiveSet mine;
  // After a pass over `mine`: the fields it wrote of those particles onto the
  // other processes' copies of them; `last` after the force pass that ends an
  // evaluation.
  std::function<void(const std::vector<SharedField>& written, bool last)> exchange;
  // Adaptive h on a domain: the whole run's figures the levels are laid out from.
  const SpreadFigures* figures = nullptr;
};

class Hydro {
 public:
  explicit Hydro(const HydroConfig& c);
  // Density, pressure, sound speed, (shear), accelerations, du/dt and the
  // Courant / viscous time-step limits (into p.dt_limit). Uses p.vx.. as the
  // velocities at the force time.
  // With `active`, only those particles get new densities and forces; the
  // others' densities and pressures are their last ones.
  // With `share` (a run spread over processes), the density and force passes
  // run on share->mine alone, and share->exchange after each sends their
  // results to the other processes' copies; so does the stress pass where
  // there is no `active` (else it runs on every particle, whole). The floors
  // count share->mine only.
  void compute(Particles& p, const NeighbourGrid& grid, const ActiveSet* active = nullptr,
               const HydroShare* share = nullptr);
  // Density and equation of state only.
  void compute_density(Particles& p, const NeighbourGrid& grid);
  // Split viscosity (config().viscous_split): the stress of every particle
  // from its current p.vx.., then the physical-viscosity accelerations and
  // heating alone into viscous().ax, .ay, .az, .du (the parabolic operator of
  // a super-time-stepping stage). Densities, sound speeds (hence the
  // alpha-law nu) and h are those of the last compute(); `grid` must be built
  // on the current positions (fixed h; adaptive h bins by h itself).
  // With `share`, each of its two passes runs on share->mine and is exchanged.
  void compute_viscous(Particles& p, const NeighbourGrid& grid, const HydroShare* share = nullptr);
  // The two halves of compute_viscous, so that the stress and the pair velocities of the
  // heating may come from different velocity fields (the super-step's energy-conserving
  // heating, super_time_stepping.cpp): the stress from the current p.vx.., then the
  // accelerations and heating from the stored stress with the then-current p.vx.. as the pair
  // velocities. Positions must not change between the two.
  void compute_viscous_stress(Particles& p, const NeighbourGrid& grid, const HydroShare* share = nullptr);
  void compute_viscous_rates(Particles& p, const NeighbourGrid& grid, const HydroShare* share = nullptr);
  // A super-step's evaluations all see the same positions: with fixed h, the
  // neighbour lists of every particle (of share->mine) are recorded once on
  // `grid`, and the compute_viscous* calls read them instead of searching
  // (the same pairs in the same order: bitwise the same sums) until
  // forget_viscous_lists() or the next compute(). Nothing with adaptive h.
  void record_viscous_lists(const Particles& p, const NeighbourGrid& grid, const HydroShare* share = nullptr);
  void forget_viscous_lists(const Particles& p);
  // Fixed h with kept pair lists (config().list_skin > 0) on one process:
  // whether those kept from an earlier compute() still hold every pair of
  // p's positions. If true, the next compute() without `active` or `share`
  // takes its lists from them and does not read its grid (which need not be
  // rebuilt); else it builds them from its grid.
  bool lists_hold(const Particles& p);
  // The kept lists' builds so far and candidates of the last (benchmarks).
  std::size_t list_builds() const { return kept_.builds(); }
  std::size_t list_candidates() const { return kept_.candidates(); }
  // Adaptive h with kept lists: the particles whose h iteration outgrew the
  // kept reach and were solved again from a scan, so far.
  std::size_t list_rescans() const { return rescans_; }
  const HydroConfig& config() const { return cfg_; }
  // HydroConfig::limiter_tick and limiter_ratio from now on (the passes
  // composed again where they change: once per run at a fixed big step).
  void set_limiter_clock(double tick, double ratio);
  const ViscousState& viscous() const { return visc_; }
  // The floors that bound in the last compute() or compute_density().
  const HydroFloors& floors() const { return floors_; }
  // Particle i's neighbours in the last density pass (a measure of its cost).
  std::size_t neighbour_count(std::size_t i) const { return list_.count(i); }
  // Adaptive h: the radius particle i's last density pass gathered within
  // (the h iteration's widest), or where it kept no list (a grid wrapping at
  // that radius, or the iteration's cap) the widest any gather reaches,
  // 2 h_max. A halo that holds every particle within it holds all i read.
  double gathered_within(std::size_t i) const { return list_.has(i) ? list_.radius(i) : widest_gather(); }
  double widest_gather() const { return 2.0 * cfg_.h_max * (1 + 1e-12); }
  // The radius of the density pass's first gather for a particle of this h
  // (1.1 times the support at h clamped to h_min, hydro_density.cpp): while
  // h grows less than a tenth, the only one.
  double first_gather(double h) const { return 1.1 * 2.0 * std::max(h, cfg_.h_min); }
  // Fixed h: the kernel support 2h, the width of the caller's grid. With
  // adaptive h the caller's grid is not used (Hydro bins by h itself).
  double support_radius() const { return 2.0 * cfg_.h; }
  bool adaptive_h() const { return cfg_.adaptive_h; }
  double kernel_w(double r) const;  // W(r, h), for tests and boundaries

  // A pass over a neighbour search: the grid of fixed h or the levels of adaptive h.
  template <class Search>
  using DensityPassOn = std::function<void(Particles&, const Search&, const ActiveSet*, HydroFloors&)>;
  template <class Search>
  using PassOn = std::function<void(Particles&, const Search&, ViscousState&, const ActiveSet*)>;

 private:
  void compose_passes();  // the passes of cfg_
  // The fields each pass writes of the particles it runs on (density_pass,
  // store_forces, store_stress, store_viscous_rates): what a share sends.
  std::vector<SharedField> density_fields(Particles& p) const;
  std::vector<SharedField> force_fields(Particles& p) const;
  std::vector<SharedField> stress_fields();
  std::vector<SharedField> rate_fields();

  HydroConfig cfg_;
  ViscousState visc_;
  HydroFloors floors_;
  // The lists the density pass records (both smoothings); fixed h: the
  // passes over the caller's grid.
  NeighbourList list_;
  bool viscous_listed_ = false;  // list_ holds record_viscous_lists()'s lists
  VerletLists kept_;             // config().list_skin > 0
  bool kept_hold_ = false;       // lists_hold() said so for the next compute()
  std::vector<char> outgrown_;   // adaptive h with kept lists: ListedLevels::outgrown
  std::size_t rescans_ = 0;      // list_rescans()
  DensityPassOn<ListedGrid> density_pass_;
  PassOn<ListedGrid> gradient_pass_, force_pass_;
  PassOn<ListedGrid> viscous_gradient_, viscous_force_;  // split viscosity
  // Adaptive h: the same three passes over the levels of h.
  LevelGrid levels_;
  DensityPassOn<ListedLevels> adaptive_density_;
  PassOn<ListedLevels> adaptive_gradient_, adaptive_force_;
  PassOn<ListedLevels> adaptive_viscous_gradient_, adaptive_viscous_force_;
};

}  // namespace sphdisc
