// Runtime health and outputs that fail cleanly (docs/robustness.md).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <omp.h>

#include "common/process.hpp"
#include "sphdisc/checkpoint.hpp"
#include "sphdisc/health.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {

const std::string kScene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

using test::scratch;

Scene short_scene(std::vector<std::string> extra = {}) {
  // Global steps: the run-health test counts steps (block steps count big steps).
  extra.insert(extra.begin(), {"time.end=2", "time.snapshot_interval=0.5", "time.stepping=\"global\""});
  return load_scene(kScene, extra);
}

std::string diagnostic_name(std::size_t steps) {
  char b[64];
  std::snprintf(b, sizeof b, "diagnostic_%012zu.h5", steps);
  return b;
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// In-process runs on one thread, as the CLI runs here are (OMP_NUM_THREADS=1):
// on a machine shared with other builds, spinning OpenMP threads only slow down.
struct OneThread : ::testing::Environment {
  void SetUp() override { omp_set_num_threads(1); }
};
const auto* const kOneThread = ::testing::AddGlobalTestEnvironment(new OneThread);

}  // namespace

// Every floating-point field of the field list: a NaN (and an Inf) in it is
// found, and the message names the particle's id, the field and the time.
TEST(Health, NonFiniteValueInAnyFieldNamesParticleFieldAndTime) {
  Simulation sim(short_scene());
  for (int k = 0; k < 200; ++k) sim.step(10.0);
  ASSERT_GT(sim.particles().size(), 20u);
  EXPECT_NO_THROW(check_health(sim));
  const std::size_t i = sim.particles().size() / 2;
  const std::string id = "particle id " + std::to_string(sim.particles().id[i]);
  int fields = 0;
#define SPHDISC_TRY_FIELD(type, name, description, ...)                                                 \
  if constexpr (std::is_floating_point_v<type>) {                                             \
    ++fields;                                                                                 \
    for (double bad : {std::nan(""), HUGE_VAL}) {                                             \
      const type saved = sim.particles().name[i];                                             \
      sim.particles().name[i] = bad;                                                          \
      try {                                                                                   \
        check_health(sim);                                                                    \
        ADD_FAILURE() << #name << " = " << bad << " not found";                               \
      } catch (const HealthError& e) {                                                        \
        const std::string m = e.what();                                                       \
        EXPECT_NE(m.find(id), std::string::npos) << m;                                        \
        EXPECT_NE(m.find("field " #name " "), std::string::npos) << m;                        \
        EXPECT_NE(m.find("t = "), std::string::npos) << m;                                    \
        EXPECT_NE(m.find(std::isnan(bad) ? "NaN" : "infinite"), std::string::npos) << m;      \
      }                                                                                       \
      sim.particles().name[i] = saved;                                                        \
    }                                                                                         \
  }
  SPHDISC_PARTICLE_FIELDS(SPHDISC_TRY_FIELD)
#undef SPHDISC_TRY_FIELD
  EXPECT_EQ(fields, 23);  // every floating-point field of SPHDISC_PARTICLE_FIELDS
  EXPECT_NO_THROW(check_health(sim));
}

// In a run: the NaN stops it, a diagnostic snapshot is written beside the
// checkpoints, and the last good checkpoint is kept and still resumes.
TEST(Health, NaNInARunWritesDiagnosticSnapshotAndKeepsCheckpoint) {
  const fs::path out = scratch("nan");
  RunOptions o;
  o.progress = false;
  o.checkpoint_wall_s = 0;
  o.checkpoint_interval = 0.2;
  // Half-way through, after a few interval checkpoints.
  std::size_t poisoned_at = 0;
  o.after_step = [&](Simulation& s) {
    if (!poisoned_at && s.time() >= 1.0 && s.particles().size() > 3) {
      s.particles().vy[3] = std::nan("");
      poisoned_at = s.steps();
    }
  };
  try {
    run_scene(short_scene(), out.string(), o);
    FAIL() << "the NaN was not noticed";
  } catch (const HealthError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("field vy"), std::string::npos) << m;
    EXPECT_NE(m.find("(step " + std::to_string(poisoned_at) + ")"), std::string::npos) << m;
    EXPECT_NE(m.find("diagnostic snapshot " + (out / diagnostic_name(poisoned_at)).string()), std::string::npos) << m;
    EXPECT_NE(m.find("last good checkpoint"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "one line";
  }
  EXPECT_TRUE(fs::exists(out / diagnostic_name(poisoned_at)));
  const auto cks = list_checkpoints(out.string());
  ASSERT_FALSE(cks.empty());
  const Checkpoint c = read_checkpoint(cks.front());
  EXPECT_LT(c.state.steps, poisoned_at);
  for (double v : c.particles.vy) EXPECT_TRUE(std::isfinite(v));
}

TEST(Health, TimeStepBelowFloorStopsTheRun) {
  const fs::path out = scratch("mindt"), logs = scratch("logs_mindt");
  const auto r = test::run({SPHDISC_BINARY, "simulate", kScene, "--out", out.string(), "--quiet",
                            "--set", "time.end=1", "--set", "time.min_dt=0.01"},
                           (logs / "a").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("fell below [time] min_dt = 0.01"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("limited by particle id"), std::string::npos) << r.err;
}

TEST(Health, ParticleCeilingStopsTheRun) {
  const fs::path out = scratch("maxn"), logs = scratch("logs_maxn");
  const auto r = test::run({SPHDISC_BINARY, "simulate", kScene, "--out", out.string(), "--quiet",
                            "--set", "time.end=2", "--set", "sph.max_particles=30"},
                           (logs / "a").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("particles exceed [sph] max_particles = 30"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "diagnostics.csv"));
}

TEST(Health, MemoryEstimateIsPrintedAndATooLargeSceneIsRefused) {
  const fs::path logs = scratch("logs_mem");
  const fs::path out = test::scratch_path("mem_out");
  auto r = test::run({SPHDISC_BINARY, "simulate", kScene, "--out", (out / "small").string(), "--quiet",
                      "--set", "time.end=0.1"},
                     (logs / "ok").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("memory: about"), std::string::npos) << r.out;
  // A 3-D lattice of (1 / (0.0005 / 1.2))^3 = 1.4e10 particles: terabytes.
  r = test::run({SPHDISC_BINARY, "simulate", kScene, "--out", (out / "huge").string(), "--quiet",
                 "--set", "physics.frame=\"none\"", "--set", "injection.enabled=false", "--set",
                 "initial.setup=\"lattice\"", "--set", "sph.h=0.0005"},
                (logs / "huge").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("MemAvailable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(kScene), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "huge")) << "refused before anything is written";
  const MemoryEstimate m = estimate_memory(load_scene(kScene));
  EXPECT_GT(m.particles, 1000u);
  EXPECT_GT(m.bytes, m.particles * Particles::bytes_per_particle());
}

// An output directory that cannot exist (under a regular file; chmod would not
// stop root, which CI runs as): IoError, exit 3, one line naming the path.
TEST(Outputs, UnwritableDirectoryIsAnIoError) {
  const fs::path logs = scratch("logs_io");
  const auto r = test::run({SPHDISC_BINARY, "simulate", kScene, "--out", "/dev/null/out", "--quiet",
                            "--set", "time.end=0.1"},
                           (logs / "a").string());
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("/dev/null/out"), std::string::npos) << r.err;
}

// A disk that fills up mid-run, made real with RLIMIT_FSIZE (writes beyond the
// limit fail with EFBIG, as on a full disk; SIGXFSZ ignored, as a full disk
// sends none): the snapshot that does not fit is a clear IoError naming it, no
// partial file is left under any name, and the earlier outputs are intact.
TEST(Outputs, FullDiskLeavesEarlierOutputsIntact) {
  const fs::path ref = scratch("full_ref"), out = scratch("full"), logs = scratch("logs_full");
  const std::vector<std::string> args = {SPHDISC_BINARY, "simulate", kScene, "--out", ref.string(), "--quiet",
                                         "--set", "time.end=2", "--set", "time.snapshot_interval=0.5",
                                         "--checkpoint-wall", "0"};
  ASSERT_EQ(test::run(args, (logs / "ref").string()).rc, 0);
  // Snapshots grow with the particle count: a limit between the first and the
  // last lets the first be written and not the last.
  const auto first = fs::file_size(ref / "snapshot_000.h5"), last = fs::file_size(ref / "snapshot_003.h5");
  ASSERT_LT(first + 2048, last);
  const rlim_t limit = (first + last) / 2;
  const pid_t pid = fork();
  if (pid == 0) {
    rlimit lim{limit, limit};
    setrlimit(RLIMIT_FSIZE, &lim);
    signal(SIGXFSZ, SIG_IGN);
    setenv("OMP_NUM_THREADS", "1", 1);
    const std::string err = (logs / "a.err").string();
    freopen(err.c_str(), "w", stderr);
    freopen((logs / "a.out").string().c_str(), "w", stdout);
    execl(SPHDISC_BINARY, SPHDISC_BINARY, "simulate", kScene.c_str(), "--out", out.c_str(), "--quiet",
          "--set", "time.end=2", "--set", "time.snapshot_interval=0.5", "--checkpoint-wall", "0",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const std::string err = test::slurp((logs / "a.err").string());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3) << err;
  EXPECT_EQ(lines(err), 1) << err;
  EXPECT_NE(err.find(".h5"), std::string::npos) << err;
  EXPECT_NE(err.find("disk full"), std::string::npos) << err;
  ASSERT_TRUE(fs::exists(out / "snapshot_000.h5"));
  const auto r = test::run({"/usr/bin/h5dump", "-H", (out / "snapshot_000.h5").string()}, (logs / "dump").string());
  EXPECT_EQ(r.rc, 0) << r.err;
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    EXPECT_LE(fs::file_size(e.path()), limit) << e.path();
  }
}
