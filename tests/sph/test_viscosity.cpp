// Physical viscosity (paper Eqs. 15-22, Flebbe et al. 1994) on problems with
// known answers: uniform flow and rigid rotation have no shear stress; the
// stress is symmetric and traceless; a shear wave decays at nu k^2; a viscous
// ring spreads as Lynden-Bell & Pringle (1974); viscous heating equals the
// kinetic energy lost.
#include <gtest/gtest.h>

#include <cmath>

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

TEST(Viscosity, RingSpreadsAsLyndenBellPringle) {
  Scene s = load_scene(kScenes + "viscous-ring.toml");
  Simulation sim(s);
  const double R0 = s.setup_params.at("radius"), M = s.setup_params.at("ring_mass"), tau0 = s.setup_params.at("tau0");
  auto profile_error = [&](double tau) {
    // Sigma in annuli of width 0.03 over [0.4, 1.8] against the analytic ring.
    const double lo = 0.4, w = 0.03;
    const int nb = 46;
    std::vector<double> mass(nb, 0.0);
    const auto& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int k = static_cast<int>((std::hypot(p.x[i], p.y[i]) - lo) / w);
      if (k >= 0 && k < nb) mass[k] += p.mass[i];
    }
    double diff = 0, norm = 0;
    for (int k = 0; k < nb; ++k) {
      const double r = lo + (k + 0.5) * w;
      const double exact = analytic::spreading_ring_sigma(r, tau, R0, M);
      diff += std::abs(mass[k] / (2 * M_PI * r * w) - exact);
      norm += exact;
    }
    return diff / norm;
  };
  auto inner_mass_and_outer_j = [&]() {
    const auto& p = sim.particles();
    double m_in = 0, j_out = 0, m = 0, j = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double R = std::hypot(p.x[i], p.y[i]), ji = p.mass[i] * (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]);
      m += p.mass[i];
      j += ji;
      if (R < 0.8 * R0) m_in += p.mass[i];
      if (R > 1.2 * R0) j_out += ji;
    }
    return std::make_pair(m_in / m, j_out / j);
  };
  const double e_start = profile_error(tau0);
  const auto [min0, jout0] = inner_mass_and_outer_j();
  const double nu = s.nu;
  const double t1 = 0.5 * s.end_time, t2 = s.end_time;
  sim.advance_to(t1);
  const double e1 = profile_error(tau0 + 12 * nu * t1 / (R0 * R0));
  sim.advance_to(t2);
  const double e2 = profile_error(tau0 + 12 * nu * t2 / (R0 * R0));
  const auto [min2, jout2] = inner_mass_and_outer_j();
  std::printf("ring L1 error: start %.3f, tau %.3f: %.3f, tau %.3f: %.3f\n", e_start,
              tau0 + 12 * nu * t1, e1, tau0 + 12 * nu * t2, e2);
  std::printf("mass inside 0.8 R0: %.4f -> %.4f (analytic 0.0119 -> 0.0530); angular momentum "
              "outside 1.2 R0: %.4f -> %.4f (analytic 0.0148 -> 0.0675)\n", min0, min2, jout0, jout2);
  // Binning a lattice of circles spaced 0.015 into 0.03 annuli already costs
  // ~5% (e_start). The SPH ring also carries radial velocity noise (rms a few
  // per cent of v_K after two orbits) from the torque switching on at t = 0,
  // which the analytic solution (circular orbits throughout) does not have.
  // Measured: 0.10 after one orbit, 0.23 after two; stated bounds 0.15 / 0.30.
  EXPECT_LT(e_start, 0.06);
  EXPECT_LT(e1, 0.15);
  EXPECT_LT(e2, 0.30);
  // Viscous spreading: the inner flank's mass drifts in while angular momentum
  // is carried out (in the analytic solution the mass fraction inside
  // 0.8 R0 grows 0.012 -> 0.053 and the angular momentum fraction outside
  // 1.2 R0 0.015 -> 0.068 over this interval; we ask for at least half of each
  // growth, which an inviscid ring (no change) fails).
  EXPECT_GT(min2 - min0, 0.5 * (0.0530 - 0.0119));
  EXPECT_GT(jout2 - jout0, 0.5 * (0.0675 - 0.0148));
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
