// Checkpoints and resume (docs/robustness.md).
//
// Bitwise means bitwise here: no tolerance anywhere in this file. A resumed run
// takes the same steps on the same data in the same order (same thread count,
// static OpenMP schedules), so any difference at all is a bug.
#include <gtest/gtest.h>

#include <algorithm>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <omp.h>
#include <random>

#include "robustness/h5_compare.hpp"
#include "common/process.hpp"
#include "sphdisc/checkpoint.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {

const std::string kScene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

using test::scratch;

// The default scene, short: about 2 s of one core; the stream has reached the
// primary and particles are being accreted, so all boundary paths run.
std::vector<std::string> simulate_args(const fs::path& out) {
  return {SPHDISC_BINARY, "simulate", kScene, "--out", out.string(), "--quiet",
          "--set", "time.end=4", "--set", "time.snapshot_interval=1",
          "--checkpoint-wall", "0.05", "--checkpoint-every", "0.25"};
}
std::vector<std::string> resume_args(const fs::path& out) {
  return {SPHDISC_BINARY, "simulate", "--resume", out.string(), "--quiet",
          "--checkpoint-wall", "0.05", "--checkpoint-every", "0.25"};
}

void expect_same_outputs(const fs::path& ref, const fs::path& got) {
  const auto a = test::snapshots_in(ref), b = test::snapshots_in(got);
  ASSERT_EQ(a, b);
  ASSERT_FALSE(a.empty());
  for (const auto& name : a) {
    EXPECT_EQ(test::h5_difference((ref / name).string(), (got / name).string()), "") << name;
    EXPECT_GT(test::h5_item_count((ref / name).string()), 40u) << name;  // saw the content
  }
  EXPECT_EQ(test::slurp_without_comments((ref / "diagnostics.csv").string()),
            test::slurp_without_comments((got / "diagnostics.csv").string()));
}

// In-process runs on one thread, as the CLI runs here are (OMP_NUM_THREADS=1):
// on a machine shared with other builds, spinning OpenMP threads only slow down.
struct OneThread : ::testing::Environment {
  void SetUp() override { omp_set_num_threads(1); }
};
const auto* const kOneThread = ::testing::AddGlobalTestEnvironment(new OneThread);

Scene small_scene() {
  return load_scene(kScene, {"time.end=1", "time.snapshot_interval=0"});
}

// Checkpoints `a` into `dir`, rebuilds a second Simulation of `scene` from the
// file, then steps both `steps` times: every step and every particle field
// identical, and the accreted count too.
void expect_restored_steps_identically(Simulation& a, const Scene& scene, const fs::path& dir, int steps) {
  const std::string path = (dir / "c.h5").string();
  write_checkpoint(path, a, RunLoopState{}, SceneSource{kScene, test::slurp(kScene), {}});
  const Checkpoint c = read_checkpoint(path);
  Simulation b(scene, c.particles, c.state);
  for (int k = 0; k < steps; ++k) {
    ASSERT_EQ(a.step(10.0), b.step(10.0)) << "step " << k;
  }
  const Particles &pa = a.particles(), &pb = b.particles();
#define SPHDISC_EXPECT_FIELD(type, name, ...) EXPECT_EQ(pa.name, pb.name) << #name;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_EXPECT_FIELD)
#undef SPHDISC_EXPECT_FIELD
  EXPECT_EQ(a.counts().accreted, b.counts().accreted);
}

}  // namespace

// Every field of SPHDISC_PARTICLE_FIELDS and all of SimulationState survive a
// write and a read, bit for bit.
TEST(Checkpoint, RoundTripsEveryFieldAndTheState) {
  const fs::path dir = scratch("roundtrip");
  Simulation sim(small_scene());
  for (int k = 0; k < 120; ++k) sim.step(10.0);
  ASSERT_GT(sim.particles().size(), 10u);
  RunLoopState loop;
  loop.next_output = 3;
  loop.diagnostics_count = 7;
  loop.next_diagnostics = 0.7;
  loop.accreted_at_last = 5;
  loop.t_last_diagnostics = 0.6;
  loop.next_checkpoint = 0.75;
  loop.rows = {sim.diagnostics(0.5), sim.diagnostics(1.5)};
  const SceneSource src{kScene, test::slurp(kScene), {"time.end=1", "time.snapshot_interval=0"}};
  const std::string path = (dir / checkpoint_file_name(sim.steps())).string();
  write_checkpoint(path, sim, loop, src);
  const Checkpoint c = read_checkpoint(path);
  const Particles& p = sim.particles();
#define SPHDISC_EXPECT_FIELD(type, name, ...) EXPECT_EQ(c.particles.name, p.name) << #name;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_EXPECT_FIELD)
#undef SPHDISC_EXPECT_FIELD
  const SimulationState s = sim.state();
  EXPECT_EQ(c.state.time, s.time);
  EXPECT_EQ(c.state.steps, s.steps);
  EXPECT_EQ(c.state.dt_next, s.dt_next);
  EXPECT_EQ(c.state.counts.injected, s.counts.injected);
  EXPECT_EQ(c.state.counts.accreted, s.counts.accreted);
  EXPECT_EQ(c.state.counts.ejected, s.counts.ejected);
  EXPECT_EQ(c.state.next_id, s.next_id);
  EXPECT_EQ(c.state.particle_mass, s.particle_mass);
  EXPECT_EQ(c.loop.next_output, 3u);
  EXPECT_EQ(c.loop.diagnostics_count, 7u);
  EXPECT_EQ(c.loop.next_diagnostics, 0.7);
  EXPECT_EQ(c.loop.accreted_at_last, 5u);
  EXPECT_EQ(c.loop.t_last_diagnostics, 0.6);
  EXPECT_EQ(c.loop.next_checkpoint, 0.75);
  ASSERT_EQ(c.loop.rows.size(), 2u);
  EXPECT_EQ(c.loop.rows[1].kinetic, loop.rows[1].kinetic);
  EXPECT_EQ(c.loop.rows[1].particles, loop.rows[1].particles);
  EXPECT_EQ(c.scene.text, src.text);
  EXPECT_EQ(c.scene.overrides, src.overrides);
  EXPECT_EQ(scene_of(c).flat, sim.scene().flat);
}

// In process: a Simulation rebuilt from a checkpoint steps exactly as the
// original, across reorders (every 25 steps) and injections.
TEST(Checkpoint, RestoredSimulationStepsIdentically) {
  const fs::path dir = scratch("restore");
  const Scene scene = small_scene();
  Simulation a(scene);
  for (int k = 0; k < 37; ++k) a.step(10.0);  // mid-way between two reorders
  expect_restored_steps_identically(a, scene, dir, 150);
  EXPECT_GT(a.counts().injected, 0u);
}

// With adaptive h the state also lives in h_i and Omega_i (particle fields,
// so in the checkpoint); the neighbour levels are rebuilt from them.
TEST(Checkpoint, RestoredAdaptiveHSimulationStepsIdentically) {
  const fs::path dir = scratch("restore_adaptive");
  const Scene scene = load_scene(kScene, {"time.end=1", "time.snapshot_interval=0", "sph.smoothing=\"adaptive\"",
                                          "sph.target_neighbours=12"});
  Simulation a(scene);
  for (int k = 0; k < 37; ++k) a.step(10.0);
  expect_restored_steps_identically(a, scene, dir, 100);
  // h really varies, so the test exercises the adaptive state.
  const auto& pa = a.particles();
  const auto [lo, hi] = std::minmax_element(pa.smoothing_length.begin(), pa.smoothing_length.end());
  EXPECT_GT(*hi, 2.0 * *lo);
}

// A checkpoint written before Particles::order_key existed (a one-process run,
// whose array is in key order) still resumes: the key is the place in the
// array, and the run steps exactly as one restored with its keys.
TEST(Checkpoint, CheckpointWithoutOrderKeyRestoresAndStepsIdentically) {
  const fs::path dir = scratch("legacy_order_key");
  const Scene scene = small_scene();
  Simulation a(scene);
  for (int k = 0; k < 37; ++k) a.step(10.0);
  const std::string path = (dir / "c.h5").string();
  write_checkpoint(path, a, RunLoopState{}, SceneSource{kScene, test::slurp(kScene), {}});
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Ldelete(f, "/Particles/order_key", H5P_DEFAULT), 0);
    H5Fclose(f);
  }
  const Checkpoint c = read_checkpoint(path);
  ASSERT_EQ(c.particles.order_key.size(), a.particles().size());
  for (std::size_t i = 0; i < c.particles.size(); ++i) ASSERT_EQ(c.particles.order_key[i], i);
  Simulation b(scene, c.particles, c.state);
  for (int k = 0; k < 150; ++k) ASSERT_EQ(a.step(10.0), b.step(10.0)) << "step " << k;
  const Particles &pa = a.particles(), &pb = b.particles();
  // Every physical field; order_key itself is not kept up in a one-process run
  // (only a decomposed run sorts by it), so the two runs' keys may differ.
#define SPHDISC_EXPECT_FIELD(type, name, ...) \
  if (std::string_view(#name) != "order_key") EXPECT_EQ(pa.name, pb.name) << #name;
  SPHDISC_PARTICLE_FIELDS(SPHDISC_EXPECT_FIELD)
#undef SPHDISC_EXPECT_FIELD
  EXPECT_EQ(a.counts().accreted, b.counts().accreted);
}

// A flipped byte inside a dataset's chunk fails its Fletcher32 checksum on
// read; the message names the file and the dataset.
TEST(Checkpoint, CorruptDatasetIsReportedByName) {
  const fs::path dir = scratch("corrupt");
  Simulation sim(small_scene());
  for (int k = 0; k < 60; ++k) sim.step(10.0);
  const std::string path = (dir / checkpoint_file_name(sim.steps())).string();
  write_checkpoint(path, sim, RunLoopState{}, SceneSource{kScene, test::slurp(kScene), {}});
  haddr_t addr = 0;
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "/Particles/vx", H5P_DEFAULT);
    hsize_t offset[1] = {0}, size = 0;
    unsigned mask = 0;
    const hid_t space = H5Dget_space(d);
    ASSERT_GE(H5Dget_chunk_info(d, space, 0, offset, &mask, &addr, &size), 0);
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
  }
  {
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekg(static_cast<std::streamoff>(addr + 16));
    char byte = 0;
    io.read(&byte, 1);
    byte = static_cast<char>(byte ^ 0x5a);
    io.seekp(static_cast<std::streamoff>(addr + 16));
    io.write(&byte, 1);
  }
  try {
    read_checkpoint(path);
    FAIL() << "a corrupt checkpoint was read";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("/Particles/vx"), std::string::npos) << m;
    EXPECT_NE(m.find("checksum"), std::string::npos) << m;
  }
}

// The test of the issue: SIGKILL at arbitrary moments (pseudo-random delays,
// fixed seed), resume each time, and at the end every snapshot and the
// diagnostics equal those of a run that never stopped.
TEST(Checkpoint, KilledAndResumedRunIsBitwiseIdentical) {
  const fs::path ref = scratch("ref"), run = scratch("killed"), logs = scratch("logs");
  const auto t0 = std::chrono::steady_clock::now();
  auto r = test::run(simulate_args(ref), (logs / "ref").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  // Delays relative to the uninterrupted run's wall time, so that the run is
  // killed a few times wherever it runs (a loaded machine, a sanitizer build).
  const double ref_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::mt19937 rng(20031);
  std::uniform_real_distribution<double> delay(0.05 * ref_s, 0.35 * ref_s);
  // A try killed before it wrote a checkpoint made no progress: its start-up
  // (a sanitizer build's, beside another test) took most of its delay. The
  // delays then grow by half, up to 8 times, so that the run still ends.
  // A run that ended with fewer than two resumes (the reference run was slow
  // beside another test, so the delays were long) is run again from the
  // start with the delays halved, up to three times.
  double stretch = 1.0, scale = 1.0;
  int resumes = 0, kills = 0;
  bool done = false;
  for (int round = 0; round < 4 && (round == 0 || resumes < 2); ++round) {
    if (round > 0) {
      fs::remove_all(run);
      fs::create_directories(run);
      scale *= 0.5;
      stretch = 1.0;
      resumes = kills = 0;
      done = false;
    }
    for (int attempt = 0; attempt < 80 && !done; ++attempt) {
      const auto before = list_checkpoints(run.string());
      const bool can_resume = !before.empty();
      auto args = can_resume ? resume_args(run) : simulate_args(run);
      // Killed before its first checkpoint: start again over what it left.
      if (!can_resume) args.push_back("--overwrite");
      resumes += can_resume;
      const auto child = test::spawn(args, 1, (logs / ("try" + std::to_string(attempt))).string());
      const auto until =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(scale * stretch * delay(rng));
      int rc = -1;
      while (std::chrono::steady_clock::now() < until && !test::exited(child, &rc))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (rc == -1) {
        kill(child.pid, SIGKILL);
        rc = test::wait_for(child);
        ++kills;
        if (rc != 128 + SIGKILL) {  // it finished just before the signal
          ASSERT_EQ(rc, 0) << test::slurp(child.err_file);
          done = true;
        } else if (list_checkpoints(run.string()) == before) {
          stretch = std::min(8.0, 1.5 * stretch);
        }
      } else {
        ASSERT_EQ(rc, 0) << test::slurp(child.err_file);
        done = true;
      }
    }
  }
  ASSERT_TRUE(done);
  EXPECT_GE(kills, 2);
  EXPECT_GE(resumes, 2);
  expect_same_outputs(ref, run);
  for (const auto& e : fs::directory_iterator(run))  // no partial file left under any name
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

// SIGINT and SIGTERM: checkpoint after the current step, exit 128 + signal
// (130, 143); resuming finishes the run identically.
class StopSignal : public ::testing::TestWithParam<int> {};

TEST_P(StopSignal, WritesACheckpointExitsWith128PlusSignalAndResumes) {
  const int sig = GetParam();
  const std::string tag = std::to_string(sig);
  const fs::path ref = scratch("ref_term" + tag), run = scratch("term" + tag), logs = scratch("logs_term" + tag);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run(simulate_args(ref), (logs / "ref").string()).rc, 0);
  const auto ref_time = std::chrono::steady_clock::now() - t0;
  std::vector<std::string> args = simulate_args(run);
  args[args.size() - 3] = "0";  // no wall-clock checkpoints: the one found is SIGTERM's
  args.back() = "0";            // nor interval ones
  const auto child = test::spawn(args, 1, (logs / "term").string());
  std::this_thread::sleep_for(ref_time * 0.3);
  kill(child.pid, sig);
  const int rc = test::wait_for(child);
  if (rc == 0) GTEST_SKIP() << "the run finished before the signal arrived (machine too fast)";
  ASSERT_EQ(rc, 128 + sig) << test::slurp(child.err_file);
  ASSERT_EQ(list_checkpoints(run.string()).size(), 1u);
  EXPECT_NE(test::slurp(child.out_file).find("--resume"), std::string::npos);
  auto args2 = resume_args(run);
  args2[args2.size() - 3] = "0";
  args2.back() = "0";
  const auto r = test::run(args2, (logs / "resume").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  expect_same_outputs(ref, run);
}

INSTANTIATE_TEST_SUITE_P(Checkpoint, StopSignal, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) { return info.param == SIGINT ? "SIGINT" : "SIGTERM"; });

// The newest checkpoint is corrupt: resume says so on stderr, falls back to the
// previous one and still ends bitwise identical.
TEST(Checkpoint, ResumeFallsBackPastACorruptCheckpoint) {
  const fs::path ref = scratch("ref_fb"), run = scratch("fb"), logs = scratch("logs_fb");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run(simulate_args(ref), (logs / "ref").string()).rc, 0);
  const auto ref_time = std::chrono::steady_clock::now() - t0;
  // Interval checkpoints only, and a run stopped by SIGTERM (one more checkpoint).
  std::vector<std::string> args = simulate_args(run);
  args[args.size() - 3] = "0";
  const auto child = test::spawn(args, 1, (logs / "a").string());
  std::this_thread::sleep_for(ref_time * 0.5);
  kill(child.pid, SIGTERM);
  const int rc = test::wait_for(child);
  if (rc == 0) GTEST_SKIP() << "the run finished before SIGTERM arrived";
  ASSERT_EQ(rc, 128 + SIGTERM);
  const auto cks = list_checkpoints(run.string());
  ASSERT_GE(cks.size(), 2u);
  fs::resize_file(cks.front(), fs::file_size(cks.front()) / 2);  // a torn file
  auto args2 = resume_args(run);
  args2[args2.size() - 3] = "0";
  const auto r = test::run(args2, (logs / "b").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("skipped " + cks.front()), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("resuming " + cks[1]), std::string::npos) << r.out;
  expect_same_outputs(ref, run);
}

TEST(Checkpoint, ResumeOfADirectoryWithoutCheckpointsIsBadInput) {
  const fs::path dir = scratch("empty"), logs = scratch("logs_empty");
  const auto r = test::run({SPHDISC_BINARY, "simulate", "--resume", dir.string()}, (logs / "e").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find(dir.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no checkpoint"), std::string::npos) << r.err;
}

// A finished run continued to a later end (--resume DIR --set time.end=T): no
// step before the old end read it, so the outputs are bitwise those of a run
// given the later end from the start.
TEST(Checkpoint, ResumeWithALaterEndTimeContinuesTheSameRun) {
  const fs::path ref = scratch("ref_end"), run = scratch("end"), logs = scratch("logs_end");
  ASSERT_EQ(test::run(simulate_args(ref), (logs / "ref").string()).rc, 0);
  auto args = simulate_args(run);
  args[7] = "time.end=2";  // the run ends half-way, as an earlier run with a shorter end
  const auto a = test::run(args, (logs / "a").string());
  ASSERT_EQ(a.rc, 0) << a.err;
  ASSERT_EQ(test::snapshots_in(run).size(), 2u);  // t = 1, 2
  auto args2 = resume_args(run);
  args2.insert(args2.end(), {"--set", "time.end=4"});
  const auto r = test::run(args2, (logs / "b").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  // Snapshots written before the extension record the end time they were run with; nothing else
  // differs, and the last one, written after it, is the reference's byte for byte.
  const auto a_names = test::snapshots_in(ref), b_names = test::snapshots_in(run);
  ASSERT_EQ(a_names, b_names);
  ASSERT_EQ(a_names.size(), 4u);
  for (const auto& name : a_names)
    EXPECT_EQ(test::h5_difference((ref / name).string(), (run / name).string(), {"Parameters@time.end"}), "")
        << name;
  EXPECT_EQ(test::h5_difference((ref / a_names.back()).string(), (run / a_names.back()).string()), "");
  EXPECT_EQ(test::slurp_without_comments((ref / "diagnostics.csv").string()),
            test::slurp_without_comments((run / "diagnostics.csv").string()));
}

// Any other key, or an end not after the checkpoint, is refused in one line.
TEST(Checkpoint, ResumeRefusesOtherOverridesAndAnEarlierEnd) {
  const fs::path run = scratch("end_bad"), logs = scratch("logs_end_bad");
  auto args = simulate_args(run);
  args[7] = "time.end=0.5";
  ASSERT_EQ(test::run(args, (logs / "a").string()).rc, 0);
  auto other = resume_args(run);
  other.insert(other.end(), {"--set", "sph.alpha=2"});
  const auto r1 = test::run(other, (logs / "b").string());
  EXPECT_EQ(r1.rc, 2);
  EXPECT_NE(r1.err.find("sph.alpha=2"), std::string::npos) << r1.err;
  EXPECT_NE(r1.err.find("only time.end"), std::string::npos) << r1.err;
  auto early = resume_args(run);
  early.insert(early.end(), {"--set", "time.end=0.1"});
  const auto r2 = test::run(early, (logs / "c").string());
  EXPECT_EQ(r2.rc, 2);
  EXPECT_NE(r2.err.find("expected a later end time"), std::string::npos) << r2.err;
  EXPECT_EQ(std::count(r2.err.begin(), r2.err.end(), '\n'), 1) << r2.err;
}
