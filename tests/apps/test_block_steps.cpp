// Block (individual power-of-two) time-steps against global stepping on the
// default scene: disc mass, accretion, radius and the line profile agree
// within the stated tolerances, for a fraction of the cost.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/scratch.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {
struct SteppingRun {
  observe::StructureResult structure;
  double accreted = 0, wall = 0;
  std::vector<double> profile;  // phase 0.25, i = 60 deg
};

// STEPPING's run, with the injected stream's temperature moved by `ulps`
// units in the last place (-1, 0, 1): another realisation of the same flow.
SteppingRun run(const std::string& stepping, int ulps) {
  const std::string dir = test::scratch_path("steps-" + stepping + std::to_string(ulps)).string();
  std::filesystem::remove_all(dir);
  const std::string path = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";
  double temperature = load_scene(path).injection_temperature_K;
  if (ulps != 0) temperature = std::nextafter(temperature, ulps > 0 ? HUGE_VAL : 0.0);
  char set[64];
  std::snprintf(set, sizeof set, "injection.temperature_K=%.17g", temperature);
  const Scene s = load_scene(path,
                             // A nozzle of 7 injectors at h = 0.01 (the default's is one): the
                             // ~1000 particles the bounds below were set for.
                             {"time.end=6", "time.snapshot_interval=0", "time.checkpoint_wall_s=0",
                              "injection.nozzle_radius=0.015", set,
                              "time.stepping=\"" + stepping + "\""});
  RunOptions ro;
  ro.progress = false;
  const auto t0 = std::chrono::steady_clock::now();
  const RunSummary rs = run_scene(s, dir, ro);
  SteppingRun r;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto snap = observe::read_snapshot(rs.snapshots.back());
  const auto pm = observe::measure_particles(snap, {});
  r.structure = observe::measure_structure(snap, pm, {});
  r.accreted = observe::read_diagnostics(rs.diagnostics).accreted.back();
  observe::Observer obs;
  obs.inclination_deg = 60;
  const auto em = observe::make_emitters(snap, {});
  const auto tr = observe::line_profiles(em, obs, {0.25}, observe::VelocityAxis::symmetric(2000, 200));
  r.profile.assign(tr.flux.begin(), tr.flux.end());
  std::filesystem::remove_all(dir);
  return r;
}

// The mean of three realisations of STEPPING (the profiles averaged bin by bin).
SteppingRun mean_run(const std::string& stepping) {
  SteppingRun m;
  for (int ulps : {-1, 0, 1}) {
    const SteppingRun r = run(stepping, ulps);
    std::printf("%s, temperature %+d ulp: disc mass %.4e, accreted %g, r_mean %.4f\n", stepping.c_str(), ulps,
                r.structure.mass_disc, r.accreted, r.structure.r_mean);
    m.structure.mass_disc += r.structure.mass_disc / 3;
    m.structure.r_mean += r.structure.r_mean / 3;
    m.accreted += r.accreted / 3;
    m.wall += r.wall / 3;
    m.profile.resize(r.profile.size());
    for (std::size_t j = 0; j < r.profile.size(); ++j) m.profile[j] += r.profile[j] / 3;
  }
  return m;
}
}  // namespace

TEST(BlockSteps, AgreeWithGlobalSteppingOnTheDefaultScene) {
  const SteppingRun g = mean_run("global"), b = mean_run("block");
  double l1 = 0, norm = 0;
  for (std::size_t j = 0; j < g.profile.size(); ++j) {
    l1 += std::abs(g.profile[j] - b.profile[j]);
    norm += g.profile[j];
  }
  l1 /= norm;
  std::printf("t = 6, means of three: disc mass global %.4e block %.4e; accreted %g vs %g; r_mean %.4f vs %.4f; "
              "line profile L1 %.3f; wall %.1f s vs %.1f s\n",
              g.structure.mass_disc, b.structure.mass_disc, g.accreted, b.accreted, g.structure.r_mean,
              b.structure.r_mean, l1, g.wall, b.wall);
  // The two schemes follow the same flow with different truncation errors;
  // in a flow with shocks and ~1000 particles the runs decorrelate at the
  // particle level (a last-bit change of one input moves r_mean by up to 2%),
  // so the comparison is statistical, of the means of three realisations
  // each. Bounds: 5% for the disc mass, 15% for the accreted count (~165
  // events: two decorrelated realisations differ by sqrt(2 x 165) / 165 = 11%
  // at one sigma, the means of three by 6%), 2% for the radius (the spread of
  // one realisation's r_mean, 0.4-0.8% over seven, gives 0.5% at one sigma
  // for the difference of two means of three), 0.2 for the profile (the
  // profile of ~800 disc particles carries shot noise of ~0.1 in L1).
  EXPECT_NEAR(b.structure.mass_disc / g.structure.mass_disc, 1.0, 0.05);
  EXPECT_NEAR(b.accreted / g.accreted, 1.0, 0.15);
  EXPECT_NEAR(b.structure.r_mean / g.structure.r_mean, 1.0, 0.02);
  EXPECT_LT(l1, 0.2);
}

// The searches of a block substep are exact only if no particle is further
// from where the grid binned it than the displacement bound the searches
// reach (block_steps.cpp): SPHDISC_CHECK_SUBSTEP_BOUND makes every substep
// check each live particle's position x0 + t vh against it. The default scene
// (injection, wake-ups, accretion) and the paper's inviscid model at h = 0.005
// must both pass, through every path that bins a particle: the build, the
// particles due at their substep's start, the woken at its end. Tried: with
// every level's bound zeroed at the substep's start (not only those ending),
// or with the particles due not binned there, it throws. (The woken need not
// be binned again for the bound to hold: what a wake-up moved a particle is
// counted in the bound until the next build.)
TEST(BlockSteps, NoParticleOutrunsTheSubstepGridsDisplacementBound) {
  ASSERT_EQ(setenv("SPHDISC_CHECK_SUBSTEP_BOUND", "1", 1), 0);
  const std::string dir = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/";
  for (const auto& [scene, end] : {std::pair<std::string, double>{"default.toml", 4.0},
                                   {"lanzafame2003-inviscid.toml", 2.0}}) {
    Simulation sim(load_scene(dir + scene, {"time.stepping=\"block\""}));
    EXPECT_NO_THROW(sim.advance_to(end)) << scene;
    std::printf("%s to t = %g: %llu grid builds in substeps\n", scene.c_str(), end,
                static_cast<unsigned long long>(sim.substep_grid_builds()));
    EXPECT_GT(sim.substep_grid_builds(), 10u) << scene;
  }
  unsetenv("SPHDISC_CHECK_SUBSTEP_BOUND");
}
