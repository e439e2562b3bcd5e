// Block (individual power-of-two) time-steps against global stepping on the
// default scene: disc mass, accretion and the line profile agree within the
// stated tolerances, for a fraction of the cost.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "common/scratch.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

using namespace sphdisc;

namespace {
struct SteppingRun {
  observe::StructureResult structure;
  double accreted = 0, wall = 0;
  std::vector<double> profile;  // phase 0.25, i = 60 deg
};

SteppingRun run(const std::string& stepping) {
  const std::string dir = test::scratch_path("steps-" + stepping).string();
  std::filesystem::remove_all(dir);
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml",
                             // A nozzle of 7 injectors at h = 0.01 (the default's is one): the
                             // ~1000 particles the bounds below were set for.
                             {"time.end=6", "time.snapshot_interval=0", "time.checkpoint_wall_s=0",
                              "injection.nozzle_radius=0.015",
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
}  // namespace

TEST(BlockSteps, AgreeWithGlobalSteppingOnTheDefaultScene) {
  const SteppingRun g = run("global"), b = run("block");
  double l1 = 0, norm = 0;
  for (std::size_t j = 0; j < g.profile.size(); ++j) {
    l1 += std::abs(g.profile[j] - b.profile[j]);
    norm += g.profile[j];
  }
  l1 /= norm;
  std::printf("t = 6: disc mass global %.4e block %.4e; accreted %g vs %g; r_mean %.4f vs %.4f; "
              "line profile L1 %.3f; wall %.1f s vs %.1f s\n",
              g.structure.mass_disc, b.structure.mass_disc, g.accreted, b.accreted, g.structure.r_mean,
              b.structure.r_mean, l1, g.wall, b.wall);
  // The two schemes follow the same flow with different truncation errors;
  // in a flow with shocks and ~1000 particles the runs decorrelate at the
  // particle level, so the comparison is statistical. Measured (with the
  // time-step limiter): disc mass -1.5%, accreted 110 vs 103, r_mean +0.1%,
  // profile L1 0.088 (the profile of ~800 disc particles carries shot noise of
  // that order), 2.4x faster. Bounds: 5% for the disc mass, 15% for the
  // accreted count (~100 events: two decorrelated realisations differ by
  // sqrt(2 x 100) / 100 = 14% at one sigma), 2% for the radius, 0.2 for the
  // profile.
  EXPECT_NEAR(b.structure.mass_disc / g.structure.mass_disc, 1.0, 0.05);
  EXPECT_NEAR(b.accreted / g.accreted, 1.0, 0.15);
  EXPECT_NEAR(b.structure.r_mean / g.structure.r_mean, 1.0, 0.02);
  EXPECT_LT(l1, 0.2);
}
