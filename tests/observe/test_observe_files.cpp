// The `observe` and `tomogram` commands end to end: every FITS file passes
// fitsverify with no warnings and opens in astropy with its WCS parsed, every
// CSV parses, and malformed inputs give one clear error each and no output.
#include <fitsio.h>
#include <gtest/gtest.h>

#include "common/csv.hpp"
#include "common/fits_check.hpp"
#include "common/process.hpp"
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "observe_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {
fs::path work_dir() { return ::test::scratch_path("work"); }

using ::test::Result;
using ::test::slurp;
Result run(const std::string& args) { return ::test::run_sphdisc(args); }
Result shell(const std::string& cmd) { return ::test::shell(cmd, ::test::Streams::kMerged); }
int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
using ::test::read_csv;
double number(const std::string& s) {
  std::size_t used = 0;
  const double v = std::stod(s, &used);
  EXPECT_EQ(used, s.size()) << s;
  return v;
}

const std::vector<std::string> kFits = {"line_profiles.fits", "trailed_spectra.fits",
                                        "doppler_map.fits", "doppler_map_fbp.fits", "overlays.fits"};

class ObserveFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(work_dir());
    fs::create_directories(work_dir());
    const auto s = obstest::constructed_disc(1.0, 20000, 1e4);
    obstest::write_snapshot_h5((work_dir() / "disc.h5").string(), s);
    obstest::write_snapshot_h5((work_dir() / "no_velocities.h5").string(), s, "Velocities");
    observe_run = new Result(run(
        "observe " + (work_dir() / "disc.h5").string() + " --out " + (work_dir() / "out").string() +
        " --inclination 70 --gamma 20 --n-phases 24 --bins 128 --v-max 1500 --phases 0.5,0.25,0.75"));
  }
  static void TearDownTestSuite() {
    delete observe_run;
    fs::remove_all(work_dir());
  }
  static Result* observe_run;
  fs::path out() const { return work_dir() / "out"; }
};
Result* ObserveFiles::observe_run = nullptr;

// No file in dir but those listed (and no temporary leftovers).
// The products in dir: every entry but the run's record and lock (output_claim.hpp).
void expect_only(const fs::path& dir, const std::set<std::string>& names) {
  std::set<std::string> found;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename() != "run.json" && e.path().filename() != ".sphdisc.lock")
        found.insert(e.path().filename().string());
  EXPECT_EQ(found, names);
}
}  // namespace

TEST_F(ObserveFiles, ObserveWritesEveryProduct) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  expect_only(out(), {"line_profiles.fits", "line_profiles.csv", "line_profiles.png",
                      "trailed_spectra.fits", "trailed_spectra.png", "doppler_map.fits",
                      "doppler_map.png", "doppler_map_fbp.fits", "doppler_map_fbp.png",
                      "overlays.fits", "overlays.csv", "disc.png", "column_density.png"});
}

TEST_F(ObserveFiles, EveryFitsPassesFitsverify) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  ASSERT_EQ(run("tomogram " + (out() / "trailed_spectra.fits").string() + " --method fbp --out " +
                (work_dir() / "tomogram.fits").string()).rc, 0);
  std::vector<fs::path> files{work_dir() / "tomogram.fits"};
  for (const auto& f : kFits) files.push_back(out() / f);
  for (const auto& f : files) ::test::expect_fitsverify_clean(f.string());
}

TEST_F(ObserveFiles, EveryFitsOpensInAstropyWithWcs) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  std::string cmd = std::string("/usr/bin/python3 ") + SPHDISC_SOURCE_DIR +
                    "/tests/observe/check_fits_astropy.py";
  for (const auto& f : kFits) cmd += " " + (out() / f).string();
  const Result r = shell(cmd);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(lines(r.out), static_cast<int>(kFits.size())) << r.out;
}

TEST_F(ObserveFiles, CsvFilesParse) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  const auto lp = read_csv(out() / "line_profiles.csv");
  ASSERT_EQ(lp.size(), 129u);  // header + 128 bins
  EXPECT_EQ(lp[0], (std::vector<std::string>{"velocity_kms", "phase_0.5", "phase_0.25", "phase_0.75"}));
  std::vector<double> area(3, 0.0);
  for (std::size_t r = 1; r < lp.size(); ++r) {
    ASSERT_EQ(lp[r].size(), 4u);
    number(lp[r][0]);
    for (int k = 0; k < 3; ++k) area[k] += number(lp[r][k + 1]) * (3000.0 / 128);
  }
  // The 1500 km/s axis holds all but the fastest inner-disc gas (v_K(0.05) sin i
  // ~ 1530 km/s): most of the line flux, not all.
  for (double a : area) EXPECT_GT(a, 0.9);
  const auto ov = read_csv(out() / "overlays.csv");
  ASSERT_GT(ov.size(), 10u);
  EXPECT_EQ(ov[0], (std::vector<std::string>{"curve", "vx_kms", "vy_kms", "x", "y"}));
  std::set<std::string> curves;
  for (std::size_t r = 1; r < ov.size(); ++r) {
    ASSERT_EQ(ov[r].size(), 5u);
    curves.insert(ov[r][0]);
    for (int c = 1; c < 5; ++c) EXPECT_TRUE(std::isfinite(number(ov[r][c])));
  }
  EXPECT_EQ(curves, (std::set<std::string>{"roche_lobe_secondary", "stream_ballistic",
                                           "stream_keplerian", "primary", "secondary"}));
}

TEST_F(ObserveFiles, TrailedSpectraRoundTripThroughFits) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  observe::FitsMetadata meta;
  const auto s = observe::read_trailed_spectra_fits((out() / "trailed_spectra.fits").string(), &meta);
  EXPECT_EQ(s.velocity.n, 128);
  ASSERT_EQ(s.phases.size(), 24u);
  EXPECT_NEAR(s.phases[6], 0.25, 1e-15);
  EXPECT_NEAR(s.gamma_kms, 20.0, 1e-12);
  EXPECT_NEAR(meta.inclination_deg, 70.0, 1e-12);
  // K1 = x_cm v0 sin i for q = 1 (v0 = 515.2 km/s for 2 Msun at 1e11 cm);
  // the header's 15 significant digits.
  const double v0 = obstest::empty_snapshot(1.0).velocity_unit_kms();
  EXPECT_NEAR(meta.k1_kms, 0.5 * v0 * std::sin(70 * M_PI / 180), 1e-9);
  EXPECT_NEAR(meta.k2_kms, meta.k1_kms, 1e-9);
  EXPECT_NEAR(s.velocity.centre(0), -1500 + 1500.0 / 128, 1e-9);
}

TEST_F(ObserveFiles, OnlyRequestedProductsAreMade) {
  const fs::path dir = work_dir() / "only_map";
  const Result r = run("observe " + (work_dir() / "disc.h5").string() + " --out " + dir.string() +
                    " --products doppler_map --bins 64");
  ASSERT_EQ(r.rc, 0) << r.err;
  expect_only(dir, {"doppler_map.fits"});
}

// Malformed inputs: exit code 2 (bad input), one line on stderr naming the
// file, and no output file.
TEST_F(ObserveFiles, HdfWithoutVelocitiesIsOneErrorAndNoOutput) {
  const fs::path dir = work_dir() / "bad_h5";
  const Result r = run("observe " + (work_dir() / "no_velocities.h5").string() + " --out " + dir.string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("/PartType0/Velocities"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir));
}

TEST_F(ObserveFiles, TruncatedFitsIsOneErrorAndNoOutput) {
  ASSERT_EQ(observe_run->rc, 0) << observe_run->err;
  const fs::path bad = work_dir() / "truncated.fits", dir = work_dir() / "trunc_out";
  fs::create_directories(dir);
  {
    const std::string all = slurp(out() / "trailed_spectra.fits");
    std::ofstream f(bad, std::ios::binary);
    f.write(all.data(), 2880 * 3);  // header and part of the image
  }
  const Result r = run("tomogram " + bad.string() + " --out " + (dir / "map.fits").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("truncated.fits"), std::string::npos) << r.err;
  expect_only(dir, {});
}

namespace {
// A FITS image with the given axes and CTYPE1 (written with cfitsio).
void write_image(const fs::path& p, std::vector<long> axes, const char* ctype1) {
  fitsfile* f = nullptr;
  int st = 0;
  fs::remove(p);
  fits_create_diskfile(&f, p.c_str(), &st);
  fits_create_img(f, DOUBLE_IMG, static_cast<int>(axes.size()), axes.data(), &st);
  fits_write_key_str(f, "CTYPE1", ctype1, "", &st);
  double v = 1;
  fits_write_key(f, TDOUBLE, "CRVAL1", &v, "", &st);
  fits_write_key(f, TDOUBLE, "CDELT1", &v, "", &st);
  long n = 1;
  for (long a : axes) n *= a;
  std::vector<double> data(n, 0.0);
  fits_write_img(f, TDOUBLE, 1, n, data.data(), &st);
  fits_close_file(f, &st);
  ASSERT_EQ(st, 0);
}
}  // namespace

TEST_F(ObserveFiles, WrongAxesAreOneErrorAndNoOutput) {
  const fs::path dir = work_dir() / "axes_out";
  fs::create_directories(dir);
  write_image(work_dir() / "cube.fits", {16, 8, 2}, "VELO");
  write_image(work_dir() / "sky.fits", {16, 8}, "RA---TAN");
  for (const char* name : {"cube.fits", "sky.fits"}) {
    const Result r = run(std::string("tomogram ") + (work_dir() / name).string() + " --out " +
                      (dir / "map.fits").string());
    EXPECT_EQ(r.rc, 2) << name;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
  }
  // The messages themselves, from the reader (the command may route files
  // that are not velocity FITS to the observed-data reader).
  auto message = [](const fs::path& p) {
    try {
      observe::read_trailed_spectra_fits(p.string());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(work_dir() / "cube.fits").find("HDU 1: image has 3 axes, expected 2"),
            std::string::npos) << message(work_dir() / "cube.fits");
  EXPECT_NE(message(work_dir() / "sky.fits").find("HDU 1 keyword CTYPE1: is 'RA---TAN'"),
            std::string::npos) << message(work_dir() / "sky.fits");
  expect_only(dir, {});
}

TEST_F(ObserveFiles, BadOptionsAreOneError) {
  const Result r = run("observe " + (work_dir() / "disc.h5").string() + " --out " +
                    (work_dir() / "never").string() + " --inclination 120");
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("inclination"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(work_dir() / "never"));
}

TEST_F(ObserveFiles, UnwritableOutputIsAnIoError) {
  // /proc refuses new directories even to root: exit code 3 (docs: IoError).
  const Result r = run("observe " + (work_dir() / "disc.h5").string() +
                       " --out /proc/sphdisc_observe_nope --bins 16");
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  const Result t = run("tomogram " + (out() / "trailed_spectra.fits").string() +
                       " --out /proc/sphdisc_nope.fits");
  EXPECT_EQ(t.rc, 3) << t.err;
  EXPECT_EQ(lines(t.err), 1) << t.err;
}
