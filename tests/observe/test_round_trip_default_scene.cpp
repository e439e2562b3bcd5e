// Round trip on the default scene: simulate
// data/scenes/default.toml with `sphdisc simulate`, observe its last snapshot
// with the scene's own [observe] section, and compare the model Doppler map
// with the filtered back-projection of the trailed spectra the same particles
// make. A simulation that fails fails the test (the main job must run).
#include <gtest/gtest.h>

#include "common/process.hpp"
#include "sphdisc/observe/compare.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <algorithm>
#include <filesystem>

#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace fs = std::filesystem;
using namespace sphdisc::observe;

namespace {
// Pearson r, as the compare command computes it (tested in test_compare).
double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  return sphdisc::observe::pearson_correlation(a, b);
}
// Separable Gaussian smoothing, sigma in pixels, zero outside the map.
DopplerMap smooth(const DopplerMap& m, double sigma) {
  const int n = m.grid.n, r = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> k(2 * r + 1);
  for (int i = -r; i <= r; ++i) k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  DopplerMap t(m.grid), out(m.grid);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i)
        if (x + i >= 0 && x + i < n) s += k[i + r] * m.at(x + i, y);
      t.at(x, y) = s;
    }
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i)
        if (y + i >= 0 && y + i < n) s += k[i + r] * t.at(x, y + i);
      out.at(x, y) = s;
    }
  return out;
}
}  // namespace

TEST(RoundTrip, DefaultSceneModelMapVersusFbp) {
  const std::string scene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";
  const fs::path dir = test::scratch("round_trip");
  const auto sim = test::run_sphdisc("simulate " + scene + " --out " + (dir / "sim").string() + " --quiet");
  ASSERT_EQ(sim.rc, 0) << "sphdisc simulate failed: " << sim.err;
  std::vector<fs::path> snaps;
  for (const auto& e : fs::directory_iterator(dir / "sim"))
    if (e.path().extension() == ".h5") snaps.push_back(e.path());
  ASSERT_FALSE(snaps.empty());
  std::sort(snaps.begin(), snaps.end());
  const Snapshot snap = read_snapshot(snaps.back().string());

  ObserveConfig cfg = observe_config_from_toml(toml::parse_file(scene), scene);
  cfg.products = ObserveProducts{false, false, true, true, false, false, false};
  run_products(snap, cfg, (dir / "obs").string());
  const DopplerMap model = read_doppler_map_fits((dir / "obs" / "doppler_map.fits").string());
  const DopplerMap fbp = read_doppler_map_fits((dir / "obs" / "doppler_map_fbp.fits").string());
  ASSERT_EQ(model.grid.n, fbp.grid.n);
  const double raw = correlation(model.image, fbp.image);
  const double at2 = correlation(smooth(model, 2).image, smooth(fbp, 2).image);
  std::printf("default scene, %zu particles at t = %g: correlation %.3f, %.3f at 2-pixel smoothing\n",
              snap.size(), snap.time, raw, at2);
  RecordProperty("correlation", std::to_string(raw));
  RecordProperty("correlation_smoothed_2px", std::to_string(at2));
  // Measured 0.70 raw and 0.89 smoothed (1128 particles at t = 8, 40 phases,
  // 256 bins over +-2550 km/s, Hann), then 0.89 and 0.97 once the default scene
  // ran to t = 22 (2388 particles), and 0.69 and 0.92 with a nozzle of the
  // paper's cross-section (one injector at h = 0.01: 326 particles); the shipped
  // nozzle, twice as wide, is 7 injectors: 2325 particles, 0.870 and 0.961. The raw figure is limited by the model
  // map itself: ~1e3 particles, each narrower (sigma 9 km/s) than a pixel
  // (20 km/s), against a back-projection band-limited by the Hann window and
  // streaked by 40 phases. Smoothing both by 2 pixels compares what the data can
  // resolve. Thresholds 0.6 and 0.8 leave room for the solver's evolution (more
  // particles only raise them).
  EXPECT_GT(raw, 0.6);
  EXPECT_GT(at2, 0.8);
}
