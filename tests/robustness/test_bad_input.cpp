// Bad input, everywhere (docs/exit-codes.md).
//
// Each row runs the real sphdisc binary on one wrong input and checks:
//   - the exit code (2 for bad input, as documented),
//   - stderr is exactly one line, "sphdisc: error: ..." naming the file and
//     the key / HDU / line (the row's `expect` substrings),
//   - no output was left behind: the --out path does not exist afterwards and
//     the case directory holds no temporary file.
#include <fitsio.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/process.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSphdisc = SPHDISC_BINARY;
const std::string kScene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

fs::path root() { return test::scratch_root(); }

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// The scene the scene rows break, one line at a time (fixed here, so that
// edits to the shipped scenes cannot move the anchors the rows replace).
std::string default_scene_text() {
  return R"([binary]
m1_msun = 1.0
m2_msun = 1.0
separation_cm = 1e11

[gas]
gamma = 1.01

[injection]
velocity_kms = 130.0
temperature_K = 1e4
injectors = 7
aperture_deg = 57.0
distance_h = 2.0

[sph]
kernel = "m4"
h = 0.01
alpha = 1.0

[boundaries]
accretion_radius_h = 2.0
outer_radius = 0.6

[time]
end = 8.0
snapshot_interval = 2.0
diagnostics_interval = 0.1

[physics]
frame = "binary"
)";
}

// A valid snapshot, made once by the real binary.
fs::path good_snapshot() {
  static const fs::path snap = [] {
    const fs::path dir = root() / "good_run";
    const auto r = test::run({kSphdisc, "simulate", kScene, "--out", dir.string(), "--quiet",
                                       "--set", "time.end=1.5", "--checkpoint-wall", "0"},
                                      (root() / "good_run").string());
    EXPECT_EQ(r.rc, 0) << r.err;
    return dir / "snapshot_000.h5";
  }();
  return snap;
}

// A copy of the good snapshot with one change made through HDF5.
fs::path snapshot_with(const fs::path& dir, const std::function<void(hid_t)>& change) {
  const fs::path p = dir / "snap.h5";
  fs::copy_file(good_snapshot(), p, fs::copy_options::overwrite_existing);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  change(f);
  H5Fclose(f);
  return p;
}

void set_first_value(hid_t f, const char* dataset, double v) {
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<double> all(dims[0] * (rank == 2 ? dims[1] : 1));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data());
  all[0] = v;
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data());
  H5Sclose(space);
  H5Dclose(d);
}

// Trailed spectra as an observed FITS file: image nx x nphase on a linear
// axis (ctype1, crval1, cdelt1), phases in a PHASES table.
struct FitsSpec {
  std::string ctype1 = "VELO", cunit1 = "km/s";
  double crval1 = -1000, cdelt1 = 20;
  long nx = 101;
  std::vector<double> phases = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
  double restwav = 0;       // > 0: RESTWAV keyword (Angstrom)
  bool nan_pixel = false;
  bool image = true;        // false: a primary HDU with no data at all
  bool phases_table = true;
};

fs::path write_fits(const fs::path& p, const FitsSpec& s) {
  fs::remove(p);
  fitsfile* f = nullptr;
  int st = 0;
  fits_create_file(&f, p.c_str(), &st);
  if (!s.image) {
    fits_create_img(f, BYTE_IMG, 0, nullptr, &st);
  } else {
    long naxes[2] = {s.nx, static_cast<long>(s.phases.size())};
    fits_create_img(f, DOUBLE_IMG, 2, naxes, &st);
    fits_write_key_str(f, "CTYPE1", s.ctype1.c_str(), "", &st);
    fits_write_key_str(f, "CUNIT1", s.cunit1.c_str(), "", &st);
    double one = 1;
    fits_write_key(f, TDOUBLE, "CRPIX1", &one, "", &st);
    double v = s.crval1, d = s.cdelt1;
    fits_write_key(f, TDOUBLE, "CRVAL1", &v, "", &st);
    fits_write_key(f, TDOUBLE, "CDELT1", &d, "", &st);
    fits_write_key_str(f, "CTYPE2", "PHASE", "", &st);
    if (s.restwav > 0) {
      double r = s.restwav;
      fits_write_key(f, TDOUBLE, "RESTWAV", &r, "", &st);
    }
    std::vector<double> flux(s.nx * s.phases.size());
    for (std::size_t k = 0; k < flux.size(); ++k) {
      const double x = static_cast<double>(k % s.nx) - s.nx / 2.0;
      flux[k] = 1.0 + std::exp(-x * x / 50.0);
    }
    if (s.nan_pixel) flux[s.nx + 3] = std::nan("");
    fits_write_img(f, TDOUBLE, 1, flux.size(), flux.data(), &st);
    if (s.phases_table) {
      char* ttype[] = {const_cast<char*>("PHASE")};
      char* tform[] = {const_cast<char*>("1D")};
      char* tunit[] = {const_cast<char*>("")};
      fits_create_tbl(f, BINARY_TBL, 0, 1, ttype, tform, tunit, "PHASES", &st);
      fits_write_col(f, TDOUBLE, 1, 1, 1, s.phases.size(), const_cast<double*>(s.phases.data()), &st);
    }
  }
  fits_close_file(f, &st);
  EXPECT_EQ(st, 0) << "cfitsio status writing " << p;
  return p;
}

// ASCII observed set: spectra "wavelength flux" around H-alpha, plus a list.
fs::path write_ascii_set(const fs::path& dir, const std::vector<std::string>& list_lines,
                         double lambda_lo = 6500, double lambda_hi = 6630, bool nan_flux = false) {
  for (int k = 1; k <= 6; ++k) {
    std::ofstream s(dir / ("s" + std::to_string(k) + ".txt"));
    for (double l = lambda_lo; l <= lambda_hi; l += 0.5) {
      const double x = (l - 6562.8) / 3.0;
      s << l << ' ' << ((nan_flux && k == 2 && l > 6560) ? std::string("nan") : std::to_string(1.0 + std::exp(-x * x))) << '\n';
    }
  }
  std::ofstream list(dir / "list.txt");
  for (const auto& l : list_lines) list << l << '\n';
  return dir / "list.txt";
}

const std::vector<std::string> kGoodList = {"s1.txt 0.10", "s2.txt 0.25", "s3.txt 0.40",
                                            "s4.txt 0.55", "s5.txt 0.70", "s6.txt 0.85"};

struct Case {
  std::string name;
  // Builds the inputs in `dir` and returns the arguments after "sphdisc";
  // `out` is the output path that must not exist afterwards.
  std::function<std::vector<std::string>(const fs::path& dir, const fs::path& out)> make;
  std::vector<std::string> expect;  // substrings of the one stderr line ("{dir}" is replaced)
  int rc = 2;
};

std::vector<std::string> simulate_scene_text(const fs::path& dir, const fs::path& out, const std::string& text,
                                             std::vector<std::string> extra = {}) {
  write(dir / "scene.toml", text);
  std::vector<std::string> a = {"simulate", (dir / "scene.toml").string(), "--out", out.string(), "--quiet"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::string replace_line(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

std::vector<std::string> observe(const fs::path& snap, const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"observe", snap.string(), "--out", out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::vector<std::string> tomogram(const fs::path& in, const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"tomogram", in.string(), "--out", out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::vector<Case> cases() {
  const std::string S = default_scene_text();
  return {
      // ---- scene files (simulate) ----
      {"scene_missing", [](auto& d, auto& o) { return std::vector<std::string>{"simulate", (d / "nope.toml").string(), "--out", o.string()}; },
       {"nope.toml", "cannot open"}},
      {"scene_zero_length", [](auto& d, auto& o) { return simulate_scene_text(d, o, ""); },
       {"scene.toml", "empty"}},
      {"scene_is_a_directory", [](auto& d, auto& o) { return std::vector<std::string>{"simulate", d.string(), "--out", o.string()}; },
       {"{dir}", "not a regular file"}},
      {"scene_truncated", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S.substr(0, S.find("kernel = \"m4\"") + 11)); },
       {"scene.toml:", "TOML syntax error"}},
      {"scene_binary_garbage", [](auto& d, auto& o) { return simulate_scene_text(d, o, std::string("\x89PNG\r\n\x1a\n\0\0\xff", 11)); },
       {"scene.toml", "TOML syntax error"}},
      {"scene_wrong_type", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "\nh = 0.01", "\nh = \"small\"")); },
       {"scene.toml", "[sph] h", "expected a number"}},
      {"scene_nan_value", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "\nh = 0.01", "\nh = nan")); },
       {"scene.toml", "[sph] h", "got nan"}},
      {"scene_inf_value", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "end = 8.0", "end = inf")); },
       {"scene.toml", "[time] end"}},
      {"scene_negative_temperature", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "temperature_K = 1e4", "temperature_K = -5")); },
       {"scene.toml", "[injection] temperature_K"}},
      {"scene_zero_temperature", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S + "\n", {"--set", "gas.initial_temperature_K=0"}); },
       {"scene.toml", "[gas] initial_temperature_K"}},
      {"scene_zero_mass", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "m1_msun = 1.0", "m1_msun = 0")); },
       {"scene.toml", "[binary] m1_msun"}},
      {"scene_negative_mass", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "m2_msun = 1.0", "m2_msun = -1.0")); },
       {"scene.toml", "[binary] m2_msun"}},
      {"scene_negative_particle_mass", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--set", "sph.particle_mass=-1"}); },
       {"scene.toml", "[sph] particle_mass"}},
      {"scene_unknown_key", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "\nh = 0.01", "\nh = 0.01\nhh = 2")); },
       {"scene.toml", "[sph] hh", "unknown key"}},
      {"scene_unknown_section", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S + "\n[turbulence]\nmach = 3\n"); },
       {"scene.toml", "[turbulence]", "unknown section"}},
      {"scene_duplicate_key", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "\nh = 0.01", "\nh = 0.01\nh = 0.02")); },
       {"scene.toml:", "TOML syntax error"}},
      {"scene_negative_snapshot_time", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "snapshot_interval = 2.0", "snapshots = [1.0, -2.0]")); },
       {"scene.toml", "[time] snapshots"}},
      {"scene_integer_out_of_range", [S](auto& d, auto& o) { return simulate_scene_text(d, o, replace_line(S, "injectors = 7", "injectors = 0")); },
       {"scene.toml", "[injection] injectors"}},
      // ---- command line ----
      {"set_without_equals", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--set", "sph.h"}); },
       {"--set sph.h", "expected section.key=value"}},
      {"set_bad_value", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--set", "sph.h=abc"}); },
       {"scene.toml", "[sph] h", "expected a number"}},
      {"set_unknown_key", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--set", "time.ends=3"}); },
       {"scene.toml", "[time] ends", "unknown key"}},
      {"set_nan", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--set", "time.max_dt=nan"}); },
       {"scene.toml", "[time] max_dt"}},
      {"unknown_option", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--bogus"}); },
       {"--bogus"}},
      {"unknown_subcommand", [](auto&, auto& o) { return std::vector<std::string>{"simulat", o.string()}; },
       {"simulat"}},
      {"option_wrong_type", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--checkpoint-wall", "soon"}); },
       {"--checkpoint-wall"}},
      {"option_negative", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--checkpoint-every", "-1"}); },
       {"--checkpoint-every"}},
      {"scene_and_resume", [S](auto& d, auto& o) { return simulate_scene_text(d, o, S, {"--resume", d.string()}); },
       {"--resume"}},
      // ---- snapshots (observe) ----
      {"snapshot_missing", [](auto& d, auto& o) { return observe(d / "none.h5", o); },
       {"none.h5", "does not exist"}},
      {"snapshot_zero_length", [](auto& d, auto& o) { write(d / "empty.h5", ""); return observe(d / "empty.h5", o); },
       {"empty.h5", "not an HDF5 file"}},
      {"snapshot_is_text", [](auto& d, auto& o) { write(d / "text.h5", "time,particles\n0,1\n"); return observe(d / "text.h5", o); },
       {"text.h5", "not an HDF5 file"}},
      {"snapshot_truncated", [](auto& d, auto& o) {
         const fs::path p = d / "cut.h5";
         fs::copy_file(good_snapshot(), p);
         fs::resize_file(p, fs::file_size(p) * 2 / 3);
         return observe(p, o); },
       {"cut.h5"}},
      {"snapshot_nan_coordinate", [](auto& d, auto& o) {
         return observe(snapshot_with(d, [](hid_t f) { set_first_value(f, "/PartType0/Coordinates", std::nan("")); }), o); },
       {"snap.h5", "/PartType0/Coordinates", "NaN"}},
      {"snapshot_negative_mass", [](auto& d, auto& o) {
         return observe(snapshot_with(d, [](hid_t f) { set_first_value(f, "/PartType0/Masses", -1.0); }), o); },
       {"snap.h5", "/PartType0/Masses", "> 0"}},
      {"snapshot_zero_temperature", [](auto& d, auto& o) {
         return observe(snapshot_with(d, [](hid_t f) { set_first_value(f, "/PartType0/InternalEnergy", 0.0); }), o); },
       {"snap.h5", "/PartType0/InternalEnergy", "> 0"}},
      {"snapshot_missing_group", [](auto& d, auto& o) {
         return observe(snapshot_with(d, [](hid_t f) { H5Ldelete(f, "/Units", H5P_DEFAULT); }), o); },
       {"snap.h5", "/Units", "missing group"}},
      {"snapshot_attribute_wrong_type", [](auto& d, auto& o) {
         return observe(snapshot_with(d, [](hid_t f) {
           const hid_t g = H5Gopen2(f, "/Header", H5P_DEFAULT);
           H5Adelete(g, "Time");
           const hid_t t = H5Tcopy(H5T_C_S1);
           H5Tset_size(t, 4);
           const hid_t s = H5Screate(H5S_SCALAR);
           const hid_t a = H5Acreate2(g, "Time", t, s, H5P_DEFAULT, H5P_DEFAULT);
           H5Awrite(a, t, "late");
           H5Aclose(a); H5Sclose(s); H5Tclose(t); H5Gclose(g); }), o); },
       {"snap.h5", "/Header attribute Time", "not numeric"}},
      {"observe_bad_option_value", [](auto&, auto& o) { return observe(good_snapshot(), o, {"--inclination", "steep"}); },
       {"--inclination"}},
      {"observe_bad_config", [](auto& d, auto& o) {
         write(d / "obs.toml", "[observe]\ninclination_deg = \"high\"\n");
         return observe(good_snapshot(), o, {"--config", (d / "obs.toml").string()}); },
       {"obs.toml", "inclination_deg"}},
      // ---- FITS (tomogram) ----
      {"fits_zero_length", [](auto& d, auto& o) { write(d / "empty.fits", ""); return tomogram(d / "empty.fits", o); },
       {"empty.fits"}},
      {"fits_is_text", [](auto& d, auto& o) { write(d / "text.fits", "SIMPLE  = T\nthis is not FITS\n"); return tomogram(d / "text.fits", o); },
       {"text.fits"}},
      {"fits_no_data", [](auto& d, auto& o) { FitsSpec s; s.image = false; return tomogram(write_fits(d / "nodata.fits", s), o); },
       {"nodata.fits", "no 2D image HDU"}},
      {"fits_truncated", [](auto& d, auto& o) {
         const fs::path p = write_fits(d / "cut.fits", FitsSpec{});
         fs::resize_file(p, 2880 + 2880 / 2);
         return tomogram(p, o); },
       {"cut.fits"}},
      {"fits_nan_flux", [](auto& d, auto& o) { FitsSpec s; s.nan_pixel = true; return tomogram(write_fits(d / "nan.fits", s), o); },
       {"nan.fits", "HDU 1", "NaN"}},
      {"fits_unsorted_phases", [](auto& d, auto& o) { FitsSpec s; s.phases = {0.1, 0.3, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8}; return tomogram(write_fits(d / "unsorted.fits", s), o, {"--method", "mem"}); },
       {"unsorted.fits", "row 3", "unsorted phases"}},
      {"fits_duplicated_phases", [](auto& d, auto& o) { FitsSpec s; s.phases = {0.1, 0.2, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8}; return tomogram(write_fits(d / "dup.fits", s), o, {"--method", "mem"}); },
       {"dup.fits", "row 3", "duplicated phase"}},
      {"fits_axis_misses_line", [](auto& d, auto& o) {
         FitsSpec s; s.ctype1 = "WAVE"; s.cunit1 = "Angstrom"; s.crval1 = 4000; s.cdelt1 = 1; s.restwav = 6562.8;
         return tomogram(write_fits(d / "blue.fits", s), o); },
       {"blue.fits"}},
      {"fits_bad_axis_unit", [](auto& d, auto& o) { FitsSpec s; s.cunit1 = "furlong/fortnight"; return tomogram(write_fits(d / "unit.fits", s), o); },
       {"unit.fits", "CUNIT1"}},
      {"fits_checksum_mismatch", [](auto& d, auto& o) {
         // A product of our own (CHECKSUM/DATASUM set), one data byte changed.
         const auto r = test::run({kSphdisc, "observe", good_snapshot().string(), "--out", (d / "obs").string(),
                                            "--bins", "32", "--n-phases", "8", "--products", "trailed_spectra"},
                                           (d / "obs").string());
         EXPECT_EQ(r.rc, 0) << r.err;
         const fs::path p = d / "corrupt.fits";
         fs::copy_file(d / "obs" / "trailed_spectra.fits", p);
         std::fstream io(p, std::ios::in | std::ios::out | std::ios::binary);
         io.seekp(2880 * 2 + 100);  // inside the primary image's data (after a 2-block header)
         io.put('\x7f');
         return tomogram(p, o); },
       {"corrupt.fits", "HDU 1", "does not match"}},
      {"fits_no_phases", [](auto& d, auto& o) { FitsSpec s; s.phases_table = false; s.image = true; return tomogram(write_fits(d / "nophase.fits", s), o, {"--method", "mem"}); },
       {"nophase.fits"}},
      // ---- ASCII observed sets (tomogram) ----
      {"ascii_missing_spectrum", [](auto& d, auto& o) {
         auto l = kGoodList; l[2] = "s9.txt 0.40";
         return tomogram(write_ascii_set(d, l), o, {"--rest-wavelength", "6562.8"}); },
       {"list.txt:3", "s9.txt"}},
      {"ascii_bad_phase", [](auto& d, auto& o) {
         auto l = kGoodList; l[1] = "s2.txt quarter";
         return tomogram(write_ascii_set(d, l), o, {"--rest-wavelength", "6562.8"}); },
       {"list.txt:2"}},
      {"ascii_nan_flux", [](auto& d, auto& o) { return tomogram(write_ascii_set(d, kGoodList, 6500, 6630, true), o, {"--rest-wavelength", "6562.8"}); },
       {"s2.txt:", "NaN"}},
      {"ascii_duplicated_phases", [](auto& d, auto& o) {
         auto l = kGoodList; l[3] = "s4.txt 0.40";
         return tomogram(write_ascii_set(d, l), o, {"--rest-wavelength", "6562.8"}); },
       {"list.txt", "phase"}},
      {"ascii_unsorted_phases", [](auto& d, auto& o) {
         auto l = kGoodList; std::swap(l[1], l[4]);
         return tomogram(write_ascii_set(d, l), o, {"--rest-wavelength", "6562.8"}); },
       {"list.txt", "phase"}},
      {"ascii_truncated_spectrum", [](auto& d, auto& o) {
         const auto list = write_ascii_set(d, kGoodList);
         write(d / "s5.txt", "6500.0 1.0\n");
         return tomogram(list, o, {"--rest-wavelength", "6562.8"}); },
       {"s5.txt", "fewer than 2"}},
      {"ascii_zero_length_list", [](auto& d, auto& o) { return tomogram(write_ascii_set(d, {}), o, {"--rest-wavelength", "6562.8"}); },
       {"list.txt", "no spectra"}},
      {"ascii_no_rest_wavelength", [](auto& d, auto& o) { return tomogram(write_ascii_set(d, kGoodList), o); },
       {"list.txt", "rest wavelength"}},
      {"ascii_range_misses_line", [](auto& d, auto& o) { return tomogram(write_ascii_set(d, kGoodList, 4800, 4900), o, {"--rest-wavelength", "6562.8"}); },
       {"s1.txt"}},
      {"ascii_negative_rest_wavelength", [](auto& d, auto& o) { return tomogram(write_ascii_set(d, kGoodList), o, {"--rest-wavelength", "-6562.8"}); },
       {"list.txt", "rest wavelength"}},
  };
}

class BadInput : public ::testing::TestWithParam<Case> {};

TEST_P(BadInput, OneLineDocumentedCodeNoOutput) {
  const Case& c = GetParam();
  const fs::path dir = root() / c.name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "out";
  std::vector<std::string> args = c.make(dir, out);
  args.insert(args.begin(), kSphdisc);
  const auto r = test::run(args, (root() / (c.name + ".log")).string());
  EXPECT_EQ(r.rc, c.rc) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr:\n" << r.err;
  EXPECT_EQ(r.err.rfind("sphdisc: error: ", 0), 0u) << r.err;
  for (std::string e : c.expect) {
    if (e == "{dir}") e = dir.string();
    EXPECT_NE(r.err.find(e), std::string::npos) << "expected '" << e << "' in: " << r.err;
  }
  EXPECT_FALSE(fs::exists(out)) << "output left behind: " << out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

TEST(BadInputTable, HasAtLeastThirtyDistinctCases) {
  const auto c = cases();
  EXPECT_GE(c.size(), 30u);
  std::set<std::string> names;
  for (const auto& x : c) names.insert(x.name);
  EXPECT_EQ(names.size(), c.size());
}

}  // namespace
