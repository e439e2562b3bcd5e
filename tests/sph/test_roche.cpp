// Roche geometry: L1 against an independent root finder, lobe radii against
// Eggleton (1983), the analytic gradient against finite differences.
#include <gtest/gtest.h>

#include <cmath>

#include "sphdisc/roche.hpp"

using namespace sphdisc;

namespace {
// Independent L1: Newton's method on the quintic-free force balance, started
// from the Hill-sphere estimate and safeguarded into (0, 1).
double l1_newton(double q) {
  const double m1 = 1 / (1 + q), m2 = q / (1 + q), xcm = m2;
  auto f = [&](double x) { return m1 / (x * x) - m2 / ((1 - x) * (1 - x)) - (x - xcm); };
  auto df = [&](double x) { return -2 * m1 / (x * x * x) - 2 * m2 / std::pow(1 - x, 3) - 1; };
  double x = 1 - std::cbrt(m2 / (3 * m1));  // Hill estimate from the secondary
  if (!(x > 0.05 && x < 0.95)) x = 0.5;
  for (int i = 0; i < 100; ++i) {
    double dx = f(x) / df(x);
    while (x - dx <= 0 || x - dx >= 1) dx *= 0.5;
    x -= dx;
    if (std::abs(dx) < 1e-15) break;
  }
  return x;
}
}  // namespace

class RocheQ : public ::testing::TestWithParam<double> {};

TEST_P(RocheQ, L1MatchesIndependentRoot) {
  const double q = GetParam();
  EXPECT_NEAR(Binary{q}.l1(), l1_newton(q), 1e-8);
}

TEST_P(RocheQ, LobeRadiiWithinOnePercentOfEggleton) {
  const double q = GetParam();
  Binary b{q};
  EXPECT_NEAR(b.roche_lobe_radius_primary() / eggleton_radius(1 / q), 1.0, 0.01);
  EXPECT_NEAR(b.roche_lobe_radius_secondary() / eggleton_radius(q), 1.0, 0.01);
}

TEST_P(RocheQ, GradientMatchesFiniteDifferences) {
  Binary b{GetParam()};
  for (const Vec3 r : {Vec3(0.3, 0.2, 0.05), Vec3(-0.4, 0.1, -0.2), Vec3(0.7, -0.3, 0.1)}) {
    const Vec3 g = b.effective_potential_gradient(r);
    const double e = 1e-5;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = e;
      const double fd = (b.effective_potential(r + d) - b.effective_potential(r - d)) / (2 * e);
      // Central differences: error ~ e^2 Phi''' ~ 1e-10 * O(100) here.
      EXPECT_NEAR(g[k], fd, 1e-7 * std::max(1.0, std::abs(fd)));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(MassRatios, RocheQ, ::testing::Values(0.05, 0.1, 0.5, 1.0, 2.0, 10.0));

TEST(Roche, DesignMdL1Values) {
  EXPECT_NEAR(Binary{1.0}.l1(), 0.5, 1e-12);
  EXPECT_NEAR(Binary{0.1}.l1(), 0.7175, 5e-5);
  EXPECT_NEAR(Binary{10.0}.l1(), 0.2825, 5e-5);
}

TEST(Roche, InertialVelocityOfStarsGivesK1K2) {
  Binary b{0.5};
  // A particle at rest at the primary moves, in the inertial frame about the
  // centre of mass, with speed x_cm: that is K1 / sin i.
  EXPECT_NEAR(b.inertial_velocity(Vec3::Zero(), Vec3::Zero()).norm(), b.k1(), 1e-15);
  EXPECT_NEAR(b.inertial_velocity(Vec3(1, 0, 0), Vec3::Zero()).norm(), b.k2(), 1e-15);
}
