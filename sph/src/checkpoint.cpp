#include "sphdisc/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>

#include "h5_memory_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/version.hpp"

namespace sphdisc {
namespace {

namespace fs = std::filesystem;

constexpr const char* kStateGroup = "/Checkpoint";
constexpr const char* kParticlesGroup = "/Particles";
constexpr const char* kDiagnostics = "/Diagnostics";
constexpr double kFormatVersion = 2;  // 2: limiter fields, floor counts
const std::size_t kDiagnosticsColumns = [] {
  std::size_t n = 0;
  const DiagnosticsRow row{};
  for_each_diagnostics_column(row, [&](const char*, const auto&) { ++n; });
  return n;
}();

struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
};

template <class T>
hid_t native();
template <>
hid_t native<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native<std::uint64_t>() { return H5T_NATIVE_UINT64; }

// ---- writing: every failure is an IoError naming the final file ----------

struct Writer {
  std::string path;  // final name, for messages
  void ok(herr_t s, const std::string& what) const {
    if (s < 0) throw IoError(path + ": checkpoint write failed (" + what + "): disk full or unwritable?");
  }
  void ok_id(hid_t id, const std::string& what) const { ok(id < 0 ? -1 : 0, what); }

  template <class T>
  void scalar(hid_t obj, const char* name, T v) const {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle a(H5Acreate2(obj, name, native<T>(), space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    ok_id(a.id, name);
    ok(H5Awrite(a.id, native<T>(), &v), name);
  }
  void text(hid_t obj, const char* name, const std::string& v) const {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.id, std::max<std::size_t>(1, v.size()));
    H5Tset_strpad(type.id, H5T_STR_NULLPAD);  // keeps every byte, embedded NULs included
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle a(H5Acreate2(obj, name, type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    ok_id(a.id, name);
    std::string buf = v.empty() ? std::string(1, '\0') : v;
    ok(H5Awrite(a.id, type.id, buf.data()), name);
  }
  // rows x cols, chunked, Fletcher32 (verified by HDF5 on read).
  template <class T>
  void dataset(hid_t group, const char* name, const T* data, hsize_t rows, hsize_t cols) const {
    const hsize_t dims[2] = {rows, cols};
    const int rank = cols == 1 ? 1 : 2;
    Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (rows > 0) {
      const hsize_t chunk[2] = {std::min<hsize_t>(rows, 65536), cols};
      ok(H5Pset_chunk(plist.id, rank, chunk), name);
      ok(H5Pset_fletcher32(plist.id), name);
    }
    Handle d(H5Dcreate2(group, name, native<T>(), space.id, H5P_DEFAULT, plist.id, H5P_DEFAULT),
             H5Dclose);
    ok_id(d.id, name);
    if (rows > 0) ok(H5Dwrite(d.id, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  }
};

// ---- reading: every defect is an InputError "FILE: WHERE: what" ------------

struct Reader {
  std::string path;
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(path + ": " + where + ": " + what);
  }
  template <class T>
  T scalar(hid_t obj, const char* name) const {
    const std::string where = std::string(kStateGroup) + " attribute " + name;
    if (H5Aexists(obj, name) <= 0) fail(where, "missing");
    Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
    Handle space(H5Aget_space(a.id), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.id) != 1) fail(where, "expected a scalar");
    T v{};
    if (H5Aread(a.id, native<T>(), &v) < 0) fail(where, "cannot be read");
    return v;
  }
  std::string text(hid_t obj, const char* name) const {
    const std::string where = std::string(kStateGroup) + " attribute " + name;
    if (H5Aexists(obj, name) <= 0) fail(where, "missing");
    Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
    Handle type(H5Aget_type(a.id), H5Tclose);
    if (H5Tget_class(type.id) != H5T_STRING || H5Tis_variable_str(type.id) > 0)
      fail(where, "expected a fixed-length string");
    const std::size_t n = H5Tget_size(type.id);
    std::string buf(n, '\0');
    if (H5Aread(a.id, type.id, buf.data()) < 0) fail(where, "cannot be read");
    while (!buf.empty() && buf.back() == '\0') buf.pop_back();
    return buf;
  }
  template <class T>
  std::vector<T> dataset(hid_t group, const std::string& group_name, const char* name,
                         hsize_t rows, hsize_t cols) const {
    const std::string where = group_name + "/" + name;
    if (H5Lexists(group, name, H5P_DEFAULT) <= 0) fail(where, "missing dataset");
    Handle d(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
    if (d.id < 0) fail(where, "is not a dataset");
    Handle space(H5Dget_space(d.id), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.id);
    hsize_t dims[2] = {0, 0};
    if (rank < 1 || rank > 2) fail(where, "expected a 1-D or 2-D dataset");
    H5Sget_simple_extent_dims(space.id, dims, nullptr);
    if (rank == 1) dims[1] = 1;
    if (dims[0] != rows || dims[1] != cols)
      fail(where, "has " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                      " values, expected " + std::to_string(rows) + " x " + std::to_string(cols));
    std::vector<T> v(rows * cols);
    if (!v.empty() && H5Dread(d.id, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail(where, "cannot be read: checksum mismatch or truncated file (corrupt checkpoint)");
    return v;
  }
};

}  // namespace

std::string checkpoint_file_name(std::size_t steps) {
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint_%012zu.h5", steps);
  return name;
}

void write_checkpoint(const std::string& path, const Simulation& sim, const RunLoopState& loop,
                      const SceneSource& scene) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Writer w{path};
  {
    {
      // Built in memory and written (fsync, rename) by commit_memory_h5.
      Handle f(detail::create_memory_h5(path), H5Fclose);
      if (f.id < 0) throw IoError(path + ": cannot create checkpoint in memory");
      const SimulationState st = sim.state();
      {
        Handle g(H5Gcreate2(f.id, kStateGroup, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        w.ok_id(g.id, kStateGroup);
        w.scalar(g.id, "FormatVersion", kFormatVersion);
        w.text(g.id, "code_version", kVersion);
        w.text(g.id, "git_revision", kGitRevision);
        w.scalar(g.id, "Time", st.time);
        w.scalar<std::uint64_t>(g.id, "Steps", st.steps);
        w.scalar(g.id, "DtNext", st.dt_next);
        w.scalar<std::uint64_t>(g.id, "Injected", st.counts.injected);
        w.scalar<std::uint64_t>(g.id, "Accreted", st.counts.accreted);
        w.scalar<std::uint64_t>(g.id, "Ejected", st.counts.ejected);
        w.scalar<std::uint64_t>(g.id, "NextID", st.next_id);
        w.scalar(g.id, "ParticleMass", st.particle_mass);
#define SPHDISC_WRITE_CLAMP(name, column, attribute, what) w.scalar<std::uint64_t>(g.id, attribute, st.clamps.name);
        SPHDISC_CLAMPS(SPHDISC_WRITE_CLAMP)
#undef SPHDISC_WRITE_CLAMP
        w.scalar<std::uint64_t>(g.id, "NumParticles", sim.particles().size());
        w.scalar<std::uint64_t>(g.id, "NextOutput", loop.next_output);
        w.scalar<std::uint64_t>(g.id, "DiagnosticsCount", loop.diagnostics_count);
        w.scalar(g.id, "NextDiagnostics", loop.next_diagnostics);
        w.scalar<std::uint64_t>(g.id, "AccretedAtLastDiagnostics", loop.accreted_at_last);
        w.scalar(g.id, "TimeOfLastDiagnostics", loop.t_last_diagnostics);
        w.scalar(g.id, "NextCheckpoint", loop.next_checkpoint);
        w.scalar<std::uint64_t>(g.id, "DiagnosticsRows", loop.rows.size());
        w.text(g.id, "SceneFile", scene.path);
        w.text(g.id, "SceneText", scene.text);
        w.scalar<std::uint64_t>(g.id, "SceneOverrides", scene.overrides.size());
        for (std::size_t k = 0; k < scene.overrides.size(); ++k)
          w.text(g.id, ("SceneOverride_" + std::to_string(k)).c_str(), scene.overrides[k]);
      }
      {
        Handle g(H5Gcreate2(f.id, kParticlesGroup, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        w.ok_id(g.id, kParticlesGroup);
        const Particles& p = sim.particles();
#define SPHDISC_WRITE_FIELD(type, name, ...) w.dataset<type>(g.id, #name, p.name.data(), p.name.size(), 1);
        SPHDISC_PARTICLE_FIELDS(SPHDISC_WRITE_FIELD)
#undef SPHDISC_WRITE_FIELD
      }
      {
        std::vector<double> d;
        d.reserve(loop.rows.size() * kDiagnosticsColumns);
        for (const auto& r : loop.rows)
          for_each_diagnostics_column(r, [&](const char*, const auto& v) { d.push_back(static_cast<double>(v)); });
        w.dataset<double>(f.id, kDiagnostics, d.data(), loop.rows.size(), kDiagnosticsColumns);
      }
      // fsync before the rename: a crash after it must not find the name
      // pointing at unwritten blocks.
      const hid_t id = f.id;
      f.id = -1;
      detail::commit_memory_h5(id, path);
    }
  }
}

Checkpoint read_checkpoint(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Reader r{path};
  if (!fs::exists(path)) r.fail("file", "does not exist");
  if (H5Fis_hdf5(path.c_str()) <= 0) r.fail("file", "is not an HDF5 file (truncated or corrupt checkpoint?)");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (f.id < 0) r.fail("file", "cannot be opened as HDF5 (truncated or corrupt checkpoint?)");
  for (const char* g : {kStateGroup, kParticlesGroup})
    if (H5Lexists(f.id, g + 1, H5P_DEFAULT) <= 0) r.fail(g, "missing group (not a sphdisc checkpoint?)");
  Checkpoint c;
  c.path = path;
  std::uint64_t n = 0, n_rows = 0;
  {
    Handle g(H5Gopen2(f.id, kStateGroup, H5P_DEFAULT), H5Gclose);
    if (r.scalar<double>(g.id, "FormatVersion") != kFormatVersion)
      r.fail(std::string(kStateGroup) + " attribute FormatVersion", "unsupported checkpoint format");
    auto& s = c.state;
    s.time = r.scalar<double>(g.id, "Time");
    s.steps = r.scalar<std::uint64_t>(g.id, "Steps");
    s.dt_next = r.scalar<double>(g.id, "DtNext");
    s.counts.injected = r.scalar<std::uint64_t>(g.id, "Injected");
    s.counts.accreted = r.scalar<std::uint64_t>(g.id, "Accreted");
    s.counts.ejected = r.scalar<std::uint64_t>(g.id, "Ejected");
    s.next_id = r.scalar<std::uint64_t>(g.id, "NextID");
    s.particle_mass = r.scalar<double>(g.id, "ParticleMass");
#define SPHDISC_READ_CLAMP(name, column, attribute, what) s.clamps.name = r.scalar<std::uint64_t>(g.id, attribute);
    SPHDISC_CLAMPS(SPHDISC_READ_CLAMP)
#undef SPHDISC_READ_CLAMP
    n = r.scalar<std::uint64_t>(g.id, "NumParticles");
    auto& l = c.loop;
    l.next_output = r.scalar<std::uint64_t>(g.id, "NextOutput");
    l.diagnostics_count = r.scalar<std::uint64_t>(g.id, "DiagnosticsCount");
    l.next_diagnostics = r.scalar<double>(g.id, "NextDiagnostics");
    l.accreted_at_last = r.scalar<std::uint64_t>(g.id, "AccretedAtLastDiagnostics");
    l.t_last_diagnostics = r.scalar<double>(g.id, "TimeOfLastDiagnostics");
    l.next_checkpoint = r.scalar<double>(g.id, "NextCheckpoint");
    n_rows = r.scalar<std::uint64_t>(g.id, "DiagnosticsRows");
    c.scene.path = r.text(g.id, "SceneFile");
    c.scene.text = r.text(g.id, "SceneText");
    const auto n_ov = r.scalar<std::uint64_t>(g.id, "SceneOverrides");
    if (n_ov > 10000) r.fail(std::string(kStateGroup) + " attribute SceneOverrides", "implausible count");
    for (std::uint64_t k = 0; k < n_ov; ++k)
      c.scene.overrides.push_back(r.text(g.id, ("SceneOverride_" + std::to_string(k)).c_str()));
    if (!(std::isfinite(s.time) && std::isfinite(s.dt_next) && s.dt_next > 0))
      r.fail(kStateGroup, "Time or DtNext is not a finite positive number");
  }
  {
    Handle g(H5Gopen2(f.id, kParticlesGroup, H5P_DEFAULT), H5Gclose);
    Particles& p = c.particles;
#define SPHDISC_READ_FIELD(type, name, ...) p.name = r.dataset<type>(g.id, kParticlesGroup, #name, n, 1);
    SPHDISC_PARTICLE_FIELDS(SPHDISC_READ_FIELD)
#undef SPHDISC_READ_FIELD
  }
  const auto d = r.dataset<double>(f.id, "", kDiagnostics + 1, n_rows, kDiagnosticsColumns);
  for (std::size_t i = 0; i < n_rows; ++i) {
    const double* v = &d[i * kDiagnosticsColumns];
    DiagnosticsRow row{};
    std::size_t k = 0;
    for_each_diagnostics_column(row, [&](const char*, auto& m) { m = static_cast<std::decay_t<decltype(m)>>(v[k++]); });
    c.loop.rows.push_back(row);
  }
  return c;
}

std::vector<std::string> list_checkpoints(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() == 26 && name.rfind("checkpoint_", 0) == 0 && name.substr(23) == ".h5")
      out.push_back(it->path().string());
  }
  std::sort(out.rbegin(), out.rend());  // zero-padded step counts: name order is step order
  return out;
}

Checkpoint load_newest_checkpoint(const std::string& dir, std::vector<std::string>* passed_over) {
  if (!fs::is_directory(dir)) throw InputError(dir + ": --resume: not a directory");
  const auto files = list_checkpoints(dir);
  if (files.empty()) throw InputError(dir + ": --resume: no checkpoint_*.h5 in this directory");
  std::string reasons;
  for (const auto& f : files) {
    try {
      Checkpoint c = read_checkpoint(f);
      (void)scene_of(c);  // the stored scene must still parse
      return c;
    } catch (const InputError& e) {
      if (passed_over) passed_over->push_back(e.what());
      reasons += std::string(reasons.empty() ? "" : "; ") + e.what();
    }
  }
  throw InputError(dir + ": --resume: no intact checkpoint (" + reasons + ")");
}

Scene scene_of(const Checkpoint& c) {
  return parse_scene(c.scene.text, c.scene.path, c.scene.overrides);
}

}  // namespace sphdisc
