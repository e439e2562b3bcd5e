// Reproducibility (docs/robustness.md "Reproducibility").
//
// Same scene, same thread count: the same bits, always (static OpenMP
// schedules, no atomics, no time- or address-dependent choices).
//
// 1 vs 2 threads: every hydro loop is a per-particle gather (particle i sums
// over its neighbours j in the grid's fixed order and writes only its own
// fields), so per-particle results do not depend on how particles are split
// among threads. The only reductions are the global time-step (a min: exact
// in any order) and the diagnostics' energy and mass sums (which never feed
// back into the run). So snapshots must be bitwise identical across thread
// counts too — measured, and asserted here — while diagnostics.csv may differ
// by the rounding of a sum in a different association: relative 1e-12 is
// N eps with N ~ 1e3 particles and a wide margin (the CSV prints 10 digits).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "robustness/h5_compare.hpp"
#include "common/csv.hpp"
#include "common/process.hpp"
#include "sphdisc/simulation.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {

using test::scratch;

// The default scene to t = 4 (the stream hits the accretion radius; about
// 400 particles, 1900 steps): a couple of seconds. Its nozzle widened to 7
// injectors at h = 0.01 (the default's is one), for those 400 particles.
void run_with_threads(const fs::path& out, int threads, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {SPHDISC_BINARY, "simulate", std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml",
                                   "--out", out.string(), "--quiet", "--set", "time.end=4", "--set",
                                   "time.snapshot_interval=1", "--checkpoint-wall", "0",
                                   "--set", "injection.nozzle_radius=0.015"};
  for (const auto& e : extra) {
    args.push_back("--set");
    args.push_back(e);
  }
  const auto r = test::run(args, out.string() + ".log", threads);
  ASSERT_EQ(r.rc, 0) << r.err;
}

std::vector<std::vector<double>> csv(const fs::path& p) { return test::read_csv_numbers(p); }

void expect_same_snapshots(const fs::path& a, const fs::path& b) {
  for (const char* name : {"snapshot_000.h5", "snapshot_001.h5", "snapshot_002.h5", "snapshot_003.h5"}) {
    ASSERT_TRUE(fs::exists(a / name)) << a / name;
    EXPECT_EQ(test::h5_difference((a / name).string(), (b / name).string()), "") << name;
  }
}

}  // namespace

TEST(Reproducible, SameThreadCountSameBits) {
  const fs::path a = scratch("t2a"), b = scratch("t2b");
  run_with_threads(a, 2);
  run_with_threads(b, 2);
  expect_same_snapshots(a, b);
  EXPECT_EQ(test::slurp_without_comments((a / "diagnostics.csv").string()),
            test::slurp_without_comments((b / "diagnostics.csv").string()));
}

TEST(Reproducible, OneAndTwoThreadsAgree) {
  const fs::path a = scratch("t1"), b = scratch("t2");
  run_with_threads(a, 1);
  run_with_threads(b, 2);
  expect_same_snapshots(a, b);  // gather loops: bitwise (see the header comment)
  const auto ra = csv(a / "diagnostics.csv"), rb = csv(b / "diagnostics.csv");
  ASSERT_EQ(ra.size(), rb.size());
  ASSERT_GT(ra.size(), 30u);
  for (std::size_t i = 0; i < ra.size(); ++i) {
    ASSERT_EQ(ra[i].size(), rb[i].size());
    for (std::size_t k = 0; k < ra[i].size(); ++k)
      EXPECT_LE(std::abs(ra[i][k] - rb[i][k]), 1e-12 * std::max(1.0, std::abs(ra[i][k])))
          << "row " << i << " column " << k;
  }
  // Particle count and disc mass (columns 1 and 7) are counts and sums of equal
  // masses: exact.
  EXPECT_EQ(ra.back()[1], rb.back()[1]);
  EXPECT_GT(ra.back()[1], 100);
}

// Adaptive h: the h iteration and the level search are per-particle gathers
// too (the levels and the median cell size depend only on the particles).
TEST(Reproducible, OneAndTwoThreadsAgreeWithAdaptiveH) {
  const fs::path a = scratch("ad1"), b = scratch("ad2");
  const std::vector<std::string> adaptive = {"sph.smoothing=\"adaptive\"", "sph.target_neighbours=12"};
  run_with_threads(a, 1, adaptive);
  run_with_threads(b, 2, adaptive);
  expect_same_snapshots(a, b);
}

// Fixed h on global steps keeps its pair lists across evaluations ([sph]
// list_skin, on by default without gravity): the Sod tube (1-D) and the
// periodic viscous shear wave (2-D), on 1 and 2 threads.
TEST(Reproducible, OneAndTwoThreadsAgreeWithKeptPairLists) {
  for (const char* scene : {"sod.toml", "shear-decay.toml"}) {
    std::vector<fs::path> out;
    for (int threads : {1, 2}) {
      out.push_back(scratch(std::string("kept_") + scene + std::to_string(threads)));
      const auto r = test::run({SPHDISC_BINARY, "simulate", std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/" + scene,
                                "--out", out.back().string(), "--quiet", "--checkpoint-wall", "0", "--set",
                                "time.end=0.2", "--set", "time.snapshot_interval=0.05"},
                               out.back().string() + ".log", threads);
      ASSERT_EQ(r.rc, 0) << r.err;
    }
    int compared = 0;
    for (const auto& f : fs::directory_iterator(out[0])) {
      const std::string name = f.path().filename().string();
      if (name.rfind("snapshot_", 0) != 0) continue;
      EXPECT_EQ(test::h5_difference(f.path().string(), (out[1] / name).string()), "") << scene << " " << name;
      ++compared;
    }
    EXPECT_GE(compared, 3) << scene;
  }
}

// Block substeps with at least 2048 particles due run on the team, their
// loops split by the particles' owners (block_steps.cpp): the Sod tube at
// 2,500 particles on block steps, whose every big step ends with all of them
// due, on 1, 2 and 3 threads (3: owners' parts of unequal length).
TEST(Reproducible, BlockSubstepsOnTheTeamAgreeOnOneTwoAndThreeThreads) {
  std::vector<fs::path> out;
  for (int threads : {1, 2, 3}) {
    out.push_back(scratch("team_substeps_" + std::to_string(threads)));
    const auto r = test::run({SPHDISC_BINARY, "simulate", std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml",
                              "--out", out.back().string(), "--quiet", "--checkpoint-wall", "0", "--set",
                              "initial.spacing=0.0008", "--set", "sph.h=0.0024", "--set", "time.stepping=\"block\"",
                              "--set", "time.end=0.05", "--set", "time.snapshot_interval=0.0125"},
                             out.back().string() + ".log", threads);
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  for (int k = 1; k < 3; ++k) {
    int compared = 0;
    for (const auto& f : fs::directory_iterator(out[0])) {
      const std::string name = f.path().filename().string();
      if (name.rfind("snapshot_", 0) != 0) continue;
      EXPECT_EQ(test::h5_difference(f.path().string(), (out[k] / name).string()), "") << k + 1 << " threads " << name;
      ++compared;
    }
    EXPECT_GE(compared, 4);
  }
}

// Substeps with a few hundred particles due run on a team held for the big
// step (hold_team, block_steps.cpp): the default scene's run above to t = 4
// (about 400 particles; every big step ends with all of them due, and its
// substeps from 128 due go to the team) on 1, 2 and 3 threads (3: more
// threads than this machine's cores, so a thread often comes late or not at
// all and the others take its share).
// A small run's block steps take the team or one thread by their measured
// wall time per update (TeamChoice, sphdisc/simulation.hpp): the first big
// step holds the team and the second does not; then each takes the faster
// way, and every kProbeEvery-th the other. A probe that finds the other way
// faster (the host's state changed) switches to it at once.
TEST(TeamChoice, TakesTheFasterWayAndProbesTheOther) {
  using sphdisc::TeamChoice;
  TeamChoice c;
  std::vector<int> held;
  // The team at 2 s per 1000 updates, one thread at 1 s.
  auto step = [&](double team, double alone) {
    const bool h = c.hold();
    held.push_back(h ? 1 : 0);
    c.record(h, h ? team : alone, 1000);
  };
  for (int k = 0; k < 40; ++k) step(2.0, 1.0);
  ASSERT_EQ(c.steps(), 40u);
  std::vector<int> want(40, 0);
  want[0] = 1;                      // the first step holds the team, the second does not
  want[16] = want[32] = 1;          // the probes of the slower way
  EXPECT_EQ(held, want);
  EXPECT_EQ(c.held_steps(), 3u);
  // The team becomes eight times faster: found by the probe at step 48 and taken from
  // then on, but for the probe of one thread at step 64.
  held.clear();
  for (int k = 0; k < 30; ++k) step(0.25, 1.0);
  for (std::size_t k = 0; k < held.size(); ++k) {
    const std::size_t s = 40 + k;
    EXPECT_EQ(held[k], s < 48 || s == 64 ? 0 : 1) << "step " << s;
  }
  // One thread becomes slower than the team while taken: left after the step that shows it.
  TeamChoice e;
  e.record(true, 2.0, 1000);
  e.record(false, 1.0, 1000);
  for (int k = 0; k < 3; ++k) e.record(e.hold(), 1.0, 1000);
  ASSERT_FALSE(e.hold());
  e.record(false, 10.0, 1000);  // average 0.75 + 2.5 = 3.25 > 2
  EXPECT_TRUE(e.hold());
  // A big step of no updates measures nothing; a way not yet measured is taken next.
  TeamChoice d;
  d.record(true, 5.0, 0);
  d.record(false, 1.0, 1000);
  EXPECT_TRUE(d.hold());
}

// The team is held at every big step here (SPHDISC_HOLD_TEAM=1), as a run
// otherwise takes, step by step, whichever of the team and one thread it
// measured faster; a run that never holds it (=0) and one that chooses agree
// with it as well.
TEST(Reproducible, SmallSubstepsOnTheHeldTeamAgreeOnOneTwoAndThreeThreads) {
  const fs::path a = scratch("held1"), b = scratch("held2"), c = scratch("held3"), never = scratch("held2_never"),
                 chosen = scratch("held2_chosen");
  run_with_threads(a, 1);
  ASSERT_EQ(setenv("SPHDISC_HOLD_TEAM", "1", 1), 0);
  run_with_threads(b, 2);
  run_with_threads(c, 3);
  ASSERT_EQ(setenv("SPHDISC_HOLD_TEAM", "0", 1), 0);
  run_with_threads(never, 2);
  ASSERT_EQ(unsetenv("SPHDISC_HOLD_TEAM"), 0);
  run_with_threads(chosen, 2);
  expect_same_snapshots(a, b);
  expect_same_snapshots(a, c);
  expect_same_snapshots(a, never);
  expect_same_snapshots(a, chosen);
}
