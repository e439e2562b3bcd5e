// Scene files: the shipped scenes parse; unknown keys and out-of-range values
// are refused with one line naming the file, the key and what is allowed;
// --set overrides are validated like the file.
#include <gtest/gtest.h>

#include <filesystem>

#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"

using namespace sphdisc;

namespace {
std::string error_of(const std::string& text, const std::vector<std::string>& ov = {}) {
  try {
    parse_scene(text, "bad.toml", ov);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, ShippedScenesParse) {
  const std::string dir = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes";
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_scene(e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(Scene, PaperValues) {
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-inviscid.toml");
  EXPECT_DOUBLE_EQ(s.m1_msun, 1.0);
  EXPECT_DOUBLE_EQ(s.q(), 1.0);
  EXPECT_DOUBLE_EQ(s.separation_cm, 1e11);
  EXPECT_DOUBLE_EQ(s.injection_velocity_kms, 130.0);
  EXPECT_DOUBLE_EQ(s.injection_temperature_K, 1e4);
  EXPECT_DOUBLE_EQ(s.gamma, 1.01);
  EXPECT_DOUBLE_EQ(s.h, 0.005);
  EXPECT_DOUBLE_EQ(s.alpha, 1.0);
  EXPECT_DOUBLE_EQ(s.beta, 2.0);
  EXPECT_DOUBLE_EQ(s.accretion_radius(), 0.02);
  EXPECT_DOUBLE_EQ(s.outer_radius, 0.6);
  EXPECT_DOUBLE_EQ(s.end_time, 22.0);
  EXPECT_FALSE(s.physical_viscosity);
  const Scene v = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-viscous.toml");
  EXPECT_TRUE(v.physical_viscosity);
  EXPECT_DOUBLE_EQ(v.alpha_ss, 1.0);
}

TEST(Scene, PeriodGivesSeparation) {
  // Kepler: P = 3.387 h for 2 Msun at 1e11 cm (docs/conventions.md).
  const Scene s = parse_scene("[binary]\nm1_msun = 1\nq = 1\nperiod_hours = 3.38726\n", "p.toml");
  EXPECT_NEAR(s.separation_cm / 1e11, 1.0, 1e-4);
}

TEST(Scene, BadValuesAreRefusedNamingFileAndKey) {
  struct Case { std::string text, expect; };
  const std::vector<Case> cases = {
      {"[gas]\ngamma = 1.0\n", "bad.toml: [gas] gamma: expected a number in (1, "},
      {"[gas]\ngamma = 0.5\n", "[gas] gamma"},
      {"[sph]\nh = 0\n", "[sph] h: expected a number in (0, 1]"},
      {"[sph]\nh = -0.1\n", "[sph] h"},
      {"[binary]\nq = 0\n", "[binary] q: expected a number in (0, "},
      {"[binary]\nq = -1\n", "[binary] q"},
      {"[injection]\naperture_deg = 180\n", "[injection] aperture_deg: expected a number in (0, 180)"},
      {"[injection]\naperture_deg = 0\n", "[injection] aperture_deg"},
      {"[time]\nend = -1\n", "[time] end: expected a number in [0, "},
      {"[sph]\nh = \"big\"\n", "[sph] h: expected a number"},
      {"[sph]\nkernel = \"gauss\"\n", "[sph] kernel: expected one of \"m4\", \"wendland_c2\""},
      {"[sph]\nsmoothness = 1\n", "bad.toml: [sph] smoothness: unknown key"},
      {"[sph]\nsmoothing = \"variable\"\n", "[sph] smoothing: expected one of \"fixed\", \"adaptive\""},
      {"[sph]\ntarget_neighbours = 0.5\n", "[sph] target_neighbours: expected a number in (1, "},
      {"[sph]\nh_min = 2\nh_max = 1\n", "[sph] h_max: must exceed [sph] h_min"},
      {"[foo]\nx = 1\n", "bad.toml: [foo]: unknown section"},
      {"[binary]\nq = 1\nm2_msun = 1\n", "give either q or m2_msun"},
      {"[sph]\nh = 0.1\nh = 0.2\n", "bad.toml:"},  // TOML syntax error (duplicate key)
      {"[injection]\ninjectors = 1.5\n", "[injection] injectors: expected an integer"},
      {"[binary]\nq = 0.05\n", "[boundaries] outer_radius: must exceed the injectors' distance"},
      {"[injection]\nlayout = \"jet\"\n", "[injection] layout: expected one of \"paper\", \"nozzle\""},
      {"[injection]\nlayout = \"nozzle\"\ninjectors = 7\n", "[injection] injectors: applies to layout = \"paper\" only"},
      {"[injection]\nlayout = \"nozzle\"\ndistance_h = 2\n", "[injection] distance_h: applies to layout = \"paper\""},
      {"[injection]\nnozzle_radius = 0.01\n", "[injection] nozzle_radius: applies to layout = \"nozzle\" only"},
      {"[injection]\ndensity = 2\n", "[injection] density: applies to layout = \"nozzle\" only"},
      {"[injection]\nlayout = \"nozzle\"\nnozzle_radius = 0\n", "[injection] nozzle_radius: expected a number in (0, 0.1]"},
      {"[injection]\nlayout = \"nozzle\"\ndensity = -1\n", "[injection] density: expected a number in (0, "},
      {"[injection]\nlayout = \"nozzle\"\naperture_deg = 1\n", "[injection] nozzle_radius: the nozzle's cap"},
      {"[injection]\nlayout = \"nozzle\"\nnozzle_radius = 0.1\n[sph]\nh = 1e-5\n", "injectors at [sph] h = 1e-05 (at most 1e6)"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "input:\n" << c.text << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

TEST(Scene, OverridesAreValidatedLikeTheFile) {
  EXPECT_DOUBLE_EQ(parse_scene("", "x.toml", {"sph.h=0.02"}).h, 0.02);
  EXPECT_EQ(parse_scene("", "x.toml", {"sph.kernel=wendland_c2"}).kernel, KernelKind::kWendlandC2);
  EXPECT_NE(error_of("", {"sph.h=-1"}).find("[sph] h"), std::string::npos);
  EXPECT_NE(error_of("", {"sph.nonsense=1"}).find("[sph] nonsense: unknown key"), std::string::npos);
  EXPECT_NE(error_of("", {"justtext"}).find("expected section.key=value"), std::string::npos);
}

TEST(Scene, ViscousIntegrator) {
  // Explicit by default; "rkl2" splits the viscosity off; anything else is one
  // line naming the file, the key and the choices.
  EXPECT_EQ(parse_scene("[viscosity]\nenabled = false\n", "a.toml").viscous_integrator, ViscousIntegrator::kExplicit);
  EXPECT_EQ(parse_scene("[viscosity]\nintegrator = \"rkl2\"\n", "a.toml").viscous_integrator, ViscousIntegrator::kRKL2);
  const std::string e = error_of("[viscosity]\nintegrator = \"implicit\"\n");
  EXPECT_NE(e.find("bad.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("integrator"), std::string::npos) << e;
  EXPECT_NE(e.find("rkl2"), std::string::npos) << e;
}
