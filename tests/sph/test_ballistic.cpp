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

// The frame against published numbers, not against this code's own RK4: a
// particle let go at L1 (the library's Eq. 2 acceleration and its implicit
// Coriolis kick) must swing past the primary at the closest approach r_min of
// Lubow & Shu (1975, ApJ 198, 383) and carry the specific angular momentum of
// a ring at the circularisation radius r_circ = j^2 / (G M1) of the published
// fits. q = M2/M1 (donor over accretor) throughout, the convention of the fits.
// - r_min / d12 = 0.0488 q^-0.464 (0.05 < q < 1): the fit to Lubow & Shu's
//   stream as it is widely quoted (not checked against their table here).
// - r_circ / d12 = 0.0859 q^-0.426 (0.05 < q < 1; Hessman & Hopp 1990).
// - r_circ / d12 = 0.0883 - 0.04858 lg q + 0.11489 lg^2 q + 0.020475 lg^3 q
//   (Verbunt & Rappaport 1988, ApJ 332, 193).
// Neither the coefficients nor the fits' quoted accuracies were checked
// against the original papers here, so the tolerances are those of the fits'
// form: two to four coefficients laid over a curve spanning a factor 4 in r
// across 0.05 < q < 1 leave residuals of a few per cent; r_min within 4%,
// r_circ within 3%. A Coriolis term of half or twice its size moves r_min to
// 0.23x or 4.1x the fit (q = 0.5, measured with an outside integrator); M1 and
// M2 swapped would read the fit at 1/q (a factor 1.9 at q = 0.5, 8.5 at 0.1).
// A Coriolis term of the wrong sign mirrors the stream (y -> -y) and keeps
// both radii, so the sense is pinned separately: -2 Omega x v bends a stream
// falling towards -x to +y (the way the secondary moves), and its gas must
// orbit the primary prograde (j_z > 0), as the discs fed from L1 do.
namespace {
struct Pericentre {
  Vec3 r, v_rot;
};
Pericentre stream_pericentre(double q) {
  Binary b{q};
  // Let go from rest just inside the saddle; 1e-3 of the orbital speed is far
  // below the sound speed Lubow & Shu's zero-temperature limit neglects.
  Simulation sim(ballistic_scene(q, 2e-4), one_particle(Vec3(b.l1() - 1e-4, 0, 0), Vec3(-1e-3, 0, 0)));
  const auto& p = sim.particles();
  Pericentre best{Vec3(1e9, 0, 0), Vec3::Zero()};
  while (sim.time() < 5.0) {
    sim.step(5.0);
    const Vec3 r(p.x[0], p.y[0], p.z[0]);
    if (r.norm() < best.r.norm()) best = {r, Vec3(p.vx[0], p.vy[0], p.vz[0])};
    else if (r.norm() > 1.05 * best.r.norm()) break;  // past the pericentre, going out
  }
  return best;
}
}  // namespace

TEST(Ballistic, L1StreamMatchesPublishedClosestApproachAndCircularisationRadius) {
  for (double q : {0.05, 0.1, 0.2, 0.5, 1.0}) {
    const Binary b{q};
    const Pericentre pc = stream_pericentre(q);
    const double r_min = pc.r.norm();
    // Specific angular momentum about the primary in the inertial frame (the
    // primary moves too: subtract its velocity Omega x (0 - r_cm)).
    const Vec3 v_in = b.inertial_velocity(pc.r, pc.v_rot) - b.inertial_velocity(Vec3::Zero(), Vec3::Zero());
    const double jz = pc.r.x() * v_in.y() - pc.r.y() * v_in.x();
    const double r_circ = jz * jz / b.m1();
    const double lq = std::log10(q);
    const double r_min_ls = 0.0488 * std::pow(q, -0.464);
    const double r_circ_hh = 0.0859 * std::pow(q, -0.426);
    const double r_circ_vr = 0.0883 - 0.04858 * lq + 0.11489 * lq * lq + 0.020475 * lq * lq * lq;
    std::printf("q = %.2f: r_min %.5f (Lubow & Shu fit %.5f), r_circ %.5f (Hessman & Hopp %.5f, "
                "Verbunt & Rappaport %.5f)\n", q, r_min, r_min_ls, r_circ, r_circ_hh, r_circ_vr);
    EXPECT_NEAR(r_min / r_min_ls, 1.0, 0.04) << "q = " << q;
    EXPECT_NEAR(r_circ / r_circ_hh, 1.0, 0.03) << "q = " << q;
    EXPECT_NEAR(r_circ / r_circ_vr, 1.0, 0.03) << "q = " << q;
    EXPECT_GT(pc.r.y(), 0.0) << "q = " << q << ": the stream must swing ahead, to +y";
    EXPECT_GT(jz, 0.0) << "q = " << q << ": the stream's gas must orbit the primary prograde";
  }
}
