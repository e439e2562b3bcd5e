// The [observe] section of a scene: defaults, the shipped default scene, and
// one-line errors naming the file and the key. Also run_products computing only
// what is asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/csv.hpp"
#include "common/scratch.hpp"
#include "observe_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/products.hpp"

using namespace sphdisc;
using namespace sphdisc::observe;

namespace {
ObserveConfig parse(const std::string& text) {
  return observe_config_from_toml(toml::parse(text), "scene.toml");
}
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(ObserveConfig, DefaultsWithoutSection) {
  const ObserveConfig c = parse("[binary]\nm1_msun = 1.0\n");
  EXPECT_EQ(c.observer.inclination_deg, 90.0);
  EXPECT_EQ(c.phases, (std::vector<double>{0.5, 0.25, 0.75}));
  EXPECT_TRUE(c.products.line_profiles && c.products.doppler_map_fbp && c.products.png);
}

TEST(ObserveConfig, ShippedDefaultScene) {
  const std::string path = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path;
  const ObserveConfig c = observe_config_from_toml(toml::parse_file(path), path);
  EXPECT_EQ(c.observer.inclination_deg, 60.0);
  EXPECT_EQ(c.phases, (std::vector<double>{0.25, 0.5, 0.75}));
  EXPECT_EQ(c.n_phases, 40);
}

TEST(ObserveConfig, EveryKey) {
  const ObserveConfig c = parse(R"(
[observe]
inclination_deg = 72.5
gamma_kms = -30
phases = "paper"
n_phases = 64
velocity_max_kms = 1800
velocity_bins = 300
map_pixels = 151
map_velocity_max_kms = 1200
fbp_window = "hamming"
fbp_cutoff = 0.8
stream_v_start_kms = 10
products = ["trailed_spectra", "doppler_map_fbp"]
[observe.emission]
emitter = "He"
turbulence_kms = 5
instrumental_fwhm_kms = 40
density_exponent = 2
temperature_exponent = -1.5
temperature_min_K = 5000
temperature_max_K = 5e4
)");
  EXPECT_EQ(c.observer.inclination_deg, 72.5);
  EXPECT_EQ(c.observer.gamma_kms, -30);
  EXPECT_EQ(c.phases, phase_preset("paper"));
  EXPECT_EQ(c.n_phases, 64);
  EXPECT_EQ(c.velocity_bins, 300);
  EXPECT_EQ(c.map_pixels, 151);
  EXPECT_EQ(c.fbp_window, FbpWindow::Hamming);
  EXPECT_FALSE(c.products.line_profiles);
  EXPECT_TRUE(c.products.trailed_spectra);
  EXPECT_TRUE(c.products.doppler_map_fbp);
  EXPECT_FALSE(c.products.png);
  EXPECT_NEAR(c.emission.emitter_mass_amu, 4.002602, 1e-12);
  EXPECT_EQ(c.emission.density_exponent, 2);
  EXPECT_EQ(c.emission.temperature_max_K, 5e4);
}

TEST(ObserveConfig, ErrorsNameFileAndKey) {
  EXPECT_EQ(error_of("[observe]\ninclinaton_deg = 60\n"),
            "scene.toml: [observe] inclinaton_deg: unknown key");
  EXPECT_EQ(error_of("[observe]\ninclination_deg = \"sixty\"\n"),
            "scene.toml: [observe] inclination_deg: expected a number");
  EXPECT_EQ(error_of("[observe]\ninclination_deg = 100\n"),
            "scene.toml: [observe] inclination_deg: expected degrees in (0, 90]");
  EXPECT_NE(error_of("[observe]\nphases = \"sideways\"\n").find("scene.toml: [observe] phases:"),
            std::string::npos);
  EXPECT_NE(error_of("[observe]\nproducts = [\"spectra\"]\n").find("[observe] products: 'spectra'"),
            std::string::npos);
  EXPECT_EQ(error_of("[observe.emission]\nemitter = \"Xx\"\n").rfind("scene.toml: [observe.emission] emitter:", 0), 0u);
  EXPECT_EQ(error_of("[observe.emission]\nturbulence = 3\n"),
            "scene.toml: [observe.emission] turbulence: unknown key");
  EXPECT_EQ(error_of("[observe]\nfbp_window = \"box\"\n").rfind("scene.toml: [observe] fbp_window:", 0), 0u);
}

// Each name turns on its own product and no other (a shifted table would
// give a file nobody asked for); an unknown name lists the valid ones.
TEST(ObserveConfig, ProductNamesMapOntoTheirFlags) {
  auto flags = [](const ObserveProducts& p) {
    return std::vector<bool>{p.line_profiles, p.trailed_spectra, p.doppler_map, p.doppler_map_fbp,
                             p.overlays,      p.png,             p.disc};
  };
  ASSERT_EQ(kProductNames.size(), 7u);
  for (std::size_t k = 0; k < kProductNames.size(); ++k) {
    SCOPED_TRACE(kProductNames[k]);
    std::vector<bool> want(7, false);
    want[k] = true;
    EXPECT_EQ(flags(parse_products({kProductNames[k], kProductNames[k]})), want);
  }
  EXPECT_EQ(flags(parse_products({})), std::vector<bool>(7, false));
  EXPECT_EQ(flags(parse_products(kProductNames)), std::vector<bool>(7, true));
  try {
    parse_products({"png", "spectra"});
    FAIL() << "no error for 'spectra'";
  } catch (const sphdisc::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "'spectra' is not one of line_profiles, trailed_spectra, "
                                     "doppler_map, doppler_map_fbp, overlays, png, disc");
  }
}

TEST(ObserveConfig, OnlyRequestedProductsAreComputed) {
  const auto s = obstest::constructed_disc(1.0, 2000, 1e4);
  ObserveConfig c;
  c.products = ObserveProducts{false, false, false, false, false, false, false};
  c.products.line_profiles = true;
  c.velocity_bins = 64;
  const auto dir = ::test::scratch_path("config");
  std::filesystem::remove_all(dir);
  const ObserveResult r = run_products(s, c, dir.string());
  ASSERT_EQ(r.files.size(), 2u);
  EXPECT_EQ(std::filesystem::path(r.files[0]).filename(), "line_profiles.fits");
  EXPECT_EQ(std::filesystem::path(r.files[1]).filename(), "line_profiles.csv");
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 2u);
  std::filesystem::remove_all(dir);
}

// The snapshot's /Parameters set the defaults a scene would: the overlay stream
// leaves L1 at the simulated injection speed, and the scene is recorded.
TEST(ObserveConfig, SnapshotParametersSetStreamSpeedAndScene) {
  const auto dir = ::test::scratch("params");
  const auto path = (dir / "snap.h5").string();
  obstest::write_snapshot_h5(path, obstest::constructed_disc(1.0, 500, 1e4), "",
                             {{"injection.velocity_kms", "130"}, {"scene_file", "scenes/x.toml"}});
  const Snapshot s = read_snapshot(path);
  EXPECT_EQ(s.parameters.at("injection.velocity_kms"), "130");
  ObserveConfig c;
  c.observer.inclination_deg = 60;
  c.products = ObserveProducts{false, false, false, false, true, false, false};
  run_products(s, c, (dir / "out").string());
  double vx = 0;
  for (const auto& row : ::test::read_csv(dir / "out" / "overlays.csv"))
    if (row.size() > 1 && row[0] == "stream_ballistic") {
      vx = std::stod(row[1]);
      break;
    }
  // The first stream point is the start: v_rot = (-130 km/s, 0) at L1 (less
  // 1e-4 d12), Vx = (v_rot,x - y) sin i = -130 sin 60 to rounding.
  EXPECT_NEAR(vx, -130.0 * std::sin(M_PI / 3), 1e-6);
  std::filesystem::remove_all(dir);
}
