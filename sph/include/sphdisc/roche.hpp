#pragma once
// Roche geometry of a circular binary in the co-rotating frame (docs/conventions.md
// "Frame and potential"): origin at the primary, x towards the secondary at
// x = 1, z along the orbital angular momentum, Omega = 1, G (M1 + M2) = 1.
#include <Eigen/Core>
#include <vector>

namespace sphdisc {

using Vec3 = Eigen::Vector3d;

// Inertial velocity of a point at r moving with v_rot in a frame that rotates
// with angular velocity omega e_z about the axis through (x0, 0, 0):
// v_in = v_rot + Omega x (r - x0 e_x). x0 = x_cm gives velocities about the
// centre of mass (what an observer sees), x0 = 0 about the primary.
inline Vec3 inertial_velocity(const Vec3& r, const Vec3& v_rot, double omega, double x0) {
  return Vec3(v_rot.x() - omega * r.y(), v_rot.y() + omega * (r.x() - x0), v_rot.z());
}

struct Binary {
  double q = 1.0;  // M2 / M1

  double m1() const { return 1.0 / (1.0 + q); }
  double m2() const { return q / (1.0 + q); }
  double x_cm() const { return q / (1.0 + q); }

  // Phi_grav = -M1/|r| - M2/|r - e_x|.
  double gravitational_potential(const Vec3& r) const;
  Vec3 gravitational_acceleration(const Vec3& r) const;  // -grad Phi_grav
  // Phi_eff = Phi_grav - ((x - x_cm)^2 + y^2) / 2 (Eq. 2, centrifugal about the
  // centre of mass).
  double effective_potential(const Vec3& r) const;
  Vec3 effective_potential_gradient(const Vec3& r) const;
  // Jacobi constant C_J = v^2/2 + Phi_eff (conserved by ballistic motion).
  double jacobi_constant(const Vec3& r, const Vec3& v_rot) const;

  // Inner Lagrangian point, distance from the primary (root of dPhi_eff/dx).
  double l1() const;
  // Volume-equivalent Roche-lobe radii (units of d12), by quadrature of the
  // critical equipotential surface.
  double roche_lobe_radius_primary() const;
  double roche_lobe_radius_secondary() const;
  // Distance from `centre` along the unit vector `dir` to where Phi_eff first
  // reaches phi_crit (a lobe's critical equipotential; the lobe is star-shaped
  // about its star): a march in `steps` equal steps up to rmax, then bisection
  // to round-off. rmax where it is not reached.
  double lobe_ray(const Vec3& centre, const Vec3& dir, double phi_crit, double rmax,
                  int steps = 400) const;
  // True where r lies inside the primary's Roche lobe.
  bool inside_primary_lobe(const Vec3& r) const;

  // Velocity semi-amplitudes per unit sin i, code units (K1 = x_cm, K2 = 1 - x_cm).
  double k1() const { return x_cm(); }
  double k2() const { return 1.0 - x_cm(); }

  // Inertial velocity relative to the centre of mass: v_rot + Omega x (r - r_cm).
  Vec3 inertial_velocity(const Vec3& r, const Vec3& v_rot) const {
    return sphdisc::inertial_velocity(r, v_rot, 1.0, x_cm());
  }
};

// Eggleton (1983): volume radius of the lobe of a star of mass ratio
// q_star = M_star / M_other, in units of the separation.
double eggleton_radius(double q_star);

// A point on the ballistic stream from L1 (co-rotating frame).
struct StreamPoint {
  double t;
  Vec3 r;
  Vec3 v_rot;
};
// The ballistic stream of a particle that leaves L1 towards the primary with
// speed v_start (code units; ~0 gives the classical Lubow-Shu stream), integrated
// with RK4 until it comes within r_min of the primary or t_max elapses.
std::vector<StreamPoint> ballistic_stream(const Binary& b, double v_start, double r_min,
                                          double t_max = 10.0, double dt = 1e-4,
                                          int keep_every = 10);

}  // namespace sphdisc
