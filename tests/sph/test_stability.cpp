// Stability at the extremes (issue 7 part 7, docs/stability.md): the fast
// cases of the matrix on the default scene, each to t = 3 (the stream has hit
// the accretor and a ring has begun): every case either runs with finite
// values, a bounded particle count, no collapsing time-step and the energy
// budget closed, or stops with a message naming the limit it hit.
#include <gtest/gtest.h>

#include <cctype>
#include <string>

#include "sphdisc/health.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/stability.hpp"

using namespace sphdisc;

namespace {
const std::string kScene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

const std::vector<StabilityCase>& cases() {
  static const std::vector<StabilityCase> c = [] {
    const Scene s = load_scene(kScene);
    return stability_matrix(s.gamma, s.mean_molecular_weight, s.injection_temperature_K, s.m1_msun, s.h,
                            s.accretion_radius());
  }();
  return c;
}

StabilityBounds bounds() {
  StabilityBounds b;
  b.end_time = 3.0;
  b.max_particles = 20000;
  return b;
}

// A stop must name one of the limits.
bool names_a_limit(const std::string& m) {
  for (const char* k : {"NaN", "infinite", "min_dt", "max_particles", "outer_radius", "collapsed"})
    if (m.find(k) != std::string::npos) return true;
  return false;
}

class Stability : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Stability, RunsCleanlyOrStopsNamingTheLimit) {
  const StabilityCase& c = cases().at(GetParam());
  const StabilityOutcome r = run_stability_case(kScene, {}, c, bounds());
  std::printf("%s: %s t=%g steps=%zu N=%zu (max %zu) dt_min=%.3g E_resid=%.3g wall=%.2fs %s\n", c.name.c_str(),
              r.status.c_str(), r.time_reached, r.steps, r.particles_final, r.particles_max, r.dt_min,
              r.energy_residual, r.wall_s, r.message.c_str());
  ASSERT_NE(r.status, "failed") << r.message;
  if (r.status == "stopped") {
    EXPECT_TRUE(names_a_limit(r.message)) << r.message;
    return;
  }
  EXPECT_DOUBLE_EQ(r.time_reached, bounds().end_time);
  EXPECT_GT(r.injected, 0u);
  EXPECT_LE(r.particles_max, bounds().max_particles);
  EXPECT_GE(r.dt_min, bounds().min_dt_ratio * r.dt_first);
  EXPECT_LE(r.energy_residual, bounds().energy_tolerance);
}

std::vector<std::size_t> fast_indices() {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < cases().size(); ++i)
    if (cases()[i].fast) v.push_back(i);
  return v;
}

INSTANTIATE_TEST_SUITE_P(Matrix, Stability, ::testing::ValuesIn(fast_indices()), [](const auto& info) {
  std::string n = cases()[info.param].name;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
});

// The geometry check: with q = 0.05 L1 lies beyond the paper's outer radius 0.6.
TEST(StabilityGeometry, InjectorsOutsideTheOuterRadiusStopWithAMessage) {
  StabilityCase c{"q=0.05", "q", {"binary.m2_msun=0.05"}, true};
  const auto r = run_stability_case(kScene, {}, c, bounds());
  EXPECT_EQ(r.status, "stopped");
  EXPECT_NE(r.message.find("outer_radius"), std::string::npos) << r.message;
}

// A time-step floor above what the run needs is reported by the health check
// with the key's name.
TEST(StabilityGeometry, MinDtFloorIsNamed) {
  StabilityCase c{"min_dt", "dt", {"time.min_dt=0.01"}, true};
  const auto r = run_stability_case(kScene, {}, c, bounds());
  EXPECT_EQ(r.status, "stopped");
  EXPECT_NE(r.message.find("min_dt"), std::string::npos) << r.message;
}

// Runaway particle count, named by the health check.
TEST(StabilityGeometry, MaxParticlesIsNamed) {
  StabilityCase c{"max_particles", "N", {"sph.max_particles=50"}, true};
  const auto r = run_stability_case(kScene, {}, c, bounds());
  EXPECT_EQ(r.status, "stopped");
  EXPECT_NE(r.message.find("max_particles"), std::string::npos) << r.message;
}

}  // namespace
