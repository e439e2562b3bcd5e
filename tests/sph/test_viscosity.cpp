// Physical viscosity (paper Eqs. 15-22, Flebbe et al. 1994) on problems with
// known answers: uniform flow and rigid rotation have no shear stress; the
// stress is symmetric and traceless; a shear wave decays at nu k^2; a viscous
// ring spreads as Lynden-Bell & Pringle (1974); viscous heating equals the
// kinetic energy lost.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "sphdisc/analytic.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {
const std::string kScenes = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/";

// An open 3-D lattice with a constant-nu viscosity and a given linear velocity field.
Simulation lattice_with_flow(const std::function<Vec3(const Vec3&)>& v, double zeta_v = 0) {
  // Box [0, 2]^3: the interior [0.55, 1.45] is two supports (4h) from the edges,
  // so the neighbours of interior particles have edge-free densities too.
  Scene s = parse_scene(R"(
[physics]
frame = "none"
artificial_viscosity = false
[sph]
h = 0.12
[viscosity]
enabled = true
law = "constant"
nu = 0.01
[boundaries]
box_min = [0, 0, 0]
box_max = [2, 2, 2]
[initial]
setup = "lattice"
spacing = 0.1
density = 1.0
pressure = 1.0
)", "lattice");
  s.zeta_v = zeta_v;
  Particles p = make_initial_particles(s, Units::from_binary(1, 1, 1e11, s.gamma));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 u = v(Vec3(p.x[i], p.y[i], p.z[i]));
    p.vx[i] = u.x();
    p.vy[i] = u.y();
    p.vz[i] = u.z();
  }
  return Simulation(s, p);
}

// Interior particles: their whole kernel support lies inside the lattice.
bool interior(const Particles& p, std::size_t i) {
  for (double c : {p.x[i], p.y[i], p.z[i]})
    if (c < 0.55 || c > 1.45) return false;
  return true;
}

double max_stress(const Simulation& sim, bool interior_only) {
  const auto& vs = sim.hydro().viscous();
  double m = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) {
    if (interior_only && !interior(sim.particles(), i)) continue;
    for (const auto* c : {&vs.sxx, &vs.syy, &vs.szz, &vs.sxy, &vs.sxz, &vs.syz}) m = std::max(m, std::abs((*c)[i]));
  }
  return m;
}
}  // namespace

TEST(Viscosity, UniformFlowHasNoStress) {
  // The difference form of Eq. 18 is exactly zero for uniform flow, everywhere
  // (edges included): v_j - v_i = 0 term by term.
  const Simulation sim = lattice_with_flow([](const Vec3&) { return Vec3(0.3, -0.2, 0.1); });
  EXPECT_EQ(max_stress(sim, false), 0.0);
}

TEST(Viscosity, RigidRotationHasNoShearStress) {
  // v = Omega x r: antisymmetric gradient, so sigma = V + V^T = 0 wherever the
  // SPH sum sum_j V_j r_ij (x) grad W is isotropic (lattice interior). Scale:
  // a shear of the same size, 2 Omega nu / rho = 0.02; round-off ~1e-16 of it.
  const Simulation sim = lattice_with_flow([](const Vec3& r) { return Vec3(-(r.y() - 1.0), r.x() - 1.0, 0.0); });
  EXPECT_LT(max_stress(sim, true), 1e-14);
  // A true shear of the same magnitude is seen at 0.01 (nu * dv_y/dx / rho).
  const Simulation shear = lattice_with_flow([](const Vec3& r) { return Vec3(0.0, r.x(), 0.0); });
  EXPECT_NEAR(max_stress(shear, true), 0.01, 0.01 * 0.05);
}

TEST(Viscosity, StressIsSymmetricAndTraceless) {
  // Symmetry is structural (six stored components); the trace of Eq. 19 is
  // zero for zeta_v = 0 whatever the flow, and zeta_v div v * 3 otherwise.
  auto flow = [](const Vec3& r) { return Vec3(std::sin(3 * r.y()), r.x() * r.z(), std::cos(2 * r.x()) + r.z()); };
  const Simulation sim = lattice_with_flow(flow);
  const auto& vs = sim.hydro().viscous();
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) {
    worst = std::max(worst, std::abs(vs.sxx[i] + vs.syy[i] + vs.szz[i]));
    scale = std::max(scale, std::abs(vs.sxy[i]));
  }
  EXPECT_LT(worst, 1e-14 * scale);
  const Simulation bulk = lattice_with_flow(flow, 0.05);
  double trace = 0;
  for (std::size_t i = 0; i < bulk.particles().size(); ++i)
    trace = std::max(trace, std::abs(bulk.hydro().viscous().sxx[i] + bulk.hydro().viscous().syy[i] + bulk.hydro().viscous().szz[i]));
  EXPECT_GT(trace, 1e-6);  // the bulk term is really there when asked for
}

TEST(Viscosity, ShearWaveDecaysAtNuKSquared) {
  Scene s = load_scene(kScenes + "shear-decay.toml");
  Simulation sim(s);
  const double L = s.box_max[0] - s.box_min[0], k = 2 * M_PI / L;
  auto amplitude = [&]() {
    const auto& p = sim.particles();
    double a = 0;
    for (std::size_t i = 0; i < p.size(); ++i) a += p.vy[i] * std::sin(k * (p.x[i] - s.box_min[0]));
    return 2 * a / p.size();
  };
  const double a0 = amplitude();
  sim.advance_to(s.end_time);
  const double rate = std::log(a0 / amplitude()) / s.end_time;
  const double expected = s.nu * k * k;
  std::printf("shear-wave decay rate %.5f, nu k^2 = %.5f (%+.2f%%), 50 x 50 particles, h = 1.2 dx\n", rate,
              expected, 100 * (rate / expected - 1));
  EXPECT_NEAR(rate, expected, 0.05 * expected);  // the issue's 5%
}

TEST(Viscosity, HeatingEqualsKineticEnergyLost) {
  // Isolated shearing box: no AV, no external field; viscous heating is the only
  // way kinetic energy turns into heat (compression is tiny), and the
  // pair-wise form conserves the sum. Tolerance: the leapfrog error of the
  // total (1e-3 of the kinetic energy lost).
  Scene s = load_scene(kScenes + "shear-decay.toml");
  Simulation sim(s);
  const Energies e0 = sim.energies();
  sim.advance_to(0.5);
  const Energies e1 = sim.energies();
  const double lost = e0.kinetic - e1.kinetic, heat = e1.thermal - e0.thermal;
  std::printf("kinetic energy lost %.6e, heat gained %.6e\n", lost, heat);
  ASSERT_GT(lost, 0.1 * e0.kinetic);
  EXPECT_NEAR(heat, lost, 1e-3 * lost);
}

// ---- Split viscosity, RKL2 super-time-stepping -----------------------------
namespace {
// The shear wave run with overrides: its decay rate over [0, T], the energy
// changes, and the steps and RKL2 stages taken.
struct ShearRun {
  double rate = 0, lost = 0, heat = 0, amplitude = 0;
  std::size_t steps = 0;
  std::uint64_t stages = 0;
  double dt_explicit = 0;  // C_v h^2 / nu
};
ShearRun shear_run(const std::vector<std::string>& overrides, double T) {
  Scene s = load_scene(kScenes + "shear-decay.toml", overrides);
  Simulation sim(s);
  const double L = s.box_max[0] - s.box_min[0], k = 2 * M_PI / L;
  auto amplitude = [&]() {
    const auto& p = sim.particles();
    double a = 0;
    for (std::size_t i = 0; i < p.size(); ++i) a += p.vy[i] * std::sin(k * (p.x[i] - s.box_min[0]));
    return 2 * a / p.size();
  };
  const double a0 = amplitude();
  const Energies e0 = sim.energies();
  sim.advance_to(T);
  const Energies e1 = sim.energies();
  ShearRun r;
  r.amplitude = amplitude();
  r.rate = std::log(a0 / r.amplitude) / T;
  r.lost = e0.kinetic - e1.kinetic;
  r.heat = e1.thermal - e0.thermal;
  r.steps = sim.steps();
  r.stages = sim.viscous_stages();
  r.dt_explicit = s.viscous_factor * s.h * s.h / s.nu;
  return r;
}
const std::string kRKL2 = "viscosity.integrator=\"rkl2\"";
}  // namespace

TEST(Viscosity, Rkl2StageCountFromTheStabilityBound) {
  // (s^2 + s - 2) / 4 >= dt / dt_par with the least such s (MBA14): s = 2 up to
  // ratio 1, 3 up to 2.5, 4 up to 4.5; 30 needs s = 11 (ratio 32.5), not 10 (27).
  EXPECT_EQ(rkl2_stages(0.5), 2);
  EXPECT_EQ(rkl2_stages(1.0), 2);
  EXPECT_EQ(rkl2_stages(1.01), 3);
  EXPECT_EQ(rkl2_stages(2.5), 3);
  EXPECT_EQ(rkl2_stages(4.5), 4);
  EXPECT_EQ(rkl2_stages(30.0), 11);
}

TEST(Viscosity, Rkl2ShearWaveDecaysAtNuKSquaredAboveTheExplicitLimit) {
  // The hydro step of this box is Courant-limited at 0.3 h / c_s = 0.19 once
  // max_dt allows it: 13x the explicit viscous step 0.25 h^2 / nu = 0.0144,
  // and max_dt = 0.45 at Courant 0.9 gives 31x. The decay rate must stay
  // within the explicit test's 5% of nu k^2, and the run must really take
  // steps that long (a split that fell back to short steps, or an integrator
  // that ignored the viscous terms, fails).
  for (const auto& [courant, max_dt] : {std::pair{"0.3", "0.2"}, std::pair{"0.9", "0.45"}}) {
    const ShearRun r = shear_run({kRKL2, std::string("time.courant=") + courant, std::string("time.max_dt=") + max_dt},
                                 1.0);
    const double expected = 0.01 * 4 * M_PI * M_PI;
    const double dt = 1.0 / r.steps;
    std::printf("rkl2 shear wave: %zu steps (dt %.3f = %.1f x explicit), %llu stages, rate %.5f, nu k^2 %.5f (%+.2f%%)\n",
                r.steps, dt, dt / r.dt_explicit, static_cast<unsigned long long>(r.stages), r.rate, expected,
                100 * (r.rate / expected - 1));
    EXPECT_GT(dt, 10 * r.dt_explicit);
    EXPECT_NEAR(r.rate, expected, 0.05 * expected);
  }
}

TEST(Viscosity, Rkl2IsSecondOrderInTheStep) {
  // Fixed steps dt = max_dt (Courant 0.9 allows 0.57) of 0.2 and 0.05 against
  // a reference at 0.0125, stage counts chosen as in use (s = 5 and 3). The
  // amplitude error must fall ~16x (dt^2) over the 4x in dt; bounds [10, 45],
  // orders 1.66 to 2.75: first order (4x) fails, and so would an error that
  // vanished (a test that compares a run with itself). The RKL2 stability
  // polynomial alone predicts 2.8e-7 at dt 0.2 for this mode
  // (docs/physics.md); the split run's error must be of that size
  // (bounds [0.3, 1.5] of it).
  auto amp = [&](double dt) {
    char a[64];
    std::snprintf(a, sizeof a, "time.max_dt=%.6g", dt);
    const ShearRun r = shear_run({kRKL2, "time.courant=0.9", a}, 1.0);
    EXPECT_NEAR(1.0 / r.steps, dt, 1e-9) << "steps not uniform";
    return r.amplitude;
  };
  const double ref = amp(0.0125);
  const double e1 = std::abs(amp(0.2) - ref), e3 = std::abs(amp(0.05) - ref);
  std::printf("rkl2 shear-wave amplitude error at dt 0.2 / 0.05: %.3e / %.3e (ratio %.1f, order %.2f)\n", e1, e3,
              e1 / e3, std::log(e1 / e3) / std::log(4.0));
  EXPECT_GT(e1 / e3, 10.0);
  EXPECT_LT(e1 / e3, 45.0);
  EXPECT_GT(e1 / 2.85e-7, 0.3);
  EXPECT_LT(e1 / 2.85e-7, 1.5);
}

TEST(Viscosity, Rkl2HeatingEqualsKineticEnergyLost) {
  // The split conserves the pair-wise energy of Eq. 22 up to the truncation
  // error of RKL2 and the leapfrog, second order in the step. The explicit
  // test's bound, 1e-3 of the kinetic energy lost, at 13x the explicit step
  // (measured 2.4e-4), and the error must fall at least 8x at a quarter of the
  // step (dt^2: 16x; measured 13x). A heating left out or counted twice fails
  // by 100%.
  const ShearRun coarse = shear_run({kRKL2, "time.max_dt=0.2"}, 0.5);
  const ShearRun fine = shear_run({kRKL2, "time.max_dt=0.05"}, 0.5);
  const double ec = coarse.heat / coarse.lost - 1, ef = fine.heat / fine.lost - 1;
  std::printf("rkl2: heat gained / kinetic energy lost - 1 = %+.2e at dt 0.19, %+.2e at dt 0.05\n", ec, ef);
  ASSERT_GT(coarse.lost, 0.1 * 0.5 * 0.01 * 0.01 * 0.5);  // a decayed wave: 10% of the initial kinetic energy
  EXPECT_LT(std::abs(ec), 1e-3);
  EXPECT_LT(std::abs(ef), std::abs(ec) / 8);
}

TEST(Viscosity, Rkl2OneAndTwoThreadsBitwiseIdentical) {
  // Every RKL2 stage is a per-particle update over the passes' gathers: no
  // reduction whose order depends on the threads (the stage count's minimum is
  // exact). Shear wave at 13x the explicit step, fixed h, then the ring
  // (adaptive h, AV on).
  auto state = [&](int threads, const std::string& scene, const std::vector<std::string>& o, double t) {
    omp_set_num_threads(threads);
    Simulation sim(load_scene(kScenes + scene, o));
    sim.advance_to(t);
    omp_set_num_threads(1);
    const Particles& p = sim.particles();
    std::vector<double> v;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (double x : {p.x[i], p.vx[i], p.vy[i], p.internal_energy[i]}) v.push_back(x);
    return v;
  };
  for (const auto& [scene, o, t] :
       {std::tuple{std::string("shear-decay.toml"), std::vector<std::string>{kRKL2, "time.max_dt=0.2"}, 0.4},
        std::tuple{std::string("viscous-ring.toml"),
                   std::vector<std::string>{kRKL2, "sph.h=0.036", "initial.spacing=0.03"}, 0.15}}) {
    const auto one = state(1, scene, o, t), two = state(2, scene, o, t);
    ASSERT_EQ(one.size(), two.size()) << scene;
    EXPECT_TRUE(one == two) << scene;
  }
}

// ---- Spreading ring (Lynden-Bell & Pringle 1974) ---------------------------
namespace {
// The ring's cumulative mass fraction F(R) = M(<R)/M at dimensionless time tau
// (the LB&P Sigma integrated by the trapezium rule), tabulated on [0, 4 R0].
struct RingCdf {
  static constexpr int kN = 3000;
  static constexpr double kRmax = 4.0;
  std::vector<double> F;
  explicit RingCdf(double tau) : F(kN + 1, 0.0) {
    const double dr = kRmax / kN;
    double prev = 0;
    for (int k = 1; k <= kN; ++k) {
      const double r = k * dr, f = analytic::spreading_ring_sigma(r, tau, 1.0, 1.0) * 2 * M_PI * r;
      F[k] = F[k - 1] + 0.5 * (prev + f) * dr;
      prev = f;
    }
    for (double& v : F) v /= F[kN];
  }
  double operator()(double r) const {
    const double u = std::clamp(r / kRmax * kN, 0.0, double(kN) - 1e-9);
    const int k = static_cast<int>(u);
    return F[k] + (u - k) * (F[k + 1] - F[k]);
  }
};

// The tau whose LB&P profile best fits the particles' radii (R0 = 1): least
// squares of the empirical F at each particle, (k + 1/2)/N for the k-th
// innermost (equal masses), by golden section on [0.002, 0.2]; and the rms
// residual of F there.
std::pair<double, double> fit_tau(std::vector<double> R) {
  std::sort(R.begin(), R.end());
  auto cost = [&](double tau) {
    const RingCdf F(tau);
    double c = 0;
    for (std::size_t k = 0; k < R.size(); ++k) c += std::pow((k + 0.5) / R.size() - F(R[k]), 2);
    return c / R.size();
  };
  double a = std::log(0.002), b = std::log(0.2);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - g * (b - a), d = a + g * (b - a), fc = cost(std::exp(c)), fd = cost(std::exp(d));
  while (b - a > 1e-5) {
    if (fc < fd) { b = d; d = c; fd = fc; c = b - g * (b - a); fc = cost(std::exp(c)); }
    else { a = c; c = d; fc = fd; d = a + g * (b - a); fd = cost(std::exp(d)); }
  }
  const double tau = std::exp(0.5 * (a + b));
  return {tau, std::sqrt(cost(tau))};
}

struct RingFit {
  double nu = 0, tau_s = 0, worst_rms = 0;
};

// Runs the ring scene with the overrides, fits tau at each snapshot time and
// nu from tau_k = tau_s + 12 nu (t_k - t_s) / R0^2 by linear least squares
// (tau_s, the first snapshot's tau, is fitted: the evolution alone gives nu).
RingFit fit_ring(const std::vector<std::string>& overrides) {
  Scene s = load_scene(kScenes + "viscous-ring.toml", overrides);
  Simulation sim(s);
  std::vector<double> ts, taus;
  RingFit out;
  for (double t : {0.01, 1.667, 3.333, 5.0, 6.667, 8.333, 10.0, 11.667, 13.333}) {
    sim.advance_to(t);
    std::vector<double> R;
    for (std::size_t i = 0; i < sim.particles().size(); ++i) R.push_back(std::hypot(sim.particles().x[i], sim.particles().y[i]));
    const auto [tau, rms] = fit_tau(R);
    ts.push_back(t);
    taus.push_back(tau);
    out.worst_rms = std::max(out.worst_rms, rms);
  }
  const double n = ts.size();
  double st = 0, su = 0, stt = 0, stu = 0;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    st += ts[k]; su += taus[k]; stt += ts[k] * ts[k]; stu += ts[k] * taus[k];
  }
  const double slope = (n * stu - st * su) / (n * stt - st * st);
  out.nu = slope / 12.0;
  out.tau_s = (su - slope * st) / n + slope * ts[0];
  std::printf("ring %s: nu fitted %.4e (%.3f x %.1e), tau %.5f at t = 0.01, %.5f at t = 13.333, worst rms of F %.4f\n",
              overrides.empty() ? "" : overrides.back().c_str(), out.nu, out.nu / s.nu, s.nu, out.tau_s,
              taus.back(), out.worst_rms);
  return out;
}

// The coarse rung of docs/verification.md (spacing 0.03 at the peak, h = 0.036:
// 1,600 particles, seconds).
const std::vector<std::string> kCoarse = {"sph.h=0.036", "initial.spacing=0.03"};
}  // namespace

TEST(Viscosity, RingSpreadsAsLyndenBellPringle) {
  // The scene's weak artificial viscosity (alpha 1, beta 0) spreads the ring
  // too; its share is measured by the same run without the physical
  // viscosity and taken off. Measured (docs/verification.md), total / AV alone
  // / difference: 1.47 / 0.21 / 1.26 at spacing 0.03, 1.16 / 0.078 / 1.08 at
  // 0.015, 1.02 / 0.037 / 0.98 at 0.0075: the physical part's excess falls
  // 3.2x from the first to the second rung, as a second-order error in
  // h / (ring width 0.09) would (4x), and is -2% at the third.
  // Bounds at this rung, half its excess either side: [1.13, 1.39]; a ring
  // spreading 1.5x too fast, not at all, or matching too well fails.
  const RingFit f = fit_ring(kCoarse);
  const RingFit av = fit_ring({kCoarse[0], kCoarse[1], "viscosity.enabled=false"});
  const double physical = (f.nu - av.nu) / 1e-4;
  std::printf("ring, spacing 0.03: nu_fit / nu %.3f, AV alone %.3f, physical part %.3f\n", f.nu / 1e-4, av.nu / 1e-4,
              physical);
  EXPECT_GT(physical, 1.13);
  EXPECT_LT(physical, 1.39);
  // The AV alone: the continuum estimate nu_AV = alpha c_s h / 8 in 2-D
  // (Murray 1996, Monaghan's form), times 2 / gamma for this code's Eq. 14
  // (eta scales 2 p / rho^2 = 2 c_s^2 / (gamma rho) where Monaghan has c_s / rho),
  // is 0.5e-4 at c_s = 0.005, h ~ 0.04; measured 0.21e-4. Bounds [1/4, 1] of
  // the estimate: a shear-blind AV (0) or one with beta = 2 (~1e-4) fails.
  EXPECT_GT(av.nu / 1e-4, 0.125);
  EXPECT_LT(av.nu / 1e-4, 0.5);
  // The fitted start is the initial profile's tau0 = 0.016 within 10%
  // (measured +8% here, +3% at spacing 0.015), and the profile keeps the LB&P
  // shape: the rms of F(R) about the fit stays at what the layout's circles
  // give at the start (steps of up to dr / (sqrt(2 pi) w) = 13% of the mass,
  // rms ~0.03; measured 0.032 at every time).
  EXPECT_NEAR(f.tau_s, 0.016, 0.0016);
  EXPECT_LT(f.worst_rms, 0.04);
  // The same with the split viscosity ([viscosity] integrator = "rkl2"),
  // within the same bounds. The ring's step is set by the orbit
  // (0.25 sqrt(h / |a|) ~ 0.05), 1/60 of the viscous limit C_v h^2 / nu = 3.2
  // at this rung: RKL2 runs at s = 2, and this checks the split, not long
  // steps (the shear wave does those).
  const RingFit split = fit_ring({kCoarse[0], kCoarse[1], kRKL2});
  const double split_physical = (split.nu - av.nu) / 1e-4;
  std::printf("ring, spacing 0.03, rkl2: nu_fit / nu %.3f, physical part %.3f\n", split.nu / 1e-4, split_physical);
  EXPECT_GT(split_physical, 1.13);
  EXPECT_LT(split_physical, 1.39);
  EXPECT_NEAR(split.tau_s, 0.016, 0.0016);
  EXPECT_LT(split.worst_rms, 0.04);
}

TEST(Viscosity, InviscidRingDoesNotSpread) {
  // The same cold ring with neither viscosity: no numerical spreading to speak
  // of (the shipped ring, c_s = 0.037 at gamma 1.4, spread inviscid as fast as
  // nu = 1.2e-4). Bound: 5% of the viscous rate.
  const RingFit f = fit_ring({kCoarse[0], kCoarse[1], "viscosity.enabled=false", "physics.artificial_viscosity=false"});
  EXPECT_LT(std::abs(f.nu), 0.05e-4);
}

namespace {
// The viscous torque the gas outside R receives from the gas inside,
// sum_{R_i > R} m_i (x_i a_y - y_i a_x), for the ring at t = 0 with and
// without viscosity (the difference removes the small pressure torque of the
// discrete layout; gravity is central).
std::vector<double> outer_torque(const std::vector<std::string>& overrides, const std::vector<double>& radii) {
  auto torque = [&](bool viscous) {
    std::vector<std::string> o = overrides;
    if (!viscous) o.push_back("viscosity.enabled=false");
    const Simulation sim(load_scene(kScenes + "viscous-ring.toml", o));
    const auto& p = sim.particles();
    std::vector<double> T(radii.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t k = 0; k < radii.size(); ++k)
        if (std::hypot(p.x[i], p.y[i]) > radii[k]) T[k] += p.mass[i] * (p.x[i] * p.ay[i] - p.y[i] * p.ax[i]);
    return T;
  };
  std::vector<double> T = torque(true);
  const std::vector<double> T0 = torque(false);
  for (std::size_t k = 0; k < T.size(); ++k) T[k] -= T0[k];
  return T;
}
}  // namespace

TEST(Viscosity, RingTorqueIsThreePiNuSigmaRootR) {
  // Keplerian shear, G(R) = 2 pi R nu Sigma R^2 dOmega/dR: the inner gas gives
  // the outer a torque -G = 3 pi nu Sigma R^1/2 (Lynden-Bell & Pringle 1974;
  // Pringle 1981 Eq. 2.3). One force evaluation of the initial ring at spacing
  // 0.0075 (25,000 particles), at R = 0.9, 1, 1.1 (within 1.2 ring widths):
  // for the constant nu of the scene and for the Shakura-Sunyaev law of the
  // paper (nu = alpha_ss c_s H, H = R c_s / sqrt(M1 / R): nu = alpha c_s^2 R^1.5
  // at the initial c_s = 0.005, alpha 4 giving nu(R0) = 1e-4). Each torque is
  // the mean over 9 cuts within +-0.02 of R (a single cut aliases with the
  // layout's circles, +-2%). Measured at spacings 0.015 / 0.0075 / 0.00375 for
  // a single cut: -2.4 / -0.1 / +2.1% at 0.9, +1.9 / +2.0 / +1.6% at 1.0, and
  // +18 / +7.7 / +3.3% at 1.1, where the outer flank's error falls ~2.3x per
  // halving; with the 9 cuts, +2.1 / +2.5 / +4.0% (constant nu) and +2.9 /
  // +3.7 / +5.1% (alpha law) at 0.0075. Bounds 5% at 0.9 and 1.0, 12% at 1.1: a factor 2, an H of R
  // instead of R^1.5, c_s instead of c_s^2 fail them.
  const std::vector<double> radii = {0.9, 1.0, 1.1};
  const double tau0 = 0.016, M = 1e-3, c2 = 2.5e-5;
  for (bool ss : {false, true}) {
    std::vector<std::string> o = {"sph.h=0.009", "initial.spacing=0.0075", "physics.artificial_viscosity=false"};
    if (ss) {
      o.push_back("viscosity.law=\"shakura_sunyaev\"");
      o.push_back("viscosity.alpha_ss=4");
    }
    std::vector<double> cuts;
    for (double R : radii)
      for (int j = -4; j <= 4; ++j) cuts.push_back(R + 0.005 * j);
    const std::vector<double> Tc = outer_torque(o, cuts);
    for (std::size_t k = 0; k < radii.size(); ++k) {
      const double R = radii[k];
      double T = 0, expected = 0;
      for (int j = 0; j < 9; ++j) {
        const double r = cuts[9 * k + j], nu = ss ? 4.0 * c2 * std::pow(r, 1.5) : 1e-4;
        T += Tc[9 * k + j] / 9;
        expected += 3 * M_PI * nu * analytic::spreading_ring_sigma(r, tau0, 1.0, M) * std::sqrt(r) / 9;
      }
      std::printf("%s torque on R > %.1f: %.4e, 3 pi nu Sigma R^1/2 = %.4e (%+.2f%%)\n", ss ? "alpha" : "constant nu",
                  R, T, expected, 100 * (T / expected - 1));
      EXPECT_NEAR(T, expected, (k == 2 ? 0.12 : 0.05) * expected) << (ss ? "alpha law" : "constant nu") << " R = " << R;
    }
  }
}

TEST(Viscosity, ShakuraSunyaevNuPerParticle) {
  // The nu each particle uses under the alpha law against the paper's formula
  // written as alpha c_s^2 / Omega_K(r_xy), Omega_K = sqrt(M1 / r_xy^3), with
  // M1 = 1 / (1 + q) in the binary frame: a block of gas about the primary,
  // off the plane (a 3-D r where r_xy belongs fails it).
  Scene lat = parse_scene(R"(
[physics]
frame = "none"
[sph]
h = 0.024
[boundaries]
box_min = [0.1, -0.1, -0.05]
box_max = [0.3, 0.1, 0.05]
[initial]
setup = "lattice"
spacing = 0.02
density = 1.0
pressure = 1e-3
)", "block");
  for (const char* q : {"binary.m2_msun=0.5", "binary.m2_msun=0.9"}) {
    Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-viscous.toml",
                         {"sph.h=0.024", "viscosity.alpha_ss=0.3", q});
    const Simulation sim(s, make_initial_particles(lat, Units::from_binary(1, 1, 1e11, s.gamma)));
    const auto& p = sim.particles();
    const double M1 = 1.0 / (1.0 + s.q());
    ASSERT_GT(p.size(), 100u);
    double worst = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double rxy = std::hypot(p.x[i], p.y[i]), c = p.sound_speed[i];
      const double expected = 0.3 * c * c / std::sqrt(M1 / (rxy * rxy * rxy));
      worst = std::max(worst, std::abs(sim.hydro().viscous().nu[i] / expected - 1));
    }
    std::printf("q = %.3f: alpha-law nu per particle, worst relative difference %.1e\n", s.q(), worst);
    EXPECT_LT(worst, 1e-12) << q;
  }
}

TEST(Viscosity, SwitchedOffCostsNothing) {
  // alpha_ss = 0 with the viscosity "enabled", or the viscosity disabled: the
  // viscous passes are not composed and their per-particle state not allocated.
  for (const char* ov : {"viscosity.alpha_ss=0", "viscosity.enabled=false"}) {
    Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-viscous.toml",
                         {ov, "sph.h=0.02", "time.end=0.1"});
    Simulation sim(s);
    sim.advance_to(0.1);
    EXPECT_FALSE(sim.hydro().config().physical_viscosity) << ov;
    EXPECT_TRUE(sim.hydro().viscous().nu.empty()) << ov;
  }
  Scene on = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-viscous.toml",
                        {"sph.h=0.02", "time.end=0.1"});
  Simulation sim(on);
  sim.advance_to(0.1);
  EXPECT_EQ(sim.hydro().viscous().nu.size(), sim.particles().size());
}
