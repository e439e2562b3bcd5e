// Ballistic particles in the co-rotating frame: the integrator (KDK with the
// implicit Coriolis kick) conserves the Jacobi constant and reproduces the L1
// stream of an independent RK4 integration.
#include <gtest/gtest.h>

#include "sphdisc/roche.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {
Scene ballistic_scene(double q, double max_dt) {
  Scene s = parse_scene(
      "[binary]\nq = " + std::to_string(q) +
          "\n[injection]\nenabled = false\n[initial]\nsetup = \"lattice\"\n"
          "[physics]\nartificial_viscosity = false\n[boundaries]\naccretion_radius_h = 0\nouter_radius = 5\n",
      "ballistic");
  s.max_dt = max_dt;
  return s;
}
Particles one_particle(const Vec3& r, const Vec3& v) {
  Particles p;
  p.append();
  p.x[0] = r.x(); p.y[0] = r.y(); p.z[0] = r.z();
  p.vx[0] = v.x(); p.vy[0] = v.y(); p.vz[0] = v.z();
  p.mass[0] = 1e-9;
  p.internal_energy[0] = 1e-12;  // a lone particle feels no pressure force
  return p;
}
}  // namespace

TEST(Ballistic, JacobiConstantConservedOverTenOrbits) {
  const double q = 1.0;
  Binary b{q};
  // A bound orbit around the primary, inclined and eccentric, r ~ 0.15-0.25.
  const Vec3 r0(0.2, 0.0, 0.02);
  const Vec3 v0(0.05, std::sqrt(b.m1() / 0.2) - 0.2, 0.03);  // rotating-frame velocity
  Simulation sim(ballistic_scene(q, 2e-4), one_particle(r0, v0));
  const auto& p = sim.particles();
  const double cj0 = b.jacobi_constant(r0, v0);
  double worst = 0;
  const double ten_orbits = 10 * 2 * M_PI;
  for (double t = 1.0; t <= ten_orbits + 1e-9; t += 1.0) {
    sim.advance_to(std::min(t, ten_orbits));
    const double cj = b.jacobi_constant(Vec3(p.x[0], p.y[0], p.z[0]), Vec3(p.vx[0], p.vy[0], p.vz[0]));
    worst = std::max(worst, std::abs(cj - cj0) / std::abs(cj0));
  }
  sim.advance_to(ten_orbits);
  // Leapfrog energy error is bounded, O((Omega_orbit dt)^2) ~ (4 * 2e-4)^2 ~ 1e-6
  // times a small constant; the target of the issue is 1e-6 relative.
  EXPECT_LT(worst, 1e-6);
  std::printf("max |dC_J / C_J| over 10 orbits: %.3e (%zu steps)\n", worst, sim.steps());
}

TEST(Ballistic, L1StreamFollowsIndependentRK4) {
  for (double q : {0.1, 1.0, 5.0}) {
    Binary b{q};
    const double v_start = 0.05;
    const auto stream = ballistic_stream(b, v_start, 0.01, 1.0, 1e-5, 1000);  // RK4, dt 1e-5
    Simulation sim(ballistic_scene(q, 1e-4), one_particle(stream.front().r, stream.front().v_rot));
    const auto& p = sim.particles();
    double worst = 0;
    for (const auto& pt : stream) {
      if (pt.t == 0) continue;
      sim.advance_to(pt.t);
      worst = std::max(worst, (Vec3(p.x[0], p.y[0], p.z[0]) - pt.r).norm());
    }
    // Over t = 1 the stream travels ~0.3 d12; a second-order scheme with dt = 1e-4
    // agrees with RK4 to ~1e-7; 1e-5 d12 leaves margin.
    EXPECT_LT(worst, 1e-5) << "q = " << q;
  }
}
