#pragma once
// Test helpers for the observables tests: snapshots whose synthetic
// observations are known analytically, built in memory, and written as
// snapshot files (snapshot_fixture.hpp) for the app tests.
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "observe/snapshot_fixture.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/snapshot_layout.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::obstest {

// The paper's binary: M1 = M2 = 1 Msun, d12 = 1e11 cm, so v0 = 515.26 km/s.
inline observe::Snapshot empty_snapshot(double q = 1.0) {
  observe::Snapshot s;
  s.source = "constructed";
  s.q = q;
  s.gamma = 1.01;
  const auto u = Units::from_binary(1.0, q, 1e11, s.gamma);
  s.unit_length_cm = 1e11;
  s.unit_velocity_cms = u.velocity_cms();
  s.unit_mass_g = u.gas_mass_g();
  return s;
}

// Specific internal energy (code units) of gas at temperature T (Eq. 4).
inline double energy_of(const observe::Snapshot& s, double T_K) {
  const double u_cgs = cgs::k_B * T_K / ((s.gamma - 1.0) * s.mean_molecular_weight * cgs::m_p);
  return u_cgs / (s.unit_velocity_cms * s.unit_velocity_cms);
}

// Adds a particle at position r (co-rotating frame, code units) whose inertial
// velocity about the centre of mass is v_in (code units): the snapshot stores
// v_rot = v_in - Omega x (r - r_cm).
inline void add_particle(observe::Snapshot& s, double x, double y, double z, double vxi,
                         double vyi, double vzi, double mass, double T_K, double rho = 1.0) {
  const double x_cm = s.q / (1.0 + s.q);
  s.x.push_back(x); s.y.push_back(y); s.z.push_back(z);
  s.vx.push_back(vxi + y);
  s.vy.push_back(vyi - (x - x_cm));
  s.vz.push_back(vzi);
  s.mass.push_back(mass);
  s.internal_energy.push_back(energy_of(s, T_K));
  s.density.push_back(rho);
}

// A Keplerian ring of radius R about the primary, n particles at equally spaced
// azimuths: v_in = v_primary + sqrt(M1/R) e_phi, v_primary = (0, -x_cm).
inline observe::Snapshot keplerian_ring(double q, double R, int n, double T_K) {
  auto s = empty_snapshot(q);
  const double m1 = 1.0 / (1.0 + q), x_cm = q / (1.0 + q), vk = std::sqrt(m1 / R);
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * (k + 0.5) / n;
    add_particle(s, R * std::cos(a), R * std::sin(a), 0, -vk * std::sin(a),
                 -x_cm + vk * std::cos(a), 0, 1.0, T_K);
  }
  return s;
}

// A constructed disc: Keplerian about the primary between r_in and r_out,
// surface density ~ 1/r with a two-armed spiral (the paper's Fig. 8 motif),
// thin (z ~ 0.01 r), at one temperature. Deterministic for a seed.
inline observe::Snapshot constructed_disc(double q, int n, double T_K, unsigned seed = 7,
                                          double r_in = 0.05, double r_out = 0.3) {
  auto s = empty_snapshot(q);
  const double m1 = 1.0 / (1.0 + q), x_cm = q / (1.0 + q);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  while (static_cast<int>(s.size()) < n) {
    const double r = r_in + (r_out - r_in) * u01(rng);  // Sigma ~ 1/r: uniform in r
    const double a = 2 * M_PI * u01(rng);
    // Two logarithmic spiral arms, 2:1 density contrast (rejection sampling).
    const double arm = 0.5 * (1 + std::cos(2 * (a - 4.0 * std::log(r / r_in))));
    if (u01(rng) > (1 + arm) / 2) continue;
    const double vk = std::sqrt(m1 / r);
    add_particle(s, r * std::cos(a), r * std::sin(a), 0.01 * r * g(rng), -vk * std::sin(a),
                 -x_cm + vk * std::cos(a), 0, 1.0, T_K, 1.0 + arm);
  }
  return s;
}

// Writes s in the snapshot layout (the one test writer, snapshot_fixture.hpp),
// `parameters` as text attributes of /Parameters; `skip` names a /PartType0
// dataset to leave out (to make a malformed file).
inline void write_snapshot_h5(const std::string& path, const observe::Snapshot& s,
                              const std::string& skip = "",
                              const std::map<std::string, std::string>& parameters = {}) {
  sphdisc::test::TestParameters p;
  p.texts = parameters;
  sphdisc::test::write_test_snapshot(path, s, p, skip);
}

}  // namespace sphdisc::obstest
