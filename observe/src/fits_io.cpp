#include "sphdisc/observe/fits_io.hpp"

#include <fitsio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "fits_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/output_claim.hpp"
#include "sphdisc/version.hpp"

namespace sphdisc::observe {

std::string fits_message(int status) {
  char text[FLEN_STATUS] = {0};
  fits_get_errstatus(status, text);
  return text;
}

FitsFile FitsFile::try_open(const std::string& path, Syntax syntax, int* status) {
  FitsFile r;
  r.path_ = path;
  int st = 0;
  if (syntax == Syntax::kDiskFile) fits_open_diskfile(&r.f_, path.c_str(), READONLY, &st);
  else fits_open_file(&r.f_, path.c_str(), READONLY, &st);
  if (st) r.f_ = nullptr;  // cfitsio has freed what it allocated
  if (status) *status = st;
  return r;
}

FitsFile FitsFile::open(const std::string& path, Syntax syntax, const std::string& open_what) {
  int st = 0;
  FitsFile r = try_open(path, syntax, &st);
  if (!r)
    throw InputError(path + ": " + (open_what.empty() ? "file: cannot be opened as FITS" : open_what) +
                     " (" + fits_message(st) + ")");
  return r;
}

FitsFile FitsFile::create(const std::string& path, const std::string& label) {
  FitsFile r;
  r.path_ = path;
  int st = 0;
  fits_create_diskfile(&r.f_, path.c_str(), &st);
  if (st) {
    r.f_ = nullptr;
    throw IoError(label + ": cannot be written (create: " + fits_message(st) + ")");
  }
  return r;
}

FitsFile& FitsFile::operator=(FitsFile&& o) noexcept {
  if (this != &o) {
    close();
    f_ = std::exchange(o.f_, nullptr);
    path_ = std::move(o.path_);
  }
  return *this;
}

FitsFile::~FitsFile() { close(); }

int FitsFile::close() {
  int st = 0;
  if (f_) fits_close_file(f_, &st);
  f_ = nullptr;
  return st;
}

FitsFile::Key FitsFile::read_key(const char* key, double& value) const {
  int st = 0;
  double v = value;
  fits_read_key(f_, TDOUBLE, key, &v, nullptr, &st);
  if (st == KEY_NO_EXIST) return Key::kMissing;
  if (st) return Key::kBad;
  value = v;
  return Key::kOk;
}

bool FitsFile::read_key(const char* key, std::string& value) const {
  char v[FLEN_VALUE] = {0};
  int st = 0;
  fits_read_key_str(f_, key, v, nullptr, &st);
  if (st) return false;
  value = v;
  while (!value.empty() && value.back() == ' ') value.pop_back();
  return true;
}

int FitsFile::num_hdus() const {
  int n = 0, st = 0;
  fits_get_num_hdus(f_, &n, &st);
  return st ? 0 : n;
}

int FitsFile::move_to(int h) const {
  int type = 0, st = 0;
  fits_movabs_hdu(f_, h, &type, &st);
  return st ? -1 : type;
}

std::vector<std::pair<int, int>> FitsFile::image_hdus(int* unreadable, int* status) const {
  std::vector<std::pair<int, int>> out;
  if (unreadable) *unreadable = 0;
  if (status) *status = 0;
  const int n = num_hdus();
  for (int h = 1; h <= n; ++h) {
    int type = 0, naxis = 0, st = 0;
    fits_movabs_hdu(f_, h, &type, &st);
    if (!st && type == IMAGE_HDU) fits_get_img_dim(f_, &naxis, &st);
    if (st) {
      if (unreadable) *unreadable = h;
      if (status) *status = st;
      break;
    }
    if (type == IMAGE_HDU && naxis > 0) out.push_back({h, naxis});
  }
  return out;
}

bool FitsFile::move_to_table(const char* name) const {
  int st = 0;
  fits_movnam_hdu(f_, BINARY_TBL, const_cast<char*>(name), 0, &st);
  return st == 0;
}

void FitsFile::verify_checksums() const {
  const int n = num_hdus();
  for (int h = 1; h <= n; ++h) {
    int data_ok = 0, hdu_ok = 0, st = 0;
    if (move_to(h) < 0) break;
    if (fits_verify_chksum(f_, &data_ok, &hdu_ok, &st)) break;
    if (data_ok < 0 || hdu_ok < 0)
      throw InputError(path_ + ": HDU " + std::to_string(h) + ": " +
                       (data_ok < 0 ? "DATASUM" : "CHECKSUM") +
                       " does not match the data (file corrupted after writing)");
  }
  move_to(1);
}

namespace {

// A FITS file being written to a temporary name; every cfitsio call goes
// through ok(), which turns a failure into an IoError naming the final file.
class FitsWriter {
 public:
  explicit FitsWriter(const std::string& path)
      : out_(path), file_(FitsFile::create(out_.temp_path(), path)), f_(file_.get()) {}
  fitsfile* f() { return f_; }
  void ok(const char* what) {
    if (status_) throw IoError(out_.final_path() + ": cannot be written (" + what + ": " +
                               fits_message(status_) + ")");
  }
  int* st() { return &status_; }
  void key(const char* k, double v, const char* comment) {
    fits_write_key(f_, TDOUBLE, k, &v, comment, &status_);
    ok(k);
  }
  void key(const char* k, long v, const char* comment) {
    fits_write_key(f_, TLONG, k, &v, comment, &status_);
    ok(k);
  }
  void key(const char* k, const std::string& v, const char* comment) {
    // 68 characters fit one card; longer values would need the CONTINUE
    // convention, so keep the tail (the file name part) instead.
    std::string s = v.size() > 68 ? v.substr(v.size() - 68) : v;
    fits_write_key_str(f_, k, s.c_str(), comment, &status_);
    ok(k);
  }
  void flag(const char* k, bool v, const char* comment) {
    int b = v ? 1 : 0;
    fits_write_key_log(f_, k, b, comment, &status_);
    ok(k);
  }
  void comment(const std::string& c) {
    fits_write_comment(f_, c.c_str(), &status_);
    ok("COMMENT");
  }
  void common(const FitsMetadata& m, const char* product) {
    key("PRODUCT", std::string(product), "sphdisc product");
    key("ORIGIN", std::string("sphdisc"), "software that wrote this file");
    key("SWVERS", std::string(kVersion), "sphdisc version");
    key("SWREV", std::string(kGitRevision), "sphdisc git revision");
    fits_write_date(f_, &status_);
    ok("DATE");
    if (!current_run_id().empty()) key("RUNID", current_run_id(), "sphdisc run that wrote this file (run.json)");
    key("SCENE", m.scene, "scene of the simulation");
    key("SNAPSHOT", m.snapshot, "snapshot observed");
    key("SIMTIME", m.time, "[d12/v0] snapshot time, code units");
    key("INCLIN", m.inclination_deg, "[deg] orbital inclination");
    key("MASSRAT", m.q, "q = M2/M1");
    key("K1", m.k1_kms, "[km/s] primary radial velocity semi-amplitude");
    key("K2", m.k2_kms, "[km/s] secondary radial velocity semi-amplitude");
    key("GAMMA", m.gamma_kms, "[km/s] systemic velocity");
    if (!m.emissivity.empty()) key("EMISSIV", m.emissivity, "emissivity law");
    comment("Phase 0: inferior conjunction of the secondary. Velocities are inertial,");
    comment("about the centre of mass; v_r = GAMMA - Vx cos(2 pi phase) + Vy sin(2 pi phase).");
  }
  void checksum() {
    fits_write_chksum(f_, &status_);
    ok("CHECKSUM");
  }
  void finish() {
    status_ = file_.close();
    f_ = nullptr;
    ok("close");
    out_.commit();
  }

 private:
  AtomicFile out_;
  FitsFile file_;
  fitsfile* f_ = nullptr;
  int status_ = 0;
};

void write_empty_primary(FitsWriter& w, const FitsMetadata& m, const char* product) {
  fits_create_img(w.f(), BYTE_IMG, 0, nullptr, w.st());
  w.ok("primary HDU");
  w.common(m, product);
  w.checksum();
}

bool phases_regular(const std::vector<double>& p) {
  if (p.size() < 2) return true;
  const double d = (p.back() - p.front()) / (p.size() - 1);
  if (!(d > 0)) return false;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (std::abs(p[k] - (p.front() + d * k)) > 1e-9) return false;
  return true;
}

// Reader side: cfitsio failures become InputError "FILE: WHERE: what".
struct FitsReader {
  std::string path;
  FitsFile file;
  fitsfile* f = nullptr;
  int status = 0;
  explicit FitsReader(const std::string& p) : path(p) {
    if (!std::filesystem::exists(p)) throw InputError(p + ": file: does not exist");
    file = FitsFile::open(p);
    f = file.get();
    file.verify_checksums();
  }
  [[noreturn]] void fail(const std::string& where, const std::string& what) {
    throw InputError(path + ": " + where + ": " + what);
  }
  double num(const char* k, const std::string& hdu, bool required, double fallback) {
    double v = fallback;
    const FitsFile::Key got = file.read_key(k, v);
    if (got == FitsFile::Key::kMissing) {
      if (required) fail(hdu + " keyword " + k, "missing");
      return fallback;
    }
    if (got == FitsFile::Key::kBad) fail(hdu + " keyword " + k, "is not a number");
    if (!std::isfinite(v)) fail(hdu + " keyword " + k, "is not finite");
    return v;
  }
  std::string str(const char* k) {
    std::string v;
    file.read_key(k, v);
    return v;
  }
};

std::string upper_trim(std::string s) {
  while (!s.empty() && s.back() == ' ') s.pop_back();
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void write_trailed_spectra_fits(const std::string& path, const TrailedSpectra& s,
                                const FitsMetadata& meta) {
  FitsWriter w(path);
  long naxes[2] = {s.velocity.n, static_cast<long>(s.phases.size())};
  fits_create_img(w.f(), DOUBLE_IMG, 2, naxes, w.st());
  w.ok("image");
  w.key("BUNIT", std::string("s/km"), "flux density: fraction of line flux per km/s");
  w.key("WCSAXES", 2L, "number of WCS axes");
  w.key("CTYPE1", std::string("VELO"), "line-of-sight (radial) velocity, receding > 0");
  w.key("CUNIT1", std::string("km/s"), "");
  w.key("CRPIX1", 1.0, "");
  w.key("CRVAL1", s.velocity.v_first_kms, "[km/s] centre of the first bin");
  w.key("CDELT1", s.velocity.dv_kms, "[km/s] bin width");
  const bool regular = phases_regular(s.phases);
  w.key("CTYPE2", std::string("PHASE"), "orbital phase, 0 = inferior conj. of secondary");
  w.key("CRPIX2", 1.0, "");
  w.key("CRVAL2", s.phases.empty() ? 0.0 : s.phases.front(), "first phase");
  w.key("CDELT2",
        s.phases.size() > 1 ? (s.phases.back() - s.phases.front()) / (s.phases.size() - 1) : 1.0,
        "mean phase step; see table PHASES");
  w.flag("PHASEREG", regular, "T: phases evenly spaced, axis-2 WCS exact");
  w.common(meta, "trailed spectra");
  fits_write_img(w.f(), TDOUBLE, 1, static_cast<LONGLONG>(s.flux.size()),
                 const_cast<double*>(s.flux.data()), w.st());
  w.ok("image data");
  w.checksum();

  char* ttype[] = {const_cast<char*>("PHASE")};
  char* tform[] = {const_cast<char*>("1D")};
  char* tunit[] = {const_cast<char*>("")};
  fits_create_tbl(w.f(), BINARY_TBL, static_cast<LONGLONG>(s.phases.size()), 1, ttype, tform,
                  tunit, "PHASES", w.st());
  w.ok("table PHASES");
  if (!s.phases.empty())
    fits_write_col(w.f(), TDOUBLE, 1, 1, 1, static_cast<LONGLONG>(s.phases.size()),
                   const_cast<double*>(s.phases.data()), w.st());
  w.ok("column PHASE");
  w.comment("Orbital phase of each row of the primary image (row k = spectrum k).");
  w.checksum();
  w.finish();
}

void write_line_profiles_fits(const std::string& path, const TrailedSpectra& s,
                              const FitsMetadata& meta) {
  FitsWriter w(path);
  write_empty_primary(w, meta, "line profiles");
  const std::size_t np = s.phases.size();
  std::vector<std::string> names{"VELOCITY"}, forms{"1D"}, units{"km/s"};
  for (std::size_t k = 0; k < np; ++k) {
    char b[32];
    std::snprintf(b, sizeof b, "FLUX_%zu", k + 1);
    names.push_back(b);
    forms.push_back("1D");
    units.push_back("s/km");
  }
  std::vector<char*> tt, tf, tu;
  for (std::size_t c = 0; c < names.size(); ++c) {
    tt.push_back(names[c].data());
    tf.push_back(forms[c].data());
    tu.push_back(units[c].data());
  }
  fits_create_tbl(w.f(), BINARY_TBL, s.velocity.n, static_cast<int>(names.size()), tt.data(),
                  tf.data(), tu.data(), "PROFILES", w.st());
  w.ok("table PROFILES");
  std::vector<double> v(s.velocity.n);
  for (int j = 0; j < s.velocity.n; ++j) v[j] = s.velocity.centre(j);
  fits_write_col(w.f(), TDOUBLE, 1, 1, 1, s.velocity.n, v.data(), w.st());
  w.ok("column VELOCITY");
  for (std::size_t k = 0; k < np; ++k) {
    fits_write_col(w.f(), TDOUBLE, static_cast<int>(k + 2), 1, 1, s.velocity.n,
                   const_cast<double*>(&s.flux[k * s.velocity.n]), w.st());
    w.ok("flux column");
    char key[32];
    std::snprintf(key, sizeof key, "PHASE%zu", k + 1);
    if (k < 999) w.key(key, s.phases[k], "orbital phase of column FLUX_k");
  }
  w.key("GAMMA", s.gamma_kms, "[km/s] systemic velocity");
  w.comment("Optically thin line: sum of one Gaussian per SPH particle (Lanzafame 2003).");
  w.checksum();
  w.finish();
}

void write_doppler_map_fits(const std::string& path, const DopplerMap& map,
                            const FitsMetadata& meta, const std::string& method,
                            const std::string& note) {
  FitsWriter w(path);
  long naxes[2] = {map.grid.n, map.grid.n};
  fits_create_img(w.f(), DOUBLE_IMG, 2, naxes, w.st());
  w.ok("image");
  w.key("BUNIT", std::string("s2/km2"), "fraction of line flux per (km/s)^2");
  w.key("WCSAXES", 2L, "number of WCS axes");
  const char* axis_ctype[2] = {"VX", "VY"};
  const char* crval[2] = {"CRVAL1", "CRVAL2"};
  const char* cdelt[2] = {"CDELT1", "CDELT2"};
  const char* crpix[2] = {"CRPIX1", "CRPIX2"};
  const char* ctype[2] = {"CTYPE1", "CTYPE2"};
  const char* cunit[2] = {"CUNIT1", "CUNIT2"};
  for (int a = 0; a < 2; ++a) {
    w.key(ctype[a], std::string(axis_ctype[a]),
          a == 0 ? "Doppler Vx = v_in,x sin i" : "Doppler Vy = v_in,y sin i");
    w.key(cunit[a], std::string("km/s"), "");
    w.key(crpix[a], 1.0, "");
    w.key(crval[a], map.grid.centre(0), "[km/s] centre of the first pixel");
    w.key(cdelt[a], map.grid.pixel_kms(), "[km/s] pixel size");
  }
  w.key("METHOD", method, "model: particles binned; fbp: filtered back-proj.");
  w.common(meta, "Doppler map");
  if (!note.empty()) w.comment(note);
  w.comment("Primary at (0, -K1), secondary at (0, +K2) (Marsh & Horne 1988).");
  fits_write_img(w.f(), TDOUBLE, 1, static_cast<LONGLONG>(map.image.size()),
                 const_cast<double*>(map.image.data()), w.st());
  w.ok("image data");
  w.checksum();
  w.finish();
}

void write_overlays_fits(const std::string& path, const std::vector<OverlayCurve>& curves,
                         const FitsMetadata& meta) {
  FitsWriter w(path);
  write_empty_primary(w, meta, "tomogram overlays");
  std::vector<std::string> name;
  std::vector<double> vx, vy, x, y;
  for (const auto& c : curves)
    for (std::size_t i = 0; i < c.vx.size(); ++i) {
      name.push_back(c.name);
      vx.push_back(c.vx[i]);
      vy.push_back(c.vy[i]);
      x.push_back(c.x[i]);
      y.push_back(c.y[i]);
    }
  char* tt[] = {const_cast<char*>("CURVE"), const_cast<char*>("VX"), const_cast<char*>("VY"),
                const_cast<char*>("X"), const_cast<char*>("Y")};
  char* tf[] = {const_cast<char*>("24A"), const_cast<char*>("1D"), const_cast<char*>("1D"),
                const_cast<char*>("1D"), const_cast<char*>("1D")};
  char* tu[] = {const_cast<char*>(""), const_cast<char*>("km/s"), const_cast<char*>("km/s"),
                const_cast<char*>(""), const_cast<char*>("")};
  const auto rows = static_cast<LONGLONG>(vx.size());
  fits_create_tbl(w.f(), BINARY_TBL, rows, 5, tt, tf, tu, "OVERLAYS", w.st());
  w.ok("table OVERLAYS");
  std::vector<char*> names;
  for (auto& s : name) names.push_back(s.data());
  if (rows > 0) {
    fits_write_col(w.f(), TSTRING, 1, 1, 1, rows, names.data(), w.st());
    fits_write_col(w.f(), TDOUBLE, 2, 1, 1, rows, vx.data(), w.st());
    fits_write_col(w.f(), TDOUBLE, 3, 1, 1, rows, vy.data(), w.st());
    fits_write_col(w.f(), TDOUBLE, 4, 1, 1, rows, x.data(), w.st());
    fits_write_col(w.f(), TDOUBLE, 5, 1, 1, rows, y.data(), w.st());
  }
  w.ok("overlay columns");
  w.comment("X, Y: position in the co-rotating frame (d12, origin at the primary).");
  w.checksum();
  w.finish();
}

void write_line_profiles_csv(const std::string& path, const TrailedSpectra& s) {
  std::string t = csv_run_comment() + "velocity_kms";
  char b[40];
  for (double p : s.phases) {
    std::snprintf(b, sizeof b, ",phase_%.6g", p);
    t += b;
  }
  t += "\n";
  for (int j = 0; j < s.velocity.n; ++j) {
    std::snprintf(b, sizeof b, "%.9g", s.velocity.centre(j));
    t += b;
    for (std::size_t k = 0; k < s.phases.size(); ++k) {
      std::snprintf(b, sizeof b, ",%.9g", s.at(k, j));
      t += b;
    }
    t += "\n";
  }
  write_file_atomically(path, t);
}

void write_overlays_csv(const std::string& path, const std::vector<OverlayCurve>& curves) {
  std::string t = csv_run_comment() + "curve,vx_kms,vy_kms,x,y\n";
  for (const auto& c : curves)
    for (std::size_t i = 0; i < c.vx.size(); ++i) {
      char b[160];
      std::snprintf(b, sizeof b, ",%.9g,%.9g,%.9g,%.9g\n", c.vx[i], c.vy[i], c.x[i], c.y[i]);
      t += c.name + b;
    }
  write_file_atomically(path, t);
}

TrailedSpectra read_trailed_spectra_fits(const std::string& path, FitsMetadata* meta) {
  FitsReader r(path);
  // The first HDU holding a non-empty image: the 2-D velocity x phase one.
  int unreadable = 0;
  int hdu = 0;
  for (const auto& [h, naxis] : r.file.image_hdus(&unreadable)) {
    if (naxis != 2)
      r.fail("HDU " + std::to_string(h), "image has " + std::to_string(naxis) +
                                              " axes, expected 2 (velocity x phase)");
    hdu = h;
    break;
  }
  if (!hdu && unreadable)
    r.fail("HDU " + std::to_string(unreadable), "cannot be read (truncated or corrupt file?)");
  if (!hdu) r.fail("file", "no 2-D image (velocity x phase) in any HDU");
  r.file.move_to(hdu);
  const std::string where = "HDU " + std::to_string(hdu);
  long naxes[2] = {0, 0};
  fits_get_img_size(r.f, 2, naxes, &r.status);
  if (naxes[0] < 2 || naxes[1] < 1) r.fail(where, "image must have >= 2 velocity bins and >= 1 phase");

  const std::string ct1 = upper_trim(r.str("CTYPE1"));
  if (ct1.rfind("VELO", 0) != 0 && ct1.rfind("VRAD", 0) != 0 && ct1.rfind("VOPT", 0) != 0)
    r.fail(where + " keyword CTYPE1", "is '" + ct1 + "', expected 'VELO' (radial velocity on axis 1)");
  const std::string cu1 = r.str("CUNIT1");
  double to_kms = 1.0;
  if (!cu1.empty()) {
    const std::string u = upper_trim(cu1);
    if (u == "M/S") to_kms = 1e-3;
    else if (u != "KM/S") r.fail(where + " keyword CUNIT1", "is '" + cu1 + "', expected 'km/s' or 'm/s'");
  }
  TrailedSpectra s;
  const double crpix1 = r.num("CRPIX1", where, false, 1.0);
  const double crval1 = r.num("CRVAL1", where, true, 0) * to_kms;
  const double cdelt1 = r.num("CDELT1", where, true, 0) * to_kms;
  if (!(cdelt1 > 0)) r.fail(where + " keyword CDELT1", "must be > 0 (increasing velocity)");
  s.velocity.n = static_cast<int>(naxes[0]);
  s.velocity.dv_kms = cdelt1;
  s.velocity.v_first_kms = crval1 + (1.0 - crpix1) * cdelt1;
  s.gamma_kms = r.num("GAMMA", where, false, 0.0);
  if (meta) {
    meta->gamma_kms = s.gamma_kms;
    meta->inclination_deg = r.num("INCLIN", where, false, meta->inclination_deg);
    meta->q = r.num("MASSRAT", where, false, meta->q);
    meta->k1_kms = r.num("K1", where, false, 0);
    meta->k2_kms = r.num("K2", where, false, 0);
    meta->scene = r.str("SCENE");
    meta->snapshot = r.str("SNAPSHOT");
  }
  const std::size_t nv = naxes[0], np = naxes[1];
  s.flux.resize(nv * np);
  int anynul = 0;
  double nulval = 0;
  fits_read_img(r.f, TDOUBLE, 1, static_cast<LONGLONG>(nv * np), &nulval, s.flux.data(), &anynul,
                &r.status);
  if (r.status) r.fail(where, "image data cannot be read (truncated or corrupt file?)");
  for (double v : s.flux)
    if (!std::isfinite(v)) r.fail(where, "image contains NaN or Inf");
  const std::string ct2 = upper_trim(r.str("CTYPE2"));

  // Phases: the PHASES table when present, else the axis-2 WCS.
  int s2 = 0;
  if (r.file.move_to_table("PHASES")) {
    int col = 0;
    long rows = 0;
    fits_get_colnum(r.f, CASEINSEN, const_cast<char*>("PHASE"), &col, &s2);
    if (s2) r.fail("HDU PHASES", "no column PHASE");
    fits_get_num_rows(r.f, &rows, &s2);
    if (s2 || static_cast<std::size_t>(rows) != np)
      r.fail("HDU PHASES", "has " + std::to_string(rows) + " rows, expected " +
                               std::to_string(np) + " (NAXIS2 of the image)");
    s.phases.resize(np);
    fits_read_col(r.f, TDOUBLE, col, 1, 1, rows, &nulval, s.phases.data(), &anynul, &s2);
    if (s2) r.fail("HDU PHASES", "column PHASE cannot be read (truncated or corrupt file?)");
    for (double p : s.phases)
      if (!std::isfinite(p)) r.fail("HDU PHASES", "column PHASE contains NaN or Inf");
  } else {
    if (ct2 != "PHASE")
      r.fail(where + " keyword CTYPE2", "is '" + ct2 + "', expected 'PHASE' (and no PHASES table)");
    const double crpix2 = r.num("CRPIX2", where, false, 1.0);
    const double crval2 = r.num("CRVAL2", where, true, 0);
    const double cdelt2 = r.num("CDELT2", where, true, 0);
    for (std::size_t k = 0; k < np; ++k) s.phases.push_back(crval2 + (k + 1.0 - crpix2) * cdelt2);
  }
  return s;
}

DopplerMap read_doppler_map_fits(const std::string& path) {
  FitsReader r(path);
  int naxis = 0;
  fits_get_img_dim(r.f, &naxis, &r.status);
  long naxes[2] = {0, 0};
  if (naxis == 2) fits_get_img_size(r.f, 2, naxes, &r.status);
  if (r.status || naxis != 2 || naxes[0] != naxes[1] || naxes[0] < 1)
    r.fail("HDU 1", "expected a square 2-D image (Vx x Vy)");
  const double crval = r.num("CRVAL1", "HDU 1", true, 0), cdelt = r.num("CDELT1", "HDU 1", true, 0);
  const double crpix = r.num("CRPIX1", "HDU 1", false, 1.0);
  MapGrid g{static_cast<int>(naxes[0]), 0};
  const double first = crval + (1.0 - crpix) * cdelt;
  g.v_max_kms = -(first - 0.5 * cdelt);
  DopplerMap m(g);
  int anynul = 0;
  double nulval = 0;
  fits_read_img(r.f, TDOUBLE, 1, static_cast<LONGLONG>(m.image.size()), &nulval, m.image.data(),
                &anynul, &r.status);
  if (r.status) r.fail("HDU 1", "image data cannot be read (truncated or corrupt file?)");
  return m;
}

}  // namespace sphdisc::observe
