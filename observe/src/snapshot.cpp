#include "sphdisc/observe/snapshot.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>

#include "sphdisc/error.hpp"
#include "sphdisc/snapshot_layout.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::observe {
namespace {

// Closes an HDF5 handle on scope exit.
struct H5Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H5Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~H5Handle() {
    if (id >= 0 && close) close(id);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
};

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

double read_scalar_attr(const std::string& file, hid_t obj, const std::string& group,
                        const char* name, bool required, double fallback) {
  if (!has_attr(obj, name)) {
    if (required) fail(file, group + " attribute " + name, "missing (expected a number)");
    return fallback;
  }
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  H5Handle type(H5Aget_type(a.id), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    fail(file, group + " attribute " + name, "is not numeric");
  H5Handle space(H5Aget_space(a.id), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id);
  if (n < 1) fail(file, group + " attribute " + name, "is empty");
  std::vector<double> v(static_cast<std::size_t>(n));
  if (H5Aread(a.id, H5T_NATIVE_DOUBLE, v.data()) < 0)
    fail(file, group + " attribute " + name, "cannot be read as a number");
  if (!std::isfinite(v[0])) fail(file, group + " attribute " + name, "is not finite");
  return v[0];
}

// Reads dataset `name` of the gas group as T (double or uint64), checking its
// shape is N x cols.
template <class T>
std::vector<T> read_dataset(const std::string& file, hid_t gas, const char* name,
                            std::size_t cols, std::size_t n_rows, bool required, bool& present) {
  const std::string where = std::string(layout::kGas) + "/" + name;
  present = H5Lexists(gas, name, H5P_DEFAULT) > 0;
  if (!present) {
    if (required) fail(file, where, "missing dataset");
    return {};
  }
  H5Handle d(H5Dopen2(gas, name, H5P_DEFAULT), H5Dclose);
  if (d.id < 0) fail(file, where, "is not a dataset");
  H5Handle space(H5Dget_space(d.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space.id, dims, nullptr);
  const bool ok_shape = cols == 1 ? (rank == 1 || (rank == 2 && dims[1] == 1))
                                  : (rank == 2 && dims[1] == cols);
  if (!ok_shape)
    fail(file, where, cols == 1 ? "expected a 1-D dataset of length N"
                                : "expected an N x " + std::to_string(cols) + " dataset");
  H5Handle type(H5Dget_type(d.id), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail(file, where, "is not numeric");
  if (dims[0] != n_rows)
    fail(file, where, "has " + std::to_string(dims[0]) + " rows, expected " +
                          std::to_string(n_rows) + " (NumPart_ThisFile[0])");
  std::vector<T> v(dims[0] * cols);
  const hid_t mem = std::is_integral_v<T> ? H5T_NATIVE_UINT64 : H5T_NATIVE_DOUBLE;
  if (!v.empty() && H5Dread(d.id, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(file, where, "cannot be read (truncated or corrupt file?)");
  if constexpr (std::is_floating_point_v<T>)
    for (T x : v)
      if (!std::isfinite(x)) fail(file, where, "contains NaN or Inf");
  return v;
}

using layout::put_column;
using layout::take_column;
// Fields that snapshots do not hold take and give nothing.
template <class V>
void take_column(const V&, NotInSnapshots&, std::size_t, std::size_t) {}
void put_column(std::vector<double>&, const NotInSnapshots&, std::size_t, std::size_t) {}
std::vector<double>& values_for(layout::DatasetValues& v, const NotInSnapshots&) { return v.real; }
template <class T>
std::vector<T>& values_for(layout::DatasetValues& v, const std::vector<T>& field) { return v.of(field); }

// Dataset d into the fields that SPHDISC_PARTICLE_FIELDS places in it.
void read_gas_dataset(const std::string& file, hid_t gas, const layout::GasDatasetInfo& d,
                      std::size_t n, Snapshot& s) {
  bool is_integer = false;
#define SPHDISC_TYPE_OF(type, name, what, snapshot, column) \
  if (layout::GasDataset::k##snapshot == d.id) is_integer = std::is_integral_v<type>;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_TYPE_OF)
#undef SPHDISC_TYPE_OF
  bool present = false;
  layout::DatasetValues v;
  if (is_integer) v.integer = read_dataset<std::uint64_t>(file, gas, d.name, d.columns, n, d.required, present);
  else v.real = read_dataset<double>(file, gas, d.name, d.columns, n, d.required, present);
  if (!present) return;
  if (d.positive)
    for (std::size_t i = 0; i < v.real.size(); ++i)
      if (!(v.real[i] > 0))
        fail(file, std::string(layout::kGas) + "/" + d.name, "must be > 0 (row " + std::to_string(i / d.columns) + ")");
#define SPHDISC_TAKE(type, name, what, snapshot, column) \
  if (layout::GasDataset::k##snapshot == d.id) take_column(values_for(v, s.name), s.name, column, d.columns);
  SPHDISC_PARTICLE_FIELDS(SPHDISC_TAKE)
#undef SPHDISC_TAKE
}

// Every attribute of /Parameters as text: strings as they are, numbers printed.
// Attributes of other types are skipped (they are informative, never required).
herr_t read_parameter(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto& out = *static_cast<std::map<std::string, std::string>*>(data);
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (a.id < 0) return 0;
  H5Handle type(H5Aget_type(a.id), H5Tclose);
  H5Handle space(H5Aget_space(a.id), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.id) != 1) return 0;
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls == H5T_STRING && !H5Tis_variable_str(type.id)) {
    const std::size_t n = H5Tget_size(type.id);
    H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.id, n + 1);
    std::vector<char> buf(n + 1, '\0');
    if (H5Aread(a.id, mem.id, buf.data()) >= 0) out[name] = std::string(buf.data());
  } else if (cls == H5T_STRING) {
    char* p = nullptr;
    H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.id, H5T_VARIABLE);
    if (H5Aread(a.id, mem.id, &p) >= 0 && p) {
      out[name] = p;
      H5free_memory(p);
    }
  } else if (cls == H5T_FLOAT || cls == H5T_INTEGER) {
    double v = 0;
    if (H5Aread(a.id, H5T_NATIVE_DOUBLE, &v) >= 0) {
      char b[32];
      std::snprintf(b, sizeof b, "%.17g", v);
      out[name] = b;
    }
  }
  return 0;
}

}  // namespace

std::vector<double> snapshot_values(const Snapshot& s, layout::GasDataset d) {
  std::vector<double> out;
  const std::size_t cols = layout::gas_dataset(d).columns;
#define SPHDISC_PUT(type, name, what, snapshot, column) \
  if (layout::GasDataset::k##snapshot == d) put_column(out, s.name, column, cols);
  SPHDISC_PARTICLE_FIELDS(SPHDISC_PUT)
#undef SPHDISC_PUT
  return out;
}

double Snapshot::temperature_K(std::size_t i) const {
  const double u_cgs = internal_energy[i] * unit_velocity_cms * unit_velocity_cms;
  return (gamma - 1.0) * mean_molecular_weight * cgs::m_p * u_cgs / cgs::k_B;
}

Snapshot read_snapshot(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // our messages, not HDF5's stack dumps
  if (!std::filesystem::exists(path)) fail(path, "file", "does not exist");
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(path, "file", "is not an HDF5 file");
  H5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (f.id < 0) fail(path, "file", "cannot be opened as HDF5 (truncated or corrupt?)");

  Snapshot s;
  s.source = path;
  for (const char* g : {layout::kHeader, layout::kUnits, layout::kGas})
    if (H5Lexists(f.id, g + 1, H5P_DEFAULT) <= 0) fail(path, g, "missing group");

  H5Handle header(H5Gopen2(f.id, layout::kHeader, H5P_DEFAULT), H5Gclose);
  const std::string hdr = layout::kHeader;
  s.time = read_scalar_attr(path, header.id, hdr, layout::kTime, true, 0);
  s.q = read_scalar_attr(path, header.id, hdr, layout::kMassRatio, true, 0);
  if (!(s.q > 0)) fail(path, hdr + " attribute MassRatio", "must be > 0");
  s.gamma = read_scalar_attr(path, header.id, hdr, layout::kGamma, true, 0);
  if (!(s.gamma > 1)) fail(path, hdr + " attribute Gamma", "must be > 1");
  s.mean_molecular_weight =
      read_scalar_attr(path, header.id, hdr, layout::kMeanMolecularWeight, false, 1.0);
  s.frame_omega = read_scalar_attr(path, header.id, hdr, layout::kFrameOmega, false, 1.0);
  s.dimensions = static_cast<int>(read_scalar_attr(path, header.id, hdr, layout::kDimensions, false, 3));
  const double npart = read_scalar_attr(path, header.id, hdr, layout::kNumPartThisFile, true, 0);
  if (npart < 0) fail(path, hdr + " attribute NumPart_ThisFile", "must be >= 0");

  H5Handle units(H5Gopen2(f.id, layout::kUnits, H5P_DEFAULT), H5Gclose);
  const std::string un = layout::kUnits;
  s.unit_length_cm = read_scalar_attr(path, units.id, un, layout::kUnitLength, true, 0);
  s.unit_mass_g = read_scalar_attr(path, units.id, un, layout::kUnitMass, true, 0);
  s.unit_velocity_cms = read_scalar_attr(path, units.id, un, layout::kUnitVelocity, true, 0);
  if (!(s.unit_length_cm > 0 && s.unit_mass_g > 0 && s.unit_velocity_cms > 0))
    fail(path, un, "unit attributes must be > 0");

  H5Handle gas(H5Gopen2(f.id, layout::kGas, H5P_DEFAULT), H5Gclose);
  const auto n = static_cast<std::size_t>(npart);
  for (const auto& d : layout::kGasDatasets) read_gas_dataset(path, gas.id, d, n, s);
  if (H5Lexists(f.id, layout::kParameters + 1, H5P_DEFAULT) > 0) {
    H5Handle params(H5Gopen2(f.id, layout::kParameters, H5P_DEFAULT), H5Gclose);
    if (params.id >= 0) {
      hsize_t idx = 0;
      H5Aiterate2(params.id, H5_INDEX_NAME, H5_ITER_NATIVE, &idx, read_parameter, &s.parameters);
    }
  }
  return s;
}

}  // namespace sphdisc::observe
