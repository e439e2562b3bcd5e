// One run spread over processes (docs/performance.md, "Processes"): under
// mpirun, `sphdisc simulate` on 2 and 3 processes writes the snapshots and
// diagnostics of the single-process run bit for bit. No tolerance: every owned
// particle sums the same neighbour terms in the same order as on one process
// (the array kept in the single-process order, the grid laid out from the
// whole run's bounds), the time-step is an all-reduced minimum (exact) and the
// diagnostics' sums are taken on rank 0 over the gathered particles in the
// single-process order. A wrong halo depth, a particle lost or duplicated in a
// migration, a wrong order or a per-process time-step each change the bits.
// Skipped when built without MPI or without mpirun on the PATH.
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/mpi.hpp"
#include "common/process.hpp"
#include "common/scratch.hpp"
#include "robustness/h5_compare.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/scene.hpp"

namespace fs = std::filesystem;

namespace {

using test::scratch;

// `sphdisc simulate ARGS` on np processes (np = 1: plainly, as a user runs it
// without mpirun), one thread each.
test::Result simulate_on(int np, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> cmd;
  if (np > 1)
    // Oversubscribed on a shared machine: waiting processes yield their core
    // (without it each spins in MPI and a run takes three times as long).
    cmd = {test::mpirun_path(), "--allow-run-as-root", "--oversubscribe", "--bind-to", "none",
           "--mca", "mpi_yield_when_idle", "1", "-np", std::to_string(np)};
  cmd.push_back(SPHDISC_BINARY);
  cmd.push_back("simulate");
  cmd.insert(cmd.end(), args.begin(), args.end());
  return test::run(cmd, log.string(), 1);
}

void expect_same_outputs(const fs::path& ref, const fs::path& got, std::size_t snapshots) {
  const auto a = test::snapshots_in(ref), b = test::snapshots_in(got);
  ASSERT_EQ(a.size(), snapshots);
  ASSERT_EQ(a, b);
  for (const auto& name : a) {
    EXPECT_EQ(test::h5_difference((ref / name).string(), (got / name).string()), "") << got / name;
    EXPECT_GT(test::h5_item_count((ref / name).string()), 40u) << name;  // saw the content
  }
  EXPECT_EQ(test::slurp_without_comments((ref / "diagnostics.csv").string()),
            test::slurp_without_comments((got / "diagnostics.csv").string()))
      << got;
}

// SCENE_AND_ARGS (the scene first; an --out is added) on 1, 2 and 3 processes:
// each ends cleanly, a shared one says that its processes share the force
// work, and the 2- and 3-process outputs are the 1-process run's bit for bit.
void expect_shared_runs_are_the_single_process_run(const std::string& label,
                                                   const std::vector<std::string>& scene_and_args,
                                                   std::size_t snapshots) {
  const fs::path logs = scratch(label + "_logs");
  std::vector<fs::path> out;
  for (int np : {1, 2, 3}) {
    out.push_back(scratch(label + "_np" + std::to_string(np)));
    std::vector<std::string> args = scene_and_args;
    args.insert(args.begin() + 1, {"--out", out.back().string()});
    const auto r = simulate_on(np, args, logs / std::to_string(np));
    ASSERT_EQ(r.rc, 0) << r.err;
    if (np > 1)
      EXPECT_NE(r.out.find("decomposition: " + std::to_string(np) + " processes sharing the force work"),
                std::string::npos)
          << r.out;
  }
  expect_same_outputs(out[0], out[1], snapshots);
  expect_same_outputs(out[0], out[2], snapshots);
}

const std::string kSod = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml";
const std::string kDefault = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

// The default scene to t = 2 on global steps, its nozzle widened to 7
// injectors: the stream crosses the Roche lobe (about 340 particles, 1000
// steps), with injection near L1 and accretion at the primary both crossing
// domain boundaries.
std::vector<std::string> default_args(const fs::path& out) {
  return {kDefault, "--out", out.string(), "--quiet", "--checkpoint-wall", "0",
          "--set", "time.stepping=global", "--set", "time.end=2", "--set", "time.snapshot_interval=1",
          "--set", "injection.nozzle_radius=0.015"};
}

}  // namespace

// Sod's tube (400 particles in 1-D, to t = 0.2): the shock and the
// rarefaction cross the domain boundaries.
TEST(Decomposition, SodOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("sod_logs");
  std::vector<fs::path> out;
  for (int np : {1, 2, 3}) {
    out.push_back(scratch("sod_np" + std::to_string(np)));
    const auto r = simulate_on(np, {kSod, "--out", out.back().string(), "--quiet"}, logs / std::to_string(np));
    ASSERT_EQ(r.rc, 0) << r.err;
    if (np > 1) EXPECT_NE(r.out.find("decomposition: " + std::to_string(np) + " processes"), std::string::npos) << r.out;
  }
  expect_same_outputs(out[0], out[1], 1);
  expect_same_outputs(out[0], out[2], 1);
}

// A periodic box in 2-D with the physical viscosity in the step: halos across
// the periodic faces, and three passes deep (density, stress, forces).
TEST(Decomposition, PeriodicViscousShearOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const std::string scene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/shear-decay.toml";
  const fs::path logs = scratch("shear_logs");
  std::vector<fs::path> out;
  for (int np : {1, 2, 3}) {
    out.push_back(scratch("shear_np" + std::to_string(np)));
    const auto r = simulate_on(np, {scene, "--out", out.back().string(), "--quiet", "--set", "time.end=0.05",
                                    "--set", "time.snapshot_interval=0.05"},
                               logs / std::to_string(np));
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  expect_same_outputs(out[0], out[1], 1);
  expect_same_outputs(out[0], out[2], 1);
}

TEST(Decomposition, DefaultSceneOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("default_logs");
  std::vector<fs::path> out;
  for (int np : {1, 2, 3}) {
    out.push_back(scratch("default_np" + std::to_string(np)));
    const auto r = simulate_on(np, default_args(out.back()), logs / std::to_string(np));
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  expect_same_outputs(out[0], out[1], 2);
  expect_same_outputs(out[0], out[2], 2);
}

// A checkpoint holds the particles gathered in the single-process order, so a
// run checkpointed on 2 processes resumes on 3 (or 1) as if never stopped.
TEST(Decomposition, CheckpointOfTwoProcessesResumesOnThree) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("resume_logs"), ref = scratch("resume_ref"), run = scratch("resume_run");
  ASSERT_EQ(simulate_on(1, default_args(ref), logs / "ref").rc, 0);
  auto args = default_args(run);
  args.insert(args.end(), {"--checkpoint-every", "0.75"});  // at t = 0.75 and 1.5
  const auto a = simulate_on(2, args, logs / "np2");
  ASSERT_EQ(a.rc, 0) << a.err;
  // Back to the state of a run stopped after its t = 1.5 checkpoint: the
  // resumed run must write the last snapshot and diagnostics rows again.
  fs::remove(run / "snapshot_001.h5");
  const auto b = simulate_on(3, {"--resume", run.string(), "--quiet", "--checkpoint-wall", "0"}, logs / "np3");
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_NE(b.out.find("at t = 1.5"), std::string::npos) << b.out;
  expect_same_outputs(ref, run, 2);
}

// The default scene as shipped, on block steps with the time-step limiter, to
// t = 2 (about 340 particles, 5 limiter wake-ups): every process holds every
// particle and takes every substep; the densities and forces of each
// substep's active set are cut over the processes and their results sent to
// all, the limiter's signals reduced by a minimum. A pass whose results do not
// reach the other processes, or a lost signal, parts the processes' copies of
// the run (the next cut says so) or changes the bits.
TEST(Decomposition, DefaultSceneOnBlockStepsOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  expect_shared_runs_are_the_single_process_run(
      "block", {kDefault, "--quiet", "--checkpoint-wall", "0", "--set", "time.end=2", "--set", "time.snapshot_interval=1"},
      2);
}

// Shared, the checkpoint rank 0 writes holds the whole run as one process has
// it: the default scene as shipped checkpointed on 2 processes resumes on 3.
TEST(Decomposition, BlockStepCheckpointOfTwoProcessesResumesOnThree) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("block_resume_logs"), ref = scratch("block_resume_ref"),
                 run = scratch("block_resume_run");
  const std::vector<std::string> common = {"--quiet", "--checkpoint-wall", "0", "--set", "time.end=2",
                                           "--set", "time.snapshot_interval=1"};
  auto args = [&](const fs::path& out) {
    std::vector<std::string> a = {kDefault, "--out", out.string()};
    a.insert(a.end(), common.begin(), common.end());
    return a;
  };
  ASSERT_EQ(simulate_on(1, args(ref), logs / "ref").rc, 0);
  auto a = args(run);
  a.insert(a.end(), {"--checkpoint-every", "0.75"});
  const auto two = simulate_on(2, a, logs / "np2");
  ASSERT_EQ(two.rc, 0) << two.err;
  fs::remove(run / "snapshot_001.h5");
  const auto three = simulate_on(3, {"--resume", run.string(), "--quiet", "--checkpoint-wall", "0"}, logs / "np3");
  ASSERT_EQ(three.rc, 0) << three.err;
  EXPECT_NE(three.out.find("at t = 1.5"), std::string::npos) << three.out;
  expect_same_outputs(ref, run, 2);
}

// Adaptive h on domains, global steps: each process iterates h for its own
// particles over a halo of each particle's own reach, the new h reaching the
// halo copies before the stress and forces; the levels' grids are laid out
// from the whole run's figures (smallest h, 90th percentile, each level's
// bounds, count and support). SCENE_AND_ARGS on 1, 2 and 3 processes: the
// decomposition line names that path, and the outputs are the single
// process's bit for bit. Returns how many evaluations the 2-process run
// redid on a deeper halo (an h iteration that gathered beyond its reach) and
// its load imbalance at the end (percent).
namespace {
struct AdaptiveRun {
  long redone = -1;
  double imbalance = -1;
};
AdaptiveRun expect_adaptive_domains_are_the_single_process_run(const std::string& label,
                                                               const std::vector<std::string>& scene_and_args,
                                                               std::size_t snapshots) {
  const fs::path logs = scratch(label + "_logs");
  std::vector<fs::path> out;
  AdaptiveRun two;
  for (int np : {1, 2, 3}) {
    out.push_back(scratch(label + "_np" + std::to_string(np)));
    std::vector<std::string> args = scene_and_args;
    args.insert(args.begin() + 1, {"--out", out.back().string(), "--quiet", "--checkpoint-wall", "0"});
    const auto r = simulate_on(np, args, logs / std::to_string(np));
    EXPECT_EQ(r.rc, 0) << r.err;
    if (np == 1) continue;
    const std::string tag = "adaptive h, each particle's own halo: ";
    const auto at = r.out.find(tag);
    EXPECT_NE(r.out.find("decomposition: " + std::to_string(np) + " processes: per force evaluation"),
              std::string::npos)
        << r.out;
    EXPECT_NE(at, std::string::npos) << r.out;
    const auto load = r.out.find("load imbalance ", at == std::string::npos ? 0 : at);
    if (np == 2 && at != std::string::npos) two.redone = std::atol(r.out.c_str() + at + tag.size());
    if (np == 2 && load != std::string::npos) two.imbalance = std::atof(r.out.c_str() + load + 15);
  }
  expect_same_outputs(out[0], out[1], snapshots);
  expect_same_outputs(out[0], out[2], snapshots);
  return two;
}
}  // namespace

// The viscous ring (adaptive h, the physical viscosity in the step; 2-D,
// spacing 0.03: 1595 particles) to t = 2: three passes deep (density,
// stress, forces), the ring turning through the domain boundaries. Its
// first evaluation grows h from the scene's 0.018 in the flanks (to h_max in
// places): redone at least once. The ring's halves must stay on the two
// processes (rebalanced above 10%; measured 0.0% at the end): a widening
// that made the coarse cells as wide as the run put every particle on one
// process (100%), the answers still bitwise.
TEST(Decomposition, ViscousRingOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const std::string scene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/viscous-ring.toml";
  const AdaptiveRun two = expect_adaptive_domains_are_the_single_process_run(
      "ring", {scene, "--set", "initial.spacing=0.03", "--set", "time.end=2", "--set", "time.snapshots=[1.0]"}, 2);
  EXPECT_GE(two.redone, 1);
  EXPECT_GE(two.imbalance, 0.0);
  EXPECT_LT(two.imbalance, 25.0);
}

// Sod's tube with adaptive h (1-D, 400 particles to t = 0.2: h from 0.015
// down to 0.006 on the right and growing through the rarefaction), the
// periodic viscous shear box with adaptive h (2-D: halos and levels across
// the periodic faces) and the
// default scene's stream with adaptive h as in default_args (3-D, global
// steps, injection near L1 and accretion at the primary): every injection
// puts particles of the scene's h = 0.01 where theirs is about twice that,
// each a first gather beyond its reach until the first injection's figure
// widens the later ones', so the 2-process run redoes evaluations.
TEST(Decomposition, AdaptiveSodShearAndStreamOnTwoAndThreeProcessesAreTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const std::string adaptive = "sph.smoothing=\"adaptive\"";
  expect_adaptive_domains_are_the_single_process_run("adaptive_sod", {kSod, "--set", adaptive}, 1);
  expect_adaptive_domains_are_the_single_process_run(
      "adaptive_shear",
      {std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/shear-decay.toml", "--set", adaptive, "--set",
       "time.end=0.05", "--set", "time.snapshot_interval=0.05"},
      1);
  std::vector<std::string> stream = default_args("");
  stream.erase(stream.begin() + 1, stream.begin() + 6);  // the --out, --quiet and --checkpoint-wall added again
  stream.insert(stream.end(), {"--set", adaptive});
  EXPECT_GE(expect_adaptive_domains_are_the_single_process_run("adaptive_stream", stream, 2).redone, 1);
}

// The split viscosity ([viscosity] integrator = "rkl2"): each stage of the
// super-step's stress and viscous-rate passes cut over the processes, their
// results sent to all before the next stage reads them. The shear box to
// t = 0.5 (periodic, fixed h, global steps up to 0.3 h / c_s = 0.19, 13
// explicit viscous steps: up to 5 stages per half-step) and the viscous ring
// (adaptive h, spacing 0.03) to t = 1 on block steps. A stage whose stress or
// rates do not reach the other processes changes the bits.
TEST(Decomposition, SplitViscosityOnTwoAndThreeProcessesIsTheSingleProcessRun) {
  SKIP_WITHOUT_MPI();
  const std::string dir = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/";
  const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
      {"shear-decay",
       {"--set", "time.max_dt=0.2", "--set", "time.end=0.5", "--set", "time.snapshot_interval=0.25", "--set",
        "time.diagnostics_interval=0.25"}},
      {"viscous-ring",
       {"--set", "initial.spacing=0.03", "--set", "time.stepping=block", "--set", "time.end=1", "--set",
        "time.snapshots=[0.5]"}}};
  for (const auto& [name, extra] : runs) {
    std::vector<std::string> args = {dir + name + ".toml", "--quiet", "--checkpoint-wall", "0", "--set",
                                     "viscosity.integrator=\"rkl2\""};
    args.insert(args.end(), extra.begin(), extra.end());
    expect_shared_runs_are_the_single_process_run("rkl2_" + name, args, 2);
  }
}

namespace {
// The largest difference of positions and of velocities between the same
// particles (by id) of two snapshots; `same_order`: whether they hold them
// in the same order.
struct Apart {
  double x = 0, v = 0;
  bool same_order = false;
};
Apart apart(const fs::path& a, const fs::path& b) {
  const auto s = sphdisc::observe::read_snapshot(a.string()), t = sphdisc::observe::read_snapshot(b.string());
  Apart d;
  d.same_order = s.id == t.id;
  auto by_id = [](const std::vector<std::uint64_t>& id) {
    std::vector<std::size_t> k(id.size());
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = i;
    std::sort(k.begin(), k.end(), [&](std::size_t a, std::size_t b) { return id[a] < id[b]; });
    return k;
  };
  const auto ks = by_id(s.id), kt = by_id(t.id);
  if (ks.size() != kt.size()) return {HUGE_VAL, HUGE_VAL, false};
  for (std::size_t n = 0; n < ks.size(); ++n) {
    const std::size_t i = ks[n], j = kt[n];
    if (s.id[i] != t.id[j]) return {HUGE_VAL, HUGE_VAL, false};
    d.x = std::max({d.x, std::abs(s.x[i] - t.x[j]), std::abs(s.y[i] - t.y[j]), std::abs(s.z[i] - t.z[j])});
    d.v = std::max({d.v, std::abs(s.vx[i] - t.vx[j]), std::abs(s.vy[i] - t.vy[j]), std::abs(s.vz[i] - t.vz[j])});
  }
  return d;
}
}  // namespace

// Block steps on domains ([time] block_domains): each process holds its own
// particles and imports each substep's ghosts. The default scene as shipped
// to t = 2 (about 340 particles, 5 limiter wake-ups, injection and ejection)
// on 2 and 3 processes against 1. Not bit for bit: each process bins its own
// particles and the ghosts in its own grids, so a density or force sums the
// same pairs in another order, and the last-bit differences grow through the
// run. The reference for how far they may grow: one-process runs whose
// injected stream's speed or temperature is moved by one ulp, up and down (an
// input no measurement fixes to its last bit). A domain run is within
// round-off of one process where it is no further from it than those runs
// are: at most 10 times the largest of their four differences (a margin
// over one sample's luck; and the reference within [1e-14, 1e-5]: round-off
// grown, neither nothing nor dynamics, which moves particles by a fair part
// of h = 0.01, a thousand times the upper end). The differences are set by
// rare particles whose step flips, so one perturbation is a poor reference:
// at t = 2 the arrays reordered every 1, 3, 5, 7 or 11 big steps instead of 25
// moved positions by 9e-14 to 2e-10, the one-ulp runs by 1e-11 to 1.3e-9, the
// domain runs by 2.6e-12 (2 and 3 processes). With a lone particle's step
// bounded by C h / |v| (a particle gaining or losing its last neighbour
// changes its step several-fold) the one-ulp runs moved by 2.3e-9 to 7.6e-7,
// and the domain runs by 1.6e-9. Every discrete outcome must be
// the single process's: which particles exist (ids, order), the injected,
// accreted and ejected counts and the wake-ups at every diagnostics row.
// Tried: with the limiter's signals not returned to their owners, 3 wake-ups
// instead of 5 and positions 0.08 apart at t = 2; with the ghosts' densities
// not refreshed, the run ends on a NaN at t = 0.75.
// The 2-process run checkpoints at t = 0.75 and 1.5, and its t = 1.5
// checkpoint (the particles gathered in the single-process order) resumed on
// 3 processes is held to the same bounds: the resumed run is the 2-process
// run to t = 1.5 and a 3-process one after, each another summation order of
// the same computation, so its differences are of the same round-off.
TEST(Decomposition, DefaultSceneOnBlockDomainsIsTheSingleProcessRunToRoundOff) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("domains_logs");
  auto args = [&](const fs::path& out, const std::string& extra) {
    return std::vector<std::string>{kDefault, "--out", out.string(), "--quiet", "--checkpoint-wall", "0",
                                    "--set", "time.end=2", "--set", "time.snapshot_interval=1", "--set", extra};
  };
  const fs::path one = scratch("domains_np1");
  ASSERT_EQ(simulate_on(1, args(one, "time.block_domains=true"), logs / "1").rc, 0);
  const sphdisc::Scene scene = sphdisc::load_scene(kDefault);
  Apart ref;
  int k = 0;
  for (const auto& [key, value] : {std::pair<std::string, double>{"velocity_kms", scene.injection_velocity_kms},
                                   {"temperature_K", scene.injection_temperature_K}})
    for (double toward : {0.0, HUGE_VAL}) {
      char set[96];
      std::snprintf(set, sizeof set, "injection.%s=%.17g", key.c_str(), std::nextafter(value, toward));
      const fs::path moved = scratch("domains_ulp" + std::to_string(k++));
      ASSERT_EQ(simulate_on(1, args(moved, set), logs / moved.filename()).rc, 0) << set;
      const Apart d = apart(one / "snapshot_001.h5", moved / "snapshot_001.h5");
      std::printf("block domains: one process, %s: positions %.2e, velocities %.2e apart\n", set, d.x, d.v);
      ASSERT_TRUE(d.same_order) << set;
      ref.x = std::max(ref.x, d.x);
      ref.v = std::max(ref.v, d.v);
    }
  EXPECT_GT(ref.x, 1e-14);
  EXPECT_LT(ref.x, 1e-5);
  const auto rows = test::read_csv_numbers(one / "diagnostics.csv");
  ASSERT_GT(rows.size(), 10u);
  // Every outcome of the run in OUT against one process's.
  auto expect_round_off = [&](const fs::path& out, const std::string& what) {
    for (const char* snap : {"snapshot_000.h5", "snapshot_001.h5"}) {
      const Apart d = apart(one / snap, out / snap);
      std::printf("block domains, %s, %s: positions %.2e, velocities %.2e from one process\n", what.c_str(), snap, d.x,
                  d.v);
      EXPECT_TRUE(d.same_order) << what << ", " << snap;
      EXPECT_LE(d.x, 10 * ref.x) << what << ", " << snap;
      EXPECT_LE(d.v, 10 * ref.v) << what << ", " << snap;
    }
    const auto got = test::read_csv_numbers(out / "diagnostics.csv");
    ASSERT_EQ(got.size(), rows.size()) << what;
    // time, particles, injected, accreted, ejected; limiter_wakeups last.
    for (std::size_t k = 0; k < rows.size(); ++k) {
      for (std::size_t c : {0, 1, 2, 3, 4}) EXPECT_EQ(got[k][c], rows[k][c]) << what << ": row " << k << " column " << c;
      EXPECT_EQ(got[k].back(), rows[k].back()) << what << ": row " << k << ": wake-ups";
    }
  };
  for (int np : {2, 3}) {
    const fs::path out = scratch("domains_np" + std::to_string(np));
    auto a = args(out, "time.block_domains=true");
    if (np == 2) a.insert(a.end(), {"--checkpoint-every", "0.75"});  // at t = 0.75 and 1.5
    const auto r = simulate_on(np, a, logs / std::to_string(np));
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("decomposition: " + std::to_string(np) + " processes: per force evaluation"),
              std::string::npos)
        << r.out;
    expect_round_off(out, std::to_string(np) + " processes");
  }
  // Back to the state of the 2-process run stopped after its t = 1.5
  // checkpoint, then on to t = 2 on 3 processes.
  const fs::path two = test::scratch_path("domains_np2");
  fs::remove(two / "snapshot_001.h5");
  const auto b = simulate_on(3, {"--resume", two.string(), "--quiet", "--checkpoint-wall", "0"}, logs / "resumed");
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_NE(b.out.find("at t = 1.5"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("decomposition: 3 processes: per force evaluation"), std::string::npos) << b.out;
  expect_round_off(two, "2 processes resumed on 3 at t = 1.5");
}

// One process killed (SIGKILL, no chance to clean up): mpirun ends the others
// (no hang), and the run resumes from its last checkpoint on another process
// count to the uninterrupted run's outputs.
TEST(Decomposition, KilledProcessEndsTheRunWhichResumesOnAnotherCount) {
  SKIP_WITHOUT_MPI();
  const fs::path logs = scratch("kill_logs"), ref = scratch("kill_ref"), run = scratch("kill_run");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(simulate_on(2, default_args(ref), logs / "ref").rc, 0);
  const auto ref_time = std::chrono::steady_clock::now() - t0;
  auto args = default_args(run);
  args.insert(args.end(), {"--checkpoint-every", "0.25"});
  std::vector<std::string> cmd = {test::mpirun_path(), "--allow-run-as-root", "--oversubscribe", "--bind-to", "none",
                                  "--mca", "mpi_yield_when_idle", "1", "-np", "2", SPHDISC_BINARY, "simulate"};
  cmd.insert(cmd.end(), args.begin(), args.end());
  const auto child = test::spawn(cmd, 1, (logs / "killed").string());
  // Killed as soon as its first checkpoint is in place (written under a
  // temporary name and renamed whole), whatever the machine's load: a fixed
  // delay either missed the checkpoint or the run's end under ctest -j2.
  const auto has_checkpoint = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run, ec))
      if (e.path().filename().string().rfind("checkpoint_", 0) == 0 &&
          e.path().filename().string().find(".tmp.") == std::string::npos)
        return true;
    return false;
  };
  int rc = 0;
  const auto started = std::chrono::steady_clock::now();
  while (!has_checkpoint() && !test::exited(child, &rc) &&
         std::chrono::steady_clock::now() - started < ref_time * 20 + std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // Rank 1 (not the writer), by its pid among this mpirun's children.
  const auto ranks = test::ranks_of(child.pid);
  if (test::exited(child, &rc) || ranks.size() != 2) GTEST_SKIP() << "the run finished before its first checkpoint was seen";
  kill(ranks.at(1), SIGKILL);
  const auto killed_at = std::chrono::steady_clock::now();
  while (!test::exited(child, &rc)) {
    if (std::chrono::steady_clock::now() - killed_at > std::chrono::seconds(60)) {
      kill(child.pid, SIGKILL);
      kill(ranks.at(0), SIGKILL);
      test::wait_for(child);
      FAIL() << "mpirun still ran 60 s after rank 1 was killed";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NE(rc, 0);
  // Ended cleanly: no rank outlives the launcher (and a checkpoint is
  // renamed into place once written, so the resume below reads a whole one).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (const auto& [r, pid] : ranks) EXPECT_FALSE(test::alive(pid)) << "rank " << r << " outlived mpirun";
  bool checkpointed = false;
  for (const auto& e : fs::directory_iterator(run))
    checkpointed = checkpointed || e.path().filename().string().rfind("checkpoint_", 0) == 0;
  ASSERT_TRUE(checkpointed) << "no checkpoint in " << run;
  const auto b = simulate_on(3, {"--resume", run.string(), "--quiet", "--checkpoint-wall", "0"}, logs / "np3");
  ASSERT_EQ(b.rc, 0) << b.err;
  expect_same_outputs(ref, run, 2);
}
