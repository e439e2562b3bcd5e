#pragma once
// Test helper: writes an observe::Snapshot as a small HDF5 file in the snapshot
// layout (GADGET-4 style, docs/conventions.md "Files"; names from snapshot_layout.hpp), so
// that tests can build a snapshot whose answer is known and run the reader or the
// `sphdisc` app on it. Header-only; uses the HDF5 C API directly.
//
//   sphdisc::observe::Snapshot s;  ... fill s.x, s.vx, s.mass, s.internal_energy ...
//   sphdisc::test::write_test_snapshot(path, s);
//
// Optional datasets (Density, SmoothingLength, ParticleIDs) are written when the
// snapshot has them. /Parameters gets the numbers and texts given. `skip` names
// a /PartType0 dataset to leave out (to make a malformed file).
#include <hdf5.h>

#include <array>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::test {

struct TestParameters {
  std::map<std::string, double> numbers;      // numeric attributes of /Parameters
  std::map<std::string, std::string> texts;   // string attributes of /Parameters
};

namespace detail {
inline void check(herr_t e, const std::string& what) {
  if (e < 0) throw std::runtime_error("write_test_snapshot: " + what);
}
inline void attr_doubles(hid_t obj, const char* name, const std::vector<double>& v) {
  const hsize_t n = v.size();
  const hid_t sp = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, H5T_NATIVE_DOUBLE, v.data()), name);
  H5Aclose(a);
  H5Sclose(sp);
}
inline void attr_ints(hid_t obj, const char* name, const std::vector<std::int64_t>& v) {
  const hsize_t n = v.size();
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_INT64, sp, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, H5T_NATIVE_INT64, v.data()), name);
  H5Aclose(a);
  H5Sclose(sp);
}
inline void attr_text(hid_t obj, const char* name, const std::string& text) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, text.size() + 1);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, t, text.c_str()), name);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}
inline void dataset(hid_t g, const char* name, const std::vector<double>& v, std::size_t cols) {
  const hsize_t dims[2] = {v.size() / cols, cols};
  const hid_t sp = H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr);
  const hid_t d = H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (!v.empty()) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name);
  H5Dclose(d);
  H5Sclose(sp);
}
}  // namespace detail

// Writes s to path (overwriting). Velocities are written as given: the co-rotating
// frame, code units, as the layout requires.
inline void write_test_snapshot(const std::string& path, const observe::Snapshot& s,
                                const TestParameters& parameters = {}, const std::string& skip = "") {
  using namespace detail;
  const std::size_t n = s.size();
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("write_test_snapshot: cannot create " + path);

  const hid_t h = H5Gcreate2(f, layout::kHeader, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr_doubles(h, layout::kTime, {s.time});
  attr_ints(h, layout::kNumPartThisFile, {static_cast<std::int64_t>(n), 0, 0, 0, 0, 0});
  attr_ints(h, layout::kNumPartTotal, {static_cast<std::int64_t>(n), 0, 0, 0, 0, 0});
  attr_doubles(h, layout::kMassTable, {0, 0, 0, 0, 0, 0});
  attr_doubles(h, layout::kMassRatio, {s.q});
  attr_doubles(h, layout::kGamma, {s.gamma});
  attr_doubles(h, layout::kMeanMolecularWeight, {s.mean_molecular_weight});
  attr_doubles(h, layout::kFrameOmega, {s.frame_omega});
  attr_ints(h, layout::kDimensions, {s.dimensions});
  H5Gclose(h);

  const hid_t u = H5Gcreate2(f, layout::kUnits, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr_doubles(u, layout::kUnitLength, {s.unit_length_cm});
  attr_doubles(u, layout::kUnitMass, {s.unit_mass_g});
  attr_doubles(u, layout::kUnitVelocity, {s.unit_velocity_cms});
  H5Gclose(u);

  const hid_t p = H5Gcreate2(f, layout::kParameters, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (const auto& [k, v] : parameters.numbers) attr_doubles(p, k.c_str(), {v});
  for (const auto& [k, v] : parameters.texts) attr_text(p, k.c_str(), v);
  H5Gclose(p);

  const hid_t g = H5Gcreate2(f, layout::kGas, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const auto data = [&](const char* name, const std::vector<double>& v, std::size_t cols) {
    if (skip != name) dataset(g, name, v, cols);
  };
  std::vector<double> xyz(3 * n), vel(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = s.x[i];
    xyz[3 * i + 1] = s.y[i];
    xyz[3 * i + 2] = s.z[i];
    vel[3 * i] = s.vx[i];
    vel[3 * i + 1] = s.vy[i];
    vel[3 * i + 2] = s.vz[i];
  }
  data(layout::kCoordinates, xyz, 3);
  data(layout::kVelocities, vel, 3);
  data(layout::kMasses, s.mass, 1);
  data(layout::kInternalEnergy, s.internal_energy, 1);
  if (!s.density.empty()) data(layout::kDensity, s.density, 1);
  if (!s.smoothing_length.empty()) data(layout::kSmoothingLength, s.smoothing_length, 1);
  if (!s.id.empty() && skip != layout::kParticleIDs) {
    const hsize_t dims[1] = {n};
    const hid_t sp = H5Screate_simple(1, dims, nullptr);
    const hid_t d = H5Dcreate2(g, layout::kParticleIDs, H5T_NATIVE_UINT64, sp, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT);
    check(H5Dwrite(d, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.id.data()), "ParticleIDs");
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Gclose(g);
  H5Fclose(f);
}

}  // namespace sphdisc::test
