#pragma once
// Roche geometry of a circular binary in the co-rotating frame (docs/conventions.md
// "Frame and potential"): origin at the primary, x towards the secondary at
// x = 1, z along the orbital angular momentum, Omega = 1, G (M1 + M2) = 1.
#include <Eigen/Core>
#include <vector>

namespace sphdisc {

using Vec3 = Eigen::Vector3d;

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
  // True where r lies inside the primary's Roche lobe.
  bool inside_primary_lobe(const Vec3& r) const;

  // Velocity semi-amplitudes per unit sin i, code units (K1 = x_cm, K2 = 1 - x_cm).
  double k1() const { return x_cm(); }
  double k2() const { return 1.0 - x_cm(); }

  // Inertial velocity relative to the centre of mass: v_rot + Omega x (r - r_cm).
  Vec3 inertial_velocity(const Vec3& r, const Vec3& v_rot) const;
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
