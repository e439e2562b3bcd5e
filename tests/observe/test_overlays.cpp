// Tomogram overlays in velocity coordinates: the stars at (0, -K1) and
// (0, +K2), the secondary's Roche lobe on the critical equipotential, the
// ballistic stream conserving its Jacobi constant, the Keplerian velocity.
#include <gtest/gtest.h>

#include <cmath>

#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/roche.hpp"

using namespace sphdisc;
using namespace sphdisc::observe;

namespace {
const OverlayCurve& curve(const std::vector<OverlayCurve>& c, const std::string& name) {
  for (const auto& x : c)
    if (x.name == name) return x;
  throw std::runtime_error("no curve " + name);
}
}  // namespace

class OverlaysQ : public ::testing::TestWithParam<double> {};

TEST_P(OverlaysQ, StarsLobeStreamKepler) {
  const double q = GetParam(), v0 = 515.2, inc = 65.0, si = std::sin(inc * M_PI / 180);
  const Binary b{q};
  const auto ov = make_overlays(q, v0, inc);
  // Stars: exact by construction of the inertial velocities (rounding only).
  EXPECT_NEAR(curve(ov, "primary").vx[0], 0.0, 1e-12);
  EXPECT_NEAR(curve(ov, "primary").vy[0], -k1_kms(q, v0, inc), 1e-9);
  EXPECT_NEAR(curve(ov, "secondary").vy[0], k2_kms(q, v0, inc), 1e-9);

  // Lobe: every point on Phi_eff = Phi_eff(L1) (bisection to 1e-15 in radius,
  // so |Phi - Phi_L1| ~ |grad Phi| 1e-15, far below 1e-9), and its velocity is
  // that of gas co-rotating there.
  const auto& lobe = curve(ov, "roche_lobe_secondary");
  const double phi_l1 = b.effective_potential(Vec3(b.l1(), 0, 0));
  double closest_l1 = 1;
  for (std::size_t i = 0; i < lobe.x.size(); ++i) {
    const Vec3 r(lobe.x[i], lobe.y[i], 0);
    EXPECT_NEAR(b.effective_potential(r), phi_l1, 1e-9);
    const Vec3 v = b.inertial_velocity(r, Vec3::Zero()) * v0 * si;
    EXPECT_NEAR(lobe.vx[i], v.x(), 1e-9);
    EXPECT_NEAR(lobe.vy[i], v.y(), 1e-9);
    closest_l1 = std::min(closest_l1, std::hypot(r.x() - b.l1(), r.y()));
  }
  // 361 points on a lobe of radius ~0.3-0.5: the point on the axis is L1's ray.
  EXPECT_LT(closest_l1, 1e-6);

  // Stream: starts at L1 at rest in the rotating frame, falls towards the
  // primary, and conserves the Jacobi constant (RK4, dt = 1e-4: error ~1e-10).
  const auto& st = curve(ov, "stream_ballistic");
  ASSERT_GT(st.x.size(), 20u);
  EXPECT_NEAR(st.x[0], b.l1(), 2e-4);
  const double x_cm = b.x_cm();
  auto jacobi = [&](std::size_t i) {
    const Vec3 r(st.x[i], st.y[i], 0);
    const Vec3 v_in(st.vx[i] / (v0 * si), st.vy[i] / (v0 * si), 0);
    const Vec3 v_rot = v_in - Vec3(-r.y(), r.x() - x_cm, 0);
    return b.jacobi_constant(r, v_rot);
  };
  const double cj0 = jacobi(0);
  for (std::size_t i = 1; i < st.x.size(); ++i) EXPECT_NEAR(jacobi(i), cj0, 1e-8);
  // It ends nearer the primary than it began (first pericentre or r_min).
  EXPECT_LT(std::hypot(st.x.back(), st.y.back()), 0.5 * b.l1());

  // Keplerian velocity along the stream: speed sqrt(G M1 / r) about the primary.
  const auto& kp = curve(ov, "stream_keplerian");
  ASSERT_EQ(kp.x.size(), st.x.size());
  for (std::size_t i = 0; i < kp.x.size(); ++i) {
    const double r = std::hypot(kp.x[i], kp.y[i]);
    const double speed = std::hypot(kp.vx[i], kp.vy[i] + k1_kms(q, v0, inc));
    EXPECT_NEAR(speed, std::sqrt(b.m1() / r) * v0 * si, 1e-9 * v0);
  }
}

INSTANTIATE_TEST_SUITE_P(MassRatios, OverlaysQ, ::testing::Values(0.2, 1.0, 3.0));
