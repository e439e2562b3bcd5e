#pragma once
// Stability at the extremes: short runs of a base scene with
// one parameter pushed to an extreme (gamma, alpha_ss, the injection Mach
// number at L1, q, h), each checked to run cleanly or to stop naming the limit
// it hit. docs/stability.md has the matrix and the measured outcomes;
// `sphdisc stability` runs it.
//
// A case passes ("ok") when it reaches its end time with
//  * every particle value finite (check_health after every step),
//  * the particle count never above [sph] max_particles (check_health) nor
//    above the bound given here,
//  * the time-step never below [time] min_dt (check_health) nor, with global
//    steps, below min_dt_ratio times the first step's (with block steps the
//    smallest particle step paces only that particle),
//  * the energy budget closed within energy_tolerance: with E = sum m (v^2/2 +
//    eps + Phi_eff) (Simulation::energies), the residual E(t) - E(0) - A(t) + D(t),
//    where A sums m e of every particle over the step in which it first appears
//    (injected) and D sums m e of every particle over the last step it was seen
//    in (accreted or ejected), divided by the energy throughput
//    |E(0)| + sum |m e| over A and D and the particles present at the end
//    (global steps only, see StabilityBounds::stepping).
// It "stopped" when check_health (or the integrator) threw: the message names
// the limit (NaN/infinite field, min_dt, max_particles). It "failed" when it
// ran to the end but broke one of the bounds above.
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace sphdisc::studies {

struct StabilityCase {
  std::string name;                    // e.g. "gamma=1.0001"
  std::string varied;                  // the parameter pushed: gamma, alpha_ss, mach, q, h; "product" for the product
  std::vector<std::string> overrides;  // section.key=value on the base scene
  bool fast = false;                   // cheap enough for the unit tests
  // The product's settings, one per parameter, in a fixed order: gamma,
  // alpha_ss, mach, q, h_factor (the factor on the base h) and outer_radius
  // (in d12 where the case sets it, empty where it keeps the base scene's).
  // Empty for the one-at-a-time matrix. stability_csv writes a column for each.
  std::vector<std::pair<std::string, std::string>> settings;
};

struct StabilityBounds {
  double end_time = 1.0;
  // [time] stepping for every case; empty: the base scene's. The energy bound
  // applies to global steps only: with block steps the budget is closed at
  // big-step boundaries (max_dt apart), so particles injected or removed inside
  // a big step are counted with energies up to a big step away from the event
  // and the residual measures that bookkeeping more than the integrator (it is
  // still reported).
  std::string stepping = "global";
  std::size_t max_particles = 200000;
  double min_dt_ratio = 1e-4;
  double energy_tolerance = 0.05;
  // Work budget per case in particle-updates plus particle-drifts
  // (Simulation::set_update_limit; 0: none): a case whose
  // steps shrink on many particles at once would otherwise only slow down; it
  // stops instead, naming the smallest step and the limit that sets it.
  std::uint64_t max_updates = 500000000;
};

struct StabilityOutcome {
  StabilityCase c;
  std::string status;     // "ok", "stopped", "failed"
  std::string message;    // for stopped/failed: what was hit
  double time_reached = 0;
  std::size_t steps = 0;
  std::size_t particles_final = 0, particles_max = 0;
  std::size_t injected = 0, accreted = 0, ejected = 0;
  double dt_first = 0, dt_min = 0;
  double energy_residual = 0;  // relative, see above
  double wall_s = 0;
};

// The matrix around a base scene: each extreme alone, the rest as the base
// has it. Mach cases set injection.velocity_kms = M c_s(T_inj) with
// c_s = sqrt(gamma k T_inj / (mu m_p)); q cases set binary.m2_msun = q m1 and
// keep the base scene's other numbers (outer radius included); h cases scale
// h with the accretion radius kept in code units.
// `gamma`, `mu`, `t_inj_K`, `m1_msun`, `h`, `r_acc` are the base scene's.
std::vector<StabilityCase> stability_matrix(double gamma, double mu, double t_inj_K, double m1_msun,
                                            double h, double r_acc);

// The full product around the same base scene: gamma in {1.0001, 1.01, 5/3}
// x alpha_ss in {0, 1} x Mach in {1, 14, 50} x q in {0.05, 1, 10} x h in
// {0.5, 1, 2} h0, 162 cases. Every case sets gas.gamma and the viscosity;
// the Mach number is taken at the case's own gamma (velocity_kms = M
// c_s(gamma, T_inj)); q != 1 sets binary.m2_msun and the outer radius 1.2
// x_L1(q) (q = 1 keeps the base scene's binary and outer radius); h != h0
// scales h with the accretion radius kept in code units, as the matrix does.
// Names list every setting, e.g.
// "gamma=1.01,alpha_ss=0,mach=14,q=0.05,h=0.5h0,outer=1.2xL1".
std::vector<StabilityCase> stability_product(double gamma, double mu, double t_inj_K, double m1_msun, double h,
                                             double r_acc);

// Whether a product case matches `filter`: comma-separated parameter=value
// terms (gamma, alpha_ss, mach, q, h), all of which must hold; values compare
// as numbers to 1e-4 relative (h takes the factor, "0.5" or "0.5h0"). An empty
// filter matches everything. Throws InputError naming the term when a term is
// malformed or names an unknown parameter, and for a case without settings.
bool stability_case_matches(const StabilityCase& c, const std::string& filter);

// Runs one case of the scene file `scene_path` (base overrides first).
StabilityOutcome run_stability_case(const std::string& scene_path, const std::vector<std::string>& base_overrides,
                                    const StabilityCase& c, const StabilityBounds& b);

std::string stability_csv(const std::vector<StabilityOutcome>& rows);

}  // namespace sphdisc::studies
