#pragma once
// Test helpers for the observables tests: snapshots whose synthetic
// observations are known analytically, built in memory, and a minimal HDF5
// writer of the snapshot layout (docs/conventions.md "Files") for the app tests.
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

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

// Writes s in the snapshot layout; `skip` names a /PartType0 dataset to leave
// out (to make a malformed file).
inline void write_snapshot_h5(const std::string& path, const observe::Snapshot& s,
                              const std::string& skip = "",
                              const std::map<std::string, std::string>& parameters = {}) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + path);
  auto attr = [](hid_t obj, const char* name, std::vector<double> v) {
    const hsize_t n = v.size();
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
    H5Aclose(a);
    H5Sclose(sp);
  };
  const std::size_t n = s.size();
  const hid_t h = H5Gcreate2(f, layout::kHeader, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr(h, layout::kTime, {s.time});
  attr(h, layout::kNumPartThisFile, {double(n), 0, 0, 0, 0, 0});
  attr(h, layout::kNumPartTotal, {double(n), 0, 0, 0, 0, 0});
  attr(h, layout::kMassRatio, {s.q});
  attr(h, layout::kGamma, {s.gamma});
  H5Gclose(h);
  const hid_t u = H5Gcreate2(f, layout::kUnits, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr(u, layout::kUnitLength, {s.unit_length_cm});
  attr(u, layout::kUnitMass, {s.unit_mass_g});
  attr(u, layout::kUnitVelocity, {s.unit_velocity_cms});
  H5Gclose(u);
  const hid_t p = H5Gcreate2(f, layout::kParameters, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (const auto& [k, v] : parameters) {  // fixed-length strings, as sphdisc writes them
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, v.size() + 1);
    const hid_t sp = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(p, k.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, v.c_str());
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
  }
  H5Gclose(p);
  const hid_t g = H5Gcreate2(f, layout::kGas, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  auto data = [&](const char* name, const std::vector<double>& v, std::size_t cols) {
    if (skip == name) return;
    const hsize_t dims[2] = {n, cols};
    const hid_t sp = H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr);
    const hid_t d = H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(sp);
  };
  std::vector<double> xyz(3 * n), vel(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = s.x[i]; xyz[3 * i + 1] = s.y[i]; xyz[3 * i + 2] = s.z[i];
    vel[3 * i] = s.vx[i]; vel[3 * i + 1] = s.vy[i]; vel[3 * i + 2] = s.vz[i];
  }
  data(layout::kCoordinates, xyz, 3);
  data(layout::kVelocities, vel, 3);
  data(layout::kMasses, s.mass, 1);
  data(layout::kInternalEnergy, s.internal_energy, 1);
  if (!s.density.empty()) data(layout::kDensity, s.density, 1);
  H5Gclose(g);
  H5Fclose(f);
}

}  // namespace sphdisc::obstest
