// Sod shock tube (gamma = 1.4) against the exact Riemann solution at two
// resolutions: the L1 errors fall as the resolution rises.
#include <gtest/gtest.h>

#include <cstdio>

#include "riemann.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {
struct Errors { double rho, v, p; std::size_t n; };

Errors run_sod(double spacing, bool adaptive = false) {
  // Fixed h = 3 dx as sod.toml (h / dx >= 1.2 even in the rarefied gas). With
  // adaptive h the reference h sets only the bounds: h_i follows m_i / rho_i.
  const double h = 3.0 * spacing;
  std::vector<std::string> set = {"sph.h=" + std::to_string(h), "initial.spacing=" + std::to_string(spacing)};
  if (adaptive) set.push_back("sph.smoothing=\"adaptive\"");
  Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml", set);
  Simulation sim(s);
  sim.advance_to(s.end_time);
  const test::ExactRiemann exact({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, s.gamma);
  const auto& p = sim.particles();
  Errors e{0, 0, 0, 0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p.x[i]) >= 0.4) continue;  // away from the free ends (as Phantom's shock test measures)
    const auto ref = exact.sample(p.x[i] / s.end_time);
    e.rho += std::abs(p.density[i] - ref.rho);
    e.v += std::abs(p.vx[i] - ref.u);
    e.p += std::abs(p.pressure[i] - ref.p);
    ++e.n;
  }
  e.rho /= e.n;
  e.v /= e.n;
  e.p /= e.n;
  return e;
}
}  // namespace

TEST(Sod, ExactRiemannReference) {
  // Toro (2009) Table 4.2, test 1: p* = 0.30313, u* = 0.92745.
  const test::ExactRiemann exact({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 1.4);
  EXPECT_NEAR(exact.p_star(), 0.30313, 1e-5);
  EXPECT_NEAR(exact.u_star(), 0.92745, 1e-5);
}

TEST(Sod, ErrorsFallWithResolution) {
  const Errors coarse = run_sod(0.01), fine = run_sod(0.0025);
  std::printf("Sod L1 (|x| < 0.4), spacing 0.01:   rho %.4e  v %.4e  p %.4e  (%zu particles)\n",
              coarse.rho, coarse.v, coarse.p, coarse.n);
  std::printf("Sod L1 (|x| < 0.4), spacing 0.0025: rho %.4e  v %.4e  p %.4e  (%zu particles)\n",
              fine.rho, fine.v, fine.p, fine.n);
  // First-order convergence at discontinuities: a 4x finer spacing should cut
  // each error by well over 2x; we require 1.8x to allow for the contact blip.
  EXPECT_LT(fine.rho, coarse.rho / 1.8);
  EXPECT_LT(fine.v, coarse.v / 1.8);
  EXPECT_LT(fine.p, coarse.p / 1.8);
  // Absolute sanity bound at the fine resolution (3D Phantom, measured on this kind of machine, reaches
  // 4.5e-3 in rho with 83k particles); a 1-D SPH solution with 320 particles in
  // the window should be within a few percent.
  EXPECT_LT(fine.rho, 0.02);
}

// Variable h with the grad-h terms: h_i = 1.2 m_i / rho_i
// (4.8 neighbours), so the rarefied gas is resolved without the fixed-h 3 dx.
TEST(Sod, AdaptiveSmoothingErrorsFall) {
  const Errors coarse = run_sod(0.01, true), fine = run_sod(0.0025, true);
  std::printf("Sod adaptive h, spacing 0.01:   rho %.4e  v %.4e  p %.4e\n", coarse.rho, coarse.v, coarse.p);
  std::printf("Sod adaptive h, spacing 0.0025: rho %.4e  v %.4e  p %.4e\n", fine.rho, fine.v, fine.p);
  EXPECT_LT(fine.rho, coarse.rho / 1.8);
  EXPECT_LT(fine.v, coarse.v / 1.8);
  EXPECT_LT(fine.p, coarse.p / 1.8);
  EXPECT_LT(fine.rho, 0.02);
}
