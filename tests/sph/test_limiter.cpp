// Block time-steps with the time-step limiter on strong shocks: 1-D shock tubes
// with pressure ratios 1e4 and 1e6 against the exact Riemann solution, and a
// 3-D Sedov-Taylor blast against the similarity solution, each run with global
// steps, block steps and block steps without the limiter. Block steps must be
// as accurate as global steps; without the limiter they must not be (the cold
// gas ahead of the shock sits on long steps and misses the shock's arrival),
// which shows that the tests can fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "riemann.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {

enum class Stepping { kGlobal, kBlock, kBlockNoLimiter };
const char* name(Stepping s) {
  return s == Stepping::kGlobal ? "global" : s == Stepping::kBlock ? "block" : "block, no limiter";
}
std::vector<std::string> stepping_keys(Stepping s) {
  if (s == Stepping::kGlobal) return {"time.stepping=\"global\""};
  return {"time.stepping=\"block\"", std::string("time.limiter=") + (s == Stepping::kBlock ? "true" : "false")};
}

// ---- Shock tubes -------------------------------------------------------------
// Left (rho, p) = (1, 1), right (1, p_right), gamma = 1.4, diaphragm at 0.
// 1-D: the sod.toml layout (equal spacing dx = 0.005, fixed h = 3 dx) to
// t = 0.25. 3-D: a cubic lattice of spacing 0.0125 in [-0.3, 0.3] x [0, 0.1]^2
// (3072 particles), periodic across the tube, fixed h = 1.2 dx (58
// neighbours), to t = 0.15.
struct TubeResult {
  double l1_rho;   // mean |rho - rho_exact| over the window
  double shock_x;  // the rightmost particle denser than the mean of the post- and pre-shock densities
  double shock_exact;
  double peak, rho_star;  // the densest particle right of the contact, and the exact post-shock density
  std::uint64_t wakeups;
};

struct Tube {
  int dim;
  double dx, end, x_lo, x_hi;  // spacing, end time, L1 window
};
constexpr Tube kTube1D{1, 0.005, 0.25, -0.4, 0.6};
// The window starts right of where the left free end's rarefaction has reached.
constexpr Tube kTube3D{3, 0.0125, 0.15, -0.1, 0.25};

Simulation make_tube(const Tube& t, double p_right, Stepping st) {
  // max_dt 0.05: the cold gas would otherwise be allowed steps of the whole run.
  std::vector<std::string> set = {"time.end=" + std::to_string(t.end), "time.max_dt=0.05"};
  for (auto& k : stepping_keys(st)) set.push_back(k);
  if (t.dim == 1) {
    set.push_back("initial.rho_right=1.0");
    set.push_back("initial.p_right=" + std::to_string(p_right));
    return Simulation(load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml", set));
  }
  const std::string text =
      "[gas]\ngamma = 1.4\n"
      "[sph]\ndimensions = 3\nh = " + std::to_string(1.2 * t.dx) + "\n"
      "[physics]\nframe = \"none\"\n"
      "[boundaries]\nperiodic = [false, true, true]\nbox_min = [-0.3, 0.0, 0.0]\nbox_max = [0.3, 0.1, 0.1]\n"
      "[initial]\nsetup = \"lattice\"\nspacing = " + std::to_string(t.dx) + "\ndensity = 1.0\npressure = 1.0\n"
      "amplitude = 0.0\n";
  const Scene s = parse_scene(text, "3-D shock tube (test_limiter)", set);
  Particles p = make_initial_particles(
      s, Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma, s.mean_molecular_weight));
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > 0) p.internal_energy[i] = p_right / (s.gamma - 1.0);  // rho = 1
  return Simulation(s, std::move(p));
}

TubeResult run_tube(const Tube& t, double p_right, Stepping st) {
  Simulation sim = make_tube(t, p_right, st);
  const Scene& s = sim.scene();
  const double kDx = t.dx;
  sim.advance_to(s.end_time);
  const test::ExactRiemann exact({1.0, 0.0, 1.0}, {1.0, 0.0, p_right}, s.gamma);
  // The shock: u* behind it; mass flux gives its speed S = rho* u* / (rho* - rho_R).
  const double g = s.gamma, r = exact.p_star() / p_right;
  const double rho_star = ((g + 1) / (g - 1) * r + 1) / ((g + 1) / (g - 1) + r);  // rho_R = 1
  const double S = rho_star * exact.u_star() / (rho_star - 1.0);
  const auto& p = sim.particles();
  TubeResult out{0, -1e9, S * s.end_time, 0, rho_star, sim.clamps().limiter_wakeups};
  std::size_t n = 0;
  const double mid = 0.5 * (rho_star + 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] > t.x_lo && p.x[i] < t.x_hi) {  // away from the free ends
      out.l1_rho += std::abs(p.density[i] - exact.sample(p.x[i] / s.end_time).rho);
      ++n;
    }
    if (p.density[i] > mid) out.shock_x = std::max(out.shock_x, p.x[i]);
    if (p.x[i] > exact.u_star() * s.end_time) out.peak = std::max(out.peak, p.density[i]);
  }
  out.l1_rho /= static_cast<double>(n);
  std::printf("%d-D tube p_R = %.0e, %-17s: L1(rho) %.4f, shock at %.4f (exact %.4f, error %+.1f dx), peak rho %.3f "
              "(exact %.3f), %llu wake-ups\n",
              t.dim, p_right, name(st), out.l1_rho, out.shock_x, out.shock_exact, (out.shock_x - out.shock_exact) / kDx,
              out.peak, rho_star, static_cast<unsigned long long>(out.wakeups));
  return out;
}

void check_tube(const Tube& t, double p_right) {
  const TubeResult g = run_tube(t, p_right, Stepping::kGlobal), b = run_tube(t, p_right, Stepping::kBlock),
                   nl = run_tube(t, p_right, Stepping::kBlockNoLimiter);
  const double kDx = t.dx;
  // Global steps against the exact solution: the SPH shock is spread over
  // the kernel support 2 h (6 dx in 1-D, 2.4 dx in 3-D); its mid-density
  // point lies within 3 dx of the exact one, and the smoothing lowers the
  // peak of the thin shocked shell (between contact and shock: 9 dx wide in
  // 1-D, 1.5 dx in 3-D, against supports of 6 and 2.4 dx) but never raises it
  // above the jump.
  EXPECT_LT(std::abs(g.shock_x - g.shock_exact), 3 * kDx);
  EXPECT_GT(g.peak, 0.6 * g.rho_star);
  EXPECT_LT(g.peak, 1.02 * g.rho_star);
  // Block steps with the limiter: the same spatial discretisation, with each
  // particle's step within the Courant step of the gas that reaches it, so
  // the time-stepping error stays a small part of the smoothing error: the
  // shock within a fifth of a particle spacing of the global-step one, the
  // peak within 3% and the L1 error (dominated by the smoothing of the shock
  // and the contact) within 10% of it, either way.
  EXPECT_LT(std::abs(b.shock_x - g.shock_x), 0.2 * kDx);
  EXPECT_NEAR(b.peak, g.peak, 0.03 * g.peak);
  EXPECT_GT(b.l1_rho, 0.9 * g.l1_rho);
  EXPECT_LT(b.l1_rho, 1.1 * g.l1_rho);
  EXPECT_GT(b.wakeups, 0u);  // the limiter did work
  // Without the limiter the cold gas ahead of the shock keeps its long steps
  // and the shock never forms: no particle reaches half the jump (measured:
  // peaks 0.47 and 0.65 of the global-step ones, L1 1.36 and 1.20 times). This
  // is what the checks above would let through if they were too loose.
  EXPECT_LT(nl.peak, 0.75 * g.peak);
  EXPECT_LT(nl.shock_x, g.shock_x - 5 * kDx);
  EXPECT_GT(nl.l1_rho, 1.15 * g.l1_rho);
}

}  // namespace

TEST(Limiter, ShockTubePressureRatio1e4) { check_tube(kTube1D, 1e-4); }
TEST(Limiter, ShockTubePressureRatio1e6) { check_tube(kTube1D, 1e-6); }
TEST(Limiter, ShockTube3DPressureRatio1e6) { check_tube(kTube3D, 1e-6); }

// ---- 3-D Sedov-Taylor blast ------------------------------------------------
// E = 1 as thermal energy in the 32 lattice particles within 2 dx of the
// centre of a periodic unit box of density 1 and pressure 1e-6 (a pressure
// ratio ~1e8), gamma = 5/3, adaptive h (57.9 neighbours). The similarity
// solution (Sedov 1959; Taylor 1950): the shock at R = xi0 (E t^2 / rho)^(1/5)
// with xi0 = 1.15 for gamma = 5/3, density jumping there to
// (gamma + 1)/(gamma - 1) = 4.
namespace {

constexpr int kSedovCells = 16;
constexpr double kSedovEnd = 0.035;

struct Blast {
  double radius;       // the shock: outer half-maximum of the shell-averaged density
  double peak;         // that peak density
  double exact_radius;
  double dx;
  std::uint64_t wakeups;
};

Blast run_sedov(Stepping st) {
  const double dx = 1.0 / kSedovCells;
  std::string text =
      "[gas]\ngamma = 1.6666666666666667\n"
      "[sph]\ndimensions = 3\nsmoothing = \"adaptive\"\nh = " + std::to_string(1.2 * dx) + "\n"
      "h_max = 3.0\n"
      "[physics]\nframe = \"none\"\n"
      "[boundaries]\nperiodic = [true, true, true]\nbox_min = [-0.5, -0.5, -0.5]\nbox_max = [0.5, 0.5, 0.5]\n"
      "[initial]\nsetup = \"lattice\"\nspacing = " + std::to_string(dx) + "\ndensity = 1.0\npressure = 1e-6\namplitude = 0.0\n"
      "[time]\nend = " + std::to_string(kSedovEnd) + "\nmax_dt = " + std::to_string(kSedovEnd) + "\n";
  Scene s = parse_scene(text, "sedov (test_limiter)", stepping_keys(st));
  const Units u = Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma, s.mean_molecular_weight);
  Particles p = make_initial_particles(s, u);
  double m_hot = 0;
  std::vector<std::size_t> hot;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] * p.x[i] + p.y[i] * p.y[i] + p.z[i] * p.z[i] < 4 * dx * dx) {
      hot.push_back(i);
      m_hot += p.mass[i];
    }
  EXPECT_EQ(hot.size(), 32u);
  for (std::size_t i : hot) p.internal_energy[i] = 1.0 / m_hot;
  Simulation sim(s, std::move(p));
  sim.advance_to(s.end_time);
  // Shell-averaged density in bins of dx / 2 (mass over shell volume).
  const auto& q = sim.particles();
  const int nb = 20;
  const double w = 0.5 * dx;
  std::vector<double> mass(nb, 0.0);
  for (std::size_t i = 0; i < q.size(); ++i) {
    const int k = static_cast<int>(std::sqrt(q.x[i] * q.x[i] + q.y[i] * q.y[i] + q.z[i] * q.z[i]) / w);
    if (k < nb) mass[k] += q.mass[i];
  }
  Blast b{0, 0, 1.15 * std::pow(kSedovEnd * kSedovEnd, 0.2), dx, sim.clamps().limiter_wakeups};
  std::vector<double> rho(nb);
  int kp = 0;
  for (int k = 0; k < nb; ++k) {
    rho[k] = mass[k] / (4.0 / 3.0 * M_PI * (std::pow((k + 1) * w, 3) - std::pow(k * w, 3)));
    if (rho[k] > rho[kp]) kp = k;
  }
  b.peak = rho[kp];
  // The shock: where the profile outside the peak falls to half-way between
  // the peak and the ambient density (linear between bin centres); the
  // similarity profile's jump at R, smoothed over the kernel, crosses there.
  const double half = 0.5 * (b.peak + 1.0);
  b.radius = (kp + 0.5) * w;
  for (int k = kp + 1; k < nb; ++k)
    if (rho[k] < half) {
      b.radius = (k - 0.5 + (rho[k - 1] - half) / (rho[k - 1] - rho[k])) * w;
      break;
    }
  std::printf("Sedov %-17s: shell-density peak %.4f, shock at r = %.5f (similarity R = %.4f; %+.2f dx), %llu wake-ups, "
              "%zu steps, %llu particle-updates\n",
              name(st), b.peak, b.radius, b.exact_radius, (b.radius - b.exact_radius) / dx,
              static_cast<unsigned long long>(b.wakeups), sim.steps(),
              static_cast<unsigned long long>(sim.particle_updates()));
  return b;
}

}  // namespace

TEST(Limiter, SedovTaylorBlast3D) {
  const Blast g = run_sedov(Stepping::kGlobal), b = run_sedov(Stepping::kBlock),
              nl = run_sedov(Stepping::kBlockNoLimiter);
  // Global steps against the similarity solution: the shock within half a
  // lattice spacing (10% of R at this resolution; a factor 2 in E moves R by
  // 15%), and a compressed shell: the jump to 4 smoothed over a kernel
  // (support 2.4 dx) wider than the shell (~R/12), so below 4 but well above
  // the ambient density.
  EXPECT_LT(std::abs(g.radius - g.exact_radius), 0.5 * g.dx);
  EXPECT_GT(g.peak, 2.0);
  EXPECT_LT(g.peak, 4.0);
  // Block steps with the limiter: as accurate as global steps, the shock
  // within a tenth of a lattice spacing and the peak within 3%.
  EXPECT_LT(std::abs(b.radius - g.radius), 0.1 * g.dx);
  EXPECT_NEAR(b.peak, g.peak, 0.03 * g.peak);
  EXPECT_GT(b.wakeups, 0u);
  // Without the limiter the ambient gas, on steps of the whole run, is hit
  // without feeling it: the shell is thinner in density and lags.
  EXPECT_LT(nl.peak, 0.9 * g.peak);
  EXPECT_LT(nl.radius, g.radius - 0.25 * g.dx);
}

// ---- A particle alone, meeting gas on long steps ------------------------------
// A cold slab at rest (a 12^3 lattice of spacing 0.025, p = 1e-4, so its
// Courant step C h / c_s = 0.75 is cut to max_dt = 0.05), and one particle
// 3.8 h from the nearest slab particle, with no neighbour, moving into it at
// v0 = 1 (Mach ~85). Alone, its Courant limit knows only its own sound speed:
// a step of max_dt carries it 1.7 h, into gas whose particles, on steps as
// long, see it only when one of theirs ends, and its closing half kick takes
// the force of that deep overlap. No external force acts, so the total
// (kinetic and thermal) energy is conserved up to the time-stepping error.
// The limiter bounds a lone particle's step by C h / |v| (block_steps.cpp),
// so it meets the gas at the edge of its support, and the energy must be kept
// within a tenth of the projectile's kinetic energy: the error of a
// kick-drift-kick step of Courant number C = 0.3 is of order C^2 = 0.09 of
// the energy a pair exchanges in it, here at most the projectile's. Without
// the limiter the lone particle crosses in unseen, and the energy must not be
// kept even to three times that bound (the check's other side). The projectile must have been stopped by
// the gas (its x velocity below half v0 at the end), or nothing was tested.
namespace {

struct Impact {
  double energy_0, energy_end;
  double kinetic_0;      // the projectile's
  double projectile_vx;  // at the end
};

Impact run_impact(Stepping st) {
  const double dx = 0.025;
  const std::string text =
      "[gas]\ngamma = 1.4\n"
      "[sph]\ndimensions = 3\nh = " + std::to_string(1.2 * dx) + "\n"
      "[physics]\nframe = \"none\"\n"
      "[boundaries]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [0.3, 0.3, 0.3]\n"
      "[initial]\nsetup = \"lattice\"\nspacing = " + std::to_string(dx) + "\ndensity = 1.0\npressure = 1e-4\n"
      "amplitude = 0.0\n";
  std::vector<std::string> set = {"time.max_dt=0.05", "time.end=0.25"};
  for (auto& k : stepping_keys(st)) set.push_back(k);
  const Scene s = parse_scene(text, "impact (test_limiter)", set);
  Particles p = make_initial_particles(
      s, Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma, s.mean_molecular_weight));
  EXPECT_EQ(p.size(), 1728u);
  const std::size_t k = p.append();
#define SPHDISC_COPY_FIELD(type, name, ...) p.name[k] = p.name[0];
  SPHDISC_PARTICLE_FIELDS(SPHDISC_COPY_FIELD)
#undef SPHDISC_COPY_FIELD
  p.x[k] = -0.1;
  p.y[k] = p.z[k] = 0.15;
  p.vx[k] = 1.0;
  p.id[k] = *std::max_element(p.id.begin(), p.id.end()) + 1;
  p.order_key[k] = *std::max_element(p.order_key.begin(), p.order_key.end()) + 1;
  auto energy = [](const Particles& q) {
    double e = 0;
    for (std::size_t i = 0; i < q.size(); ++i)
      e += q.mass[i] * (0.5 * (q.vx[i] * q.vx[i] + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i]) + q.internal_energy[i]);
    return e;
  };
  Impact out{energy(p), 0, 0.5 * p.mass[k], 0};
  const std::uint64_t id = p.id[k];
  Simulation sim(s, std::move(p));
  sim.advance_to(s.end_time);
  const auto& q = sim.particles();
  out.energy_end = energy(q);
  for (std::size_t i = 0; i < q.size(); ++i)
    if (q.id[i] == id) out.projectile_vx = q.vx[i];
  std::printf("impact %-17s: energy %.6g -> %.6g (%+.2e of the projectile's), projectile v_x %.3f, %zu steps, "
              "%llu particle-updates\n",
              name(st), out.energy_0, out.energy_end, (out.energy_end - out.energy_0) / out.kinetic_0,
              out.projectile_vx, sim.steps(), static_cast<unsigned long long>(sim.particle_updates()));
  return out;
}

}  // namespace

TEST(Limiter, ALoneParticleMeetsGasOnLongStepsWithoutAKick) {
  const Impact b = run_impact(Stepping::kBlock), nl = run_impact(Stepping::kBlockNoLimiter);
  EXPECT_LT(std::abs(b.energy_end - b.energy_0), 0.1 * b.kinetic_0);
  EXPECT_LT(b.projectile_vx, 0.5);
  EXPECT_GT(std::abs(nl.energy_end - nl.energy_0), 0.3 * nl.kinetic_0);
  EXPECT_LT(nl.projectile_vx, 0.5);
}
