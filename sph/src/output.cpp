#include "sphdisc/output.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <type_traits>

#include "h5_memory_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/health.hpp"
#include "sphdisc/output_claim.hpp"
#include "sphdisc/snapshot_layout.hpp"
#include "sphdisc/version.hpp"

namespace sphdisc {
namespace {

struct H5File {
  hid_t id;
  explicit H5File(hid_t i) : id(i) {}
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
};

void check(herr_t status, const std::string& path, const std::string& what) {
  if (status < 0) throw IoError(path + ": HDF5 write failed (" + what + "): disk full or unwritable?");
}

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native_type<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <>
hid_t native_type<unsigned int>() { return H5T_NATIVE_UINT; }
template <>
hid_t native_type<int>() { return H5T_NATIVE_INT; }

template <class T>
void attr(hid_t obj, const char* name, const std::vector<T>& v, const std::string& path) {
  const hsize_t n = v.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(obj, name, native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t s = H5Awrite(a, native_type<T>(), v.data());
  H5Aclose(a);
  H5Sclose(space);
  check(s, path, name);
}
template <class T>
void scalar_attr(hid_t obj, const char* name, T v, const std::string& path) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t s = H5Awrite(a, native_type<T>(), &v);
  H5Aclose(a);
  H5Sclose(space);
  check(s, path, name);
}
void attr(hid_t obj, const char* name, double v, const std::string& path) { scalar_attr(obj, name, v, path); }
// A scalar int, the type GADGET writes its flags and NumFilesPerSnapshot in.
void attr_int(hid_t obj, const char* name, int v, const std::string& path) { scalar_attr(obj, name, v, path); }
void attr(hid_t obj, const char* name, const std::string& v, const std::string& path) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(1, v.size()));
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t s = H5Awrite(a, type, v.empty() ? "" : v.c_str());
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  check(s, path, name);
}

// A dataset of N rows x cols, chunked with the Fletcher32 checksum filter
// (verified by HDF5 on every read), carrying its units (SWIFT-style) as
// attributes so the file explains itself.
template <class T>
void dataset(hid_t group, const char* name, const std::vector<T>& data, std::size_t cols,
             const std::string& units, double to_cgs, const std::string& path) {
  const hsize_t rows = cols ? data.size() / cols : 0;
  hsize_t dims[2] = {rows, cols};
  const int rank = cols == 1 ? 1 : 2;
  hid_t space = H5Screate_simple(rank, dims, nullptr);
  hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  if (rows > 0) {
    hsize_t chunk[2] = {std::min<hsize_t>(rows, 65536), cols};
    H5Pset_chunk(plist, rank, chunk);
    H5Pset_fletcher32(plist);
  }
  hid_t d = H5Dcreate2(group, name, native_type<T>(), space, H5P_DEFAULT, plist, H5P_DEFAULT);
  herr_t s = d < 0 ? -1 : 0;
  if (d >= 0 && rows > 0) s = H5Dwrite(d, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  if (d >= 0) {
    attr(d, "units", units, path);
    attr(d, "to_cgs", to_cgs, path);
    H5Dclose(d);
  }
  H5Pclose(plist);
  H5Sclose(space);
  check(s, path, name);
}

double to_cgs(layout::Unit unit, const Units& u) {
  const double V = u.velocity_cms();
  switch (unit) {
    case layout::Unit::kNone: return 1.0;
    case layout::Unit::kLength: return u.length_cm;
    case layout::Unit::kVelocity: return V;
    case layout::Unit::kMass: return u.gas_mass_g();
    case layout::Unit::kDensity: return u.density_gcc;
    case layout::Unit::kSpecificEnergy: return V * V;
    case layout::Unit::kPressure: return u.density_gcc * V * V;
  }
  return 1.0;
}

// Dataset d of /PartType0 from the particle fields that SPHDISC_PARTICLE_FIELDS
// places in it, each in its column.
void gas_dataset(hid_t gas, const layout::GasDatasetInfo& d, const Particles& p, const Units& u,
                 const std::string& path) {
  layout::DatasetValues v;
  bool is_integer = false;
#define SPHDISC_FILL(type, name, what, snapshot, column)              \
  if (layout::GasDataset::k##snapshot == d.id) {                      \
    layout::put_column(v.of(p.name), p.name, column, d.columns);       \
    is_integer = std::is_integral_v<type>;                             \
  }
  SPHDISC_PARTICLE_FIELDS(SPHDISC_FILL)
#undef SPHDISC_FILL
  const double cgs = to_cgs(d.unit, u);
  if (is_integer) dataset(gas, d.name, v.integer, d.columns, d.units, cgs, path);
  else dataset(gas, d.name, v.real, d.columns, d.units, cgs, path);
}

}  // namespace

void write_snapshot(const std::string& path, const Simulation& sim) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  {
    // Built in memory, written by commit_memory_h5 (h5_memory_file.hpp says why).
    H5File f(detail::create_memory_h5(path));
    if (f.id < 0) throw IoError(path + ": cannot create HDF5 file in memory");
    const Particles& p = sim.particles();
    const Scene& s = sim.scene();
    const Units& u = sim.units();
    const std::size_t n = p.size();
    {
      hid_t hdr = H5Gcreate2(f.id, layout::kHeader, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      std::vector<unsigned int> npart(6, 0);
      npart[0] = static_cast<unsigned int>(n);
      attr(hdr, layout::kTime, sim.time(), path);
      attr(hdr, layout::kNumPartThisFile, npart, path);
      attr(hdr, layout::kNumPartTotal, npart, path);
      attr(hdr, "NumPart_Total_HighWord", std::vector<unsigned int>(6, 0), path);
      std::vector<double> mass_table(6, 0.0);  // per-particle masses in Masses
      attr(hdr, layout::kMassTable, mass_table, path);
      // What GADGET readers read besides the counts and MassTable (GADGET-4's
      // read_header_fields, SPLASH's, yt's and pynbody's GADGET HDF5 readers;
      // docs/file-formats.md): one file; not cosmological (no redshift, no
      // Hubble scaling of the units) nor periodic (BoxSize 0); none of
      // GADGET's cooling, star formation, feedback, stellar ages or metals;
      // double precision datasets.
      attr_int(hdr, "NumFilesPerSnapshot", 1, path);
      attr(hdr, "Redshift", 0.0, path);
      attr(hdr, "BoxSize", 0.0, path);
      attr(hdr, "Omega0", 0.0, path);
      attr(hdr, "OmegaLambda", 0.0, path);
      attr(hdr, "HubbleParam", 1.0, path);
      for (const char* flag : {"Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"})
        attr_int(hdr, flag, 0, path);
      attr_int(hdr, "Flag_DoublePrecision", 1, path);
      attr(hdr, layout::kMassRatio, s.q(), path);
      attr(hdr, layout::kGamma, s.gamma, path);
      attr(hdr, layout::kMeanMolecularWeight, s.mean_molecular_weight, path);
      attr(hdr, layout::kFrameOmega, s.frame == Frame::kBinary ? 1.0 : 0.0, path);
      attr(hdr, layout::kDimensions, static_cast<double>(s.dimensions), path);
      attr(hdr, "Frame", std::string(s.frame == Frame::kBinary ? "co-rotating binary frame: origin at the primary, x towards the secondary at x = 1, z along the orbital angular momentum, Omega = 1"
                                     : s.frame == Frame::kPointMass ? "inertial frame, point mass 1 at the origin" : "inertial frame, no gravity"), path);
      attr(hdr, "PrimaryMass_Msun", s.m1_msun, path);
      attr(hdr, "SecondaryMass_Msun", s.m2_msun, path);
      attr(hdr, "Separation_cm", s.separation_cm, path);
      attr(hdr, "OrbitalPeriod_s", u.period_s(), path);
      attr(hdr, "ParticleMass", sim.particle_mass(), path);
      attr(hdr, "SmoothingLength", s.h, path);
      attr(hdr, "Injected", static_cast<double>(sim.counts().injected), path);
      attr(hdr, "Accreted", static_cast<double>(sim.counts().accreted), path);
      attr(hdr, "Ejected", static_cast<double>(sim.counts().ejected), path);
      attr(hdr, "Steps", static_cast<double>(sim.steps()), path);
      // How often each floor bound over the run (docs/robustness.md).
#define SPHDISC_CLAMP_ATTR(name, column, attribute, what) \
  attr(hdr, attribute, static_cast<double>(sim.clamps().name), path);
      SPHDISC_CLAMPS(SPHDISC_CLAMP_ATTR)
#undef SPHDISC_CLAMP_ATTR
      H5Gclose(hdr);

      hid_t un = H5Gcreate2(f.id, layout::kUnits, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      attr(un, layout::kUnitLength, u.length_cm, path);
      attr(un, layout::kUnitMass, u.gas_mass_g(), path);
      attr(un, layout::kUnitVelocity, u.velocity_cms(), path);
      attr(un, "UnitTime_in_s", u.time_s(), path);
      attr(un, "UnitDensity_in_cgs", u.density_gcc, path);
      attr(un, "UnitTemperature_in_K", u.temperature_K(), path);
      attr(un, "GravitatingMass_in_g", u.total_mass_g, path);
      H5Gclose(un);

      hid_t par = H5Gcreate2(f.id, layout::kParameters, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      for (const auto& [k, v] : s.flat) attr(par, k.c_str(), v, path);
      attr(par, "scene_file", s.source, path);
      attr(par, "code_version", std::string(kVersion), path);
      attr(par, "git_revision", std::string(kGitRevision), path);
      if (!current_run_id().empty()) attr(par, "run_id", current_run_id(), path);
      H5Gclose(par);

      hid_t gas = H5Gcreate2(f.id, layout::kGas, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      for (const auto& d : layout::kGasDatasets) gas_dataset(gas, d, p, u, path);
      // Derived, not a particle field.
      std::vector<double> T(n);
      for (std::size_t i = 0; i < n; ++i) T[i] = u.temperature_from_internal_energy(p.internal_energy[i]);
      dataset(gas, "Temperature", T, 1, "K", 1.0, path);
      H5Gclose(gas);
    }
    const hid_t id = f.id;
    f.id = -1;  // commit_memory_h5 closes it
    detail::commit_memory_h5(id, path);
  }
}

void write_diagnostics_csv(const std::string& path, const std::vector<DiagnosticsRow>& rows) {
  std::ostringstream o;
  o << csv_run_comment();
  const char* sep = "";
  const DiagnosticsRow header{};
  for_each_diagnostics_column(header, [&](const char* name, const auto&) {
    o << sep << name;
    sep = ",";
  });
  o << '\n';
  o.precision(10);
  for (const auto& r : rows) {
    sep = "";
    for_each_diagnostics_column(r, [&](const char*, const auto& v) {
      o << sep << v;
      sep = ",";
    });
    o << '\n';
  }
  write_file_atomically(path, o.str());
}

}  // namespace sphdisc
