// The FITS products and their CSV twins, written (fits_io.hpp has the
// layouts); fits_read.cpp reads them back.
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

}  // namespace sphdisc::observe
