#include "sphdisc/observe/snapshot.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sphdisc/error.hpp"
#include "sphdisc/internal/h5.hpp"
#include "sphdisc/snapshot_layout.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::observe {
namespace {

using h5::Handle;

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

double read_scalar_attr(const std::string& file, hid_t obj, const std::string& group,
                        const char* name, bool required, double fallback) {
  if (!h5::has_attribute(obj, name)) {
    if (required) fail(file, group + " attribute " + name, "missing (expected a number)");
    return fallback;
  }
  const Handle a = h5::open_attribute(obj, name);
  if (!h5::is_numeric(h5::attribute_class(a.id())))
    fail(file, group + " attribute " + name, "is not numeric");
  std::vector<double> v;
  const herr_t s = h5::read_attribute(a.id(), v);
  if (v.empty()) fail(file, group + " attribute " + name, "is empty");
  if (s < 0) fail(file, group + " attribute " + name, "cannot be read as a number");
  if (!std::isfinite(v[0])) fail(file, group + " attribute " + name, "is not finite");
  return v[0];
}

// Reads dataset `name` of the gas group as doubles, checking its shape is N x cols.
std::vector<double> read_dataset(const std::string& file, hid_t gas, const char* name,
                                 std::size_t cols, std::size_t& n_rows, bool required,
                                 bool& present) {
  const std::string where = std::string(layout::kGas) + "/" + name;
  present = h5::exists(gas, name);
  if (!present) {
    if (required) fail(file, where, "missing dataset");
    return {};
  }
  const Handle d = h5::open_dataset(gas, name);
  if (!d) fail(file, where, "is not a dataset");
  const h5::Shape sh = h5::dataset_shape(d.id());
  const hsize_t* dims = sh.dims;
  const bool ok_shape = cols == 1 ? (sh.rank == 1 || (sh.rank == 2 && dims[1] == 1))
                                  : (sh.rank == 2 && dims[1] == cols);
  if (!ok_shape)
    fail(file, where, cols == 1 ? "expected a 1-D dataset of length N"
                                : "expected an N x " + std::to_string(cols) + " dataset");
  if (!h5::is_numeric(h5::dataset_class(d.id()))) fail(file, where, "is not numeric");
  if (n_rows == static_cast<std::size_t>(-1)) n_rows = dims[0];
  if (dims[0] != n_rows)
    fail(file, where, "has " + std::to_string(dims[0]) + " rows, expected " +
                          std::to_string(n_rows) + " (NumPart_ThisFile[0])");
  std::vector<double> v(dims[0] * cols);
  if (h5::read_dataset(d.id(), v) < 0) fail(file, where, "cannot be read (truncated or corrupt file?)");
  for (double x : v)
    if (!std::isfinite(x)) fail(file, where, "contains NaN or Inf");
  return v;
}

}  // namespace

double Snapshot::temperature_K(std::size_t i) const {
  const double u_cgs = internal_energy[i] * unit_velocity_cms * unit_velocity_cms;
  return (gamma - 1.0) * mean_molecular_weight * cgs::m_p * u_cgs / cgs::k_B;
}

Snapshot read_snapshot(const std::string& path) {
  h5::quiet();  // our messages, not HDF5's stack dumps
  if (!std::filesystem::exists(path)) fail(path, "file", "does not exist");
  if (!h5::is_hdf5(path)) fail(path, "file", "is not an HDF5 file");
  const Handle f = h5::open_file(path);
  if (!f) fail(path, "file", "cannot be opened as HDF5 (truncated or corrupt?)");

  Snapshot s;
  s.source = path;
  for (const char* g : {layout::kHeader, layout::kUnits, layout::kGas})
    if (!h5::exists(f.id(), g)) fail(path, g, "missing group");

  const Handle header = h5::open_group(f.id(), layout::kHeader);
  const std::string hdr = layout::kHeader;
  s.time = read_scalar_attr(path, header.id(), hdr, layout::kTime, true, 0);
  s.q = read_scalar_attr(path, header.id(), hdr, layout::kMassRatio, true, 0);
  if (!(s.q > 0)) fail(path, hdr + " attribute MassRatio", "must be > 0");
  s.gamma = read_scalar_attr(path, header.id(), hdr, layout::kGamma, true, 0);
  if (!(s.gamma > 1)) fail(path, hdr + " attribute Gamma", "must be > 1");
  s.mean_molecular_weight =
      read_scalar_attr(path, header.id(), hdr, layout::kMeanMolecularWeight, false, 1.0);
  s.frame_omega = read_scalar_attr(path, header.id(), hdr, layout::kFrameOmega, false, 1.0);
  s.dimensions = static_cast<int>(read_scalar_attr(path, header.id(), hdr, layout::kDimensions, false, 3));
  const double npart = read_scalar_attr(path, header.id(), hdr, layout::kNumPartThisFile, true, 0);
  if (npart < 0) fail(path, hdr + " attribute NumPart_ThisFile", "must be >= 0");

  const Handle units = h5::open_group(f.id(), layout::kUnits);
  const std::string un = layout::kUnits;
  s.unit_length_cm = read_scalar_attr(path, units.id(), un, layout::kUnitLength, true, 0);
  s.unit_mass_g = read_scalar_attr(path, units.id(), un, layout::kUnitMass, true, 0);
  s.unit_velocity_cms = read_scalar_attr(path, units.id(), un, layout::kUnitVelocity, true, 0);
  if (!(s.unit_length_cm > 0 && s.unit_mass_g > 0 && s.unit_velocity_cms > 0))
    fail(path, un, "unit attributes must be > 0");

  const Handle gas = h5::open_group(f.id(), layout::kGas);
  std::size_t n = static_cast<std::size_t>(npart);
  bool present = false;
  auto split3 = [&](const std::vector<double>& v, std::vector<double>& a, std::vector<double>& b,
                    std::vector<double>& c) {
    a.resize(n); b.resize(n); c.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = v[3 * i]; b[i] = v[3 * i + 1]; c[i] = v[3 * i + 2];
    }
  };
  split3(read_dataset(path, gas.id(), layout::kCoordinates, 3, n, true, present), s.x, s.y, s.z);
  split3(read_dataset(path, gas.id(), layout::kVelocities, 3, n, true, present), s.vx, s.vy, s.vz);
  s.mass = read_dataset(path, gas.id(), layout::kMasses, 1, n, true, present);
  s.internal_energy = read_dataset(path, gas.id(), layout::kInternalEnergy, 1, n, true, present);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(s.mass[i] > 0)) fail(path, std::string(layout::kGas) + "/Masses", "must be > 0 (row " + std::to_string(i) + ")");
    if (!(s.internal_energy[i] > 0))
      fail(path, std::string(layout::kGas) + "/InternalEnergy", "must be > 0 (row " + std::to_string(i) + ")");
  }
  s.density = read_dataset(path, gas.id(), layout::kDensity, 1, n, false, present);
  s.smoothing_length = read_dataset(path, gas.id(), layout::kSmoothingLength, 1, n, false, present);
  const auto ids = read_dataset(path, gas.id(), layout::kParticleIDs, 1, n, false, present);
  s.ids.assign(ids.begin(), ids.end());
  // Every attribute of /Parameters as text (informative, never required).
  if (h5::exists(f.id(), layout::kParameters)) {
    const Handle params = h5::open_group(f.id(), layout::kParameters);
    if (params) s.parameters = h5::attributes_text(params.id());
  }
  return s;
}

}  // namespace sphdisc::observe
