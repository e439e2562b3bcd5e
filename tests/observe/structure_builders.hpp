#pragma once
// Constructed snapshots with known structure, for the structure tests: particles
// are given positions and inertial velocities about the primary, which this
// helper turns into the snapshot's co-rotating velocities.
#include <cmath>
#include <numbers>

#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/roche.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::test {

struct SnapshotBuilder {
  observe::Snapshot s;
  Units units;
  explicit SnapshotBuilder(double q = 1.0, double gamma = 1.01) {
    // The paper's system (Sect. 3): M1 + M2 = 2 Msun for q = 1, d12 = 1e11 cm.
    units = Units::from_binary(2.0 / (1 + q), 2.0 * q / (1 + q), 1e11, gamma);
    s.source = "constructed";
    s.q = q;
    s.gamma = gamma;
    s.unit_length_cm = units.length_cm;
    s.unit_velocity_cms = units.velocity_cms();
    s.unit_mass_g = units.gas_mass_g();
  }
  double m1() const { return 1.0 / (1.0 + s.q); }
  double u_of_temperature(double T_K) const { return units.internal_energy_from_temperature(T_K); }

  // v_in: inertial velocity about the primary, v' = v_rot + Omega e_z x r.
  void add(const Vec3& r, const Vec3& v_in, double u, double m = 1e-6) {
    s.x.push_back(r.x());
    s.y.push_back(r.y());
    s.z.push_back(r.z());
    s.vx.push_back(v_in.x() + r.y());
    s.vy.push_back(v_in.y() - r.x());
    s.vz.push_back(v_in.z());
    s.internal_energy.push_back(u);
    s.mass.push_back(m);
  }
  // A co-rotating velocity given directly (the stream from L1 is defined in that frame).
  void add_rot(const Vec3& r, const Vec3& v_rot, double u, double m = 1e-6) {
    add(r, Vec3(v_rot.x() - r.y(), v_rot.y() + r.x(), v_rot.z()), u, m);
  }
  // Circular Keplerian motion about the primary at cylindrical radius r_xy
  // (v'_phi = sqrt(M1 / r_xy)), azimuth phi, height z.
  void add_kepler(double rxy, double phi, double z, double u, double m = 1e-6) {
    const double vk = std::sqrt(m1() / rxy);
    add(Vec3(rxy * std::cos(phi), rxy * std::sin(phi), z), Vec3(-vk * std::sin(phi), vk * std::cos(phi), 0), u,
        m);
  }
};

// Inverse of the standard normal CDF by bisection (tests only; no library has it).
inline double normal_quantile(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace sphdisc::test
