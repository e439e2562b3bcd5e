#include "sphdisc/observe/snapshot.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>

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

// Reads dataset `name` of the gas group as T (double or uint64), checking its
// shape is N x cols.
template <class T>
std::vector<T> read_dataset(const std::string& file, hid_t gas, const char* name,
                            std::size_t cols, std::size_t n_rows, bool required, bool& present) {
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
  if (dims[0] != n_rows)
    fail(file, where, "has " + std::to_string(dims[0]) + " rows, expected " +
                          std::to_string(n_rows) + " (NumPart_ThisFile[0])");
  std::vector<T> v(dims[0] * cols);
  if (h5::read_dataset(d.id(), v) < 0) fail(file, where, "cannot be read (truncated or corrupt file?)");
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
  const auto n = static_cast<std::size_t>(npart);
  for (const auto& d : layout::kGasDatasets) read_gas_dataset(path, gas.id(), d, n, s);
  // Every attribute of /Parameters as text (informative, never required).
  if (h5::exists(f.id(), layout::kParameters)) {
    const Handle params = h5::open_group(f.id(), layout::kParameters);
    if (params) s.parameters = h5::attributes_text(params.id());
  }
  return s;
}

}  // namespace sphdisc::observe
