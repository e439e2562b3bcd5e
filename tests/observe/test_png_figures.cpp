// Every command that writes PNGs (observe, tomogram, compare, tradeoff --replot)
// writes valid PNGs of the sizes quicklook.hpp states, with a picture in them
// (not one colour, not blank); and the column-density map's kernel and
// deposit against their analytic values.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/png.hpp"
#include "common/process.hpp"
#include "observe_builders.hpp"
#include "sphdisc/observe/quicklook.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {

fs::path work_dir() { return ::test::scratch_path("work"); }

int run(const std::string& args) { return ::test::run_sphdisc(args).rc; }

// Pixels not white in the outermost `w` rows and columns: text clipped by
// the page's edge (a title too wide, an axis label below the page) leaves
// its cut strokes there; nothing is drawn that close on purpose.
std::size_t ink_on_border(const ::test::Png& png, int w) {
  std::size_t n = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) {
      if (x >= w && x < png.width - w && y >= w && y < png.height - w) continue;
      const unsigned char* p = &png.rgb[(static_cast<std::size_t>(y) * png.width + x) * 3];
      n += !(p[0] == 255 && p[1] == 255 && p[2] == 255);
    }
  return n;
}

// A figure: decodes, has the stated size, and holds a picture: many colours
// (images, anti-aliased text), and between `min_ink` and 99% of its pixels
// not background; nothing reaches the page's edge.
void expect_figure(const fs::path& p, int width, int height, double min_ink) {
  SCOPED_TRACE(p.string());
  ASSERT_TRUE(fs::exists(p));
  const ::test::Png png = ::test::read_png(p);
  ASSERT_EQ(png.error, "");
  EXPECT_EQ(png.width, width);
  if (height > 0) EXPECT_EQ(png.height, height);
  EXPECT_GT(png.colours().size(), 50u);
  EXPECT_GT(png.non_white(), min_ink);
  EXPECT_LT(png.non_white(), 0.99);
  EXPECT_EQ(ink_on_border(png, 3), 0u);
}

class PngFigures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(work_dir());
    fs::create_directories(work_dir());
    obstest::write_snapshot_h5((work_dir() / "disc.h5").string(), obstest::constructed_disc(0.5, 5000, 1e4));
    observe_rc = run("observe " + (work_dir() / "disc.h5").string() + " --out " + (work_dir() / "obs").string() +
                     " --inclination 70 --n-phases 24 --bins 96 --v-max 1500");
  }
  static void TearDownTestSuite() { fs::remove_all(work_dir()); }
  static int observe_rc;
};
int PngFigures::observe_rc = -1;

TEST_F(PngFigures, ObserveWritesEveryFigure) {
  ASSERT_EQ(observe_rc, 0);
  const fs::path o = work_dir() / "obs";
  expect_figure(o / "line_profiles.png", 860, 580, 0.02);
  expect_figure(o / "trailed_spectra.png", 760, 760, 0.3);  // an image over most of the page
  expect_figure(o / "doppler_map.png", 760, 640, 0.3);
  expect_figure(o / "doppler_map_fbp.png", 760, 640, 0.3);
  expect_figure(o / "column_density.png", 760, 660, 0.3);
  expect_figure(o / "disc.png", 760, -1, 0.01);  // height follows the disc's thickness
  EXPECT_GT(::test::read_png(o / "disc.png").height, 760);
}

TEST_F(PngFigures, TomogramAndCompareWriteFigures) {
  ASSERT_EQ(observe_rc, 0);
  const fs::path o = work_dir() / "obs", t = work_dir() / "tomo";
  fs::create_directories(t);
  // The U Gem set, as in docs/observed-data.md (FBP: seconds).
  const std::string list = std::string(SPHDISC_SOURCE_DIR) + "/data/observed/ugem99/ugem0all.fas";
  ASSERT_EQ(run("tomogram " + list + " --method fbp --rest-wavelength 6562.8 --gamma 36 --q 0.35 --k1 107"
                " --inclination 70 --out " + (t / "fbp.fits").string()), 0);
  expect_figure(t / "fbp.png", 760, 640, 0.3);
  expect_figure(t / "fbp_predicted.png", 760, 760, 0.3);
  expect_figure(t / "fbp_data.png", 760, 760, 0.3);
  ASSERT_EQ(run("compare " + (o / "doppler_map.fits").string() + " " + (o / "doppler_map_fbp.fits").string() +
                " --out " + (work_dir() / "cmp_maps").string()), 0);
  expect_figure(work_dir() / "cmp_maps" / "residual.png", 760, 640, 0.3);
  ASSERT_EQ(run("compare " + (t / "fbp_predicted.fits").string() + " " + list +
                " --rest-wavelength 6562.8 --dv 75 --out " + (work_dir() / "cmp_spectra").string()), 0);
  expect_figure(work_dir() / "cmp_spectra" / "residual.png", 760, 760, 0.3);
  expect_figure(work_dir() / "cmp_spectra" / "model_at_data.png", 760, 760, 0.3);
}

TEST_F(PngFigures, TradeoffReplotOfTheDocsTable) {
  const fs::path out = work_dir() / "tradeoff.png";
  ASSERT_EQ(run("tradeoff --replot " + std::string(SPHDISC_SOURCE_DIR) + "/docs/tradeoff.csv --out " + out.string()), 0);
  expect_figure(out, 860, 620, 0.02);
}

TEST_F(PngFigures, UnwritablePathIsOneErrorAndNoFile) {
  // A figure into a folder that is a file: one error line naming that file
  // (the output claim refuses it before PLplot opens anything), no crash,
  // nothing left.
  std::ofstream(work_dir() / "not_a_dir") << "x";
  const fs::path bad = work_dir() / "not_a_dir" / "t.png";
  const auto r = ::test::run_sphdisc("tradeoff --replot " + std::string(SPHDISC_SOURCE_DIR) + "/docs/tradeoff.csv --out " +
                                   bad.string(), ::test::Streams::kMerged);
  EXPECT_NE(r.rc, 0);
  const std::string& text = r.out;
  EXPECT_NE(text.find((work_dir() / "not_a_dir").string()), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(text.find("PLPLOT"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(bad)) << text;
}

// The column of the 3-D M4 kernel: at R = 0 it is 2 sigma_3 int_0^2 w(u) du
// = (2 / pi) (11/16 + 1/16) = 1.5 / pi (in 1/h^2), and it integrates to 1 over
// the plane (2 pi int F(q) q dq, midpoint rule).
TEST(ColumnDensity, M4ColumnKernelCentreAndNormalisation) {
  EXPECT_NEAR(observe::m4_column_kernel(0.0), 1.5 / M_PI, 1e-6);
  EXPECT_EQ(observe::m4_column_kernel(2.0), 0.0);
  double s = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double q = 2.0 * (i + 0.5) / n;
    s += 2 * M_PI * q * observe::m4_column_kernel(q) * 2.0 / n;
  }
  EXPECT_NEAR(s, 1.0, 1e-5);
}

// One particle of mass m and smoothing length h much larger than a cell: the
// surface density at its position is m F(0) / h^2 (to the cell-centre offset,
// well under 1%), the map holds exactly its mass, and a second particle
// doubles the value.
TEST(ColumnDensity, OneParticleMatchesTheKernelColumn) {
  auto s = obstest::empty_snapshot(1.0);
  const double h = 0.05, m = 2.0;
  obstest::add_particle(s, 0.0, 0.0, 0.0, 0, 0, 0, m, 1e4);
  s.smoothing_length = {h};
  const int n = 201;
  const double half = 0.3, cell = 2 * half / n;
  auto sigma = observe::column_density(s, n, 0.0, 0.0, half);
  const double centre = sigma[static_cast<std::size_t>(n / 2) * n + n / 2];
  EXPECT_NEAR(centre / (m * 1.5 / M_PI / (h * h)), 1.0, 0.01);
  double total = 0;
  for (double v : sigma) total += v * cell * cell;
  EXPECT_NEAR(total, m, 1e-12 * m);
  obstest::add_particle(s, 0.0, 0.0, 0.01, 0, 0, 0, m, 1e4);
  s.smoothing_length.push_back(h);
  sigma = observe::column_density(s, n, 0.0, 0.0, half);
  EXPECT_NEAR(sigma[static_cast<std::size_t>(n / 2) * n + n / 2] / centre, 2.0, 1e-12);
}

}  // namespace
