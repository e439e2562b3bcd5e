// Output folders and files: one writer at a time, and no run's results
// replaced or mixed without --overwrite (docs/robustness.md "Output folders").
//
// Everything runs the real sphdisc binary. A "holder" is either a real
// simulate run frozen with SIGSTOP once it holds its lock (so that the test
// does not race a run that might finish first), or this test process itself
// holding the lock file with flock(2) as sphdisc does; a recorded run is made
// by a real command, or written as a run.json by hand to refuse commands
// whose real runs would take too long (tradeoff, stability, pipeline).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const std::string kBin = SPHDISC_BINARY;
const std::string kSod = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/sod.toml";
const std::string kDefault = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

using test::scratch;

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }
bool has(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

json record(const fs::path& dir) { return json::parse(test::slurp((dir / "run.json").string())); }

// The Sod tube, short (a few tenths of a second of one core): snapshots 000-002.
std::vector<std::string> sod(const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {kBin, "simulate", kSod, "--out", out.string(), "--quiet", "--set", "time.end=0.025",
                                "--set", "time.snapshot_interval=0.01", "--checkpoint-wall", "0"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}
// The tube to its own end, t = 0.2, checkpointing often: caught running,
// frozen, then killed or let go.
std::vector<std::string> long_sod(const fs::path& out) {
  return sod(out, {"--set", "time.end=0.2", "--set", "time.snapshot_interval=0.05", "--checkpoint-every", "0.002"});
}

bool has_checkpoint(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), e; !ec && it != e; it.increment(ec))
    if (const std::string n = it->path().filename().string();  // a final name, not a temporary
        n.rfind("checkpoint_", 0) == 0 && n.size() > 3 && n.compare(n.size() - 3, 3, ".h5") == 0)
      return true;
  return false;
}

// Waits until `child` holds the lock (its pid in the lock file) and, with
// `checkpoint`, has written a checkpoint; then freezes it with SIGSTOP.
void stop_when_holding(const test::Child& child, const fs::path& lock, bool checkpoint) {
  const std::string want = "pid=" + std::to_string(child.pid) + "\n";
  for (int i = 0; i < 20000; ++i) {
    const bool holding = test::slurp(lock.string()).rfind(want, 0) == 0;
    if (holding && (!checkpoint || has_checkpoint(lock.parent_path()))) {
      kill(child.pid, SIGSTOP);
      return;
    }
    int rc = 0;
    ASSERT_FALSE(test::exited(child, &rc)) << "exited early with " << rc << ": "
                                                    << test::slurp(child.err_file);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  FAIL() << "the run never took its lock " << lock;
}

void kill_and_reap(const test::Child& child) {
  kill(child.pid, SIGKILL);
  EXPECT_EQ(test::wait_for(child), 128 + SIGKILL);
}

// This process holds `lock` as sphdisc does (flock, its pid in the file).
struct HeldLock {
  int fd = -1;
  explicit HeldLock(const fs::path& lock) {
    fs::create_directories(lock.parent_path());
    fd = open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    EXPECT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
    const std::string t = "pid=" + std::to_string(getpid()) + "\nhost=here\ncommand=test\nstarted=2026-01-01T00:00:00Z\n";
    EXPECT_EQ(ftruncate(fd, 0), 0);
    EXPECT_EQ(pwrite(fd, t.data(), t.size(), 0), static_cast<ssize_t>(t.size()));
  }
  ~HeldLock() { close(fd); }
};

// A finished run recorded by hand, for the commands too slow to run here.
void fake_finished_run(const fs::path& dir, const std::string& command) {
  fs::create_directories(dir);
  std::ofstream(dir / "run.json") << json{{"run_id", "20260101T000000Z-1-abcd"}, {"command", command},
                                          {"input", "old-scene.toml"}, {"status", "finished"},
                                          {"started", "2026-01-01T00:00:00Z"}, {"finished", "2026-01-01T01:00:00Z"}}
                                         .dump();
  std::ofstream(dir / "result.csv") << "old\n";
}

std::string h5_parameter(const fs::path& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t a = H5Aopen_by_name(f, "/Parameters", name, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  std::string v(H5Tget_size(t), '\0');
  const hid_t mt = H5Tcopy(t);
  H5Aread(a, mt, v.data());
  H5Tclose(mt);
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);
  return v.substr(0, v.find('\0'));
}

// A snapshot, trailed spectra and a map from real runs, made once.
struct Inputs {
  fs::path snapshot, trailed, map;
};
const Inputs& inputs() {
  static const Inputs in = [] {
    const fs::path d = scratch("inputs");
    auto r = test::run({kBin, "simulate", kDefault, "--out", (d / "sim").string(), "--quiet", "--set",
                                 "time.end=1.5", "--checkpoint-wall", "0"},
                                (d / "sim").string());
    EXPECT_EQ(r.rc, 0) << r.err;
    r = test::run({kBin, "observe", (d / "sim" / "snapshot_000.h5").string(), "--out", (d / "obs").string(),
                            "--bins", "32", "--n-phases", "8", "--products", "trailed_spectra,doppler_map"},
                           (d / "obs").string());
    EXPECT_EQ(r.rc, 0) << r.err;
    return Inputs{d / "sim" / "snapshot_000.h5", d / "obs" / "trailed_spectra.fits", d / "obs" / "doppler_map.fits"};
  }();
  return in;
}

// ---- simulate: the whole story --------------------------------------------

TEST(OutputLock, SecondWriterIsRefusedWhileTheFirstRunsAndAStaleLockIsTakenOver) {
  const fs::path dir = scratch("concurrent") / "out", logs = scratch("concurrent_logs");
  const auto a = test::spawn(long_sod(dir), 1, (logs / "a").string());
  stop_when_holding(a, dir / ".sphdisc.lock", true);
  // A second simulate, another scene value, the same folder: refused at once.
  auto b = test::run(sod(dir, {"--set", "sph.h=0.02"}), (logs / "b").string());
  EXPECT_EQ(b.rc, 3) << b.err;
  EXPECT_EQ(lines(b.err), 1) << b.err;
  EXPECT_TRUE(has(b.err, dir.string() + ": in use by sphdisc simulate (pid " + std::to_string(a.pid))) << b.err;
  // --overwrite does not break a lock, and --resume takes it like any writer.
  b = test::run(sod(dir, {"--overwrite"}), (logs / "b2").string());
  EXPECT_EQ(b.rc, 3) << b.err;
  EXPECT_TRUE(has(b.err, "in use")) << b.err;
  b = test::run({kBin, "simulate", "--resume", dir.string(), "--quiet"}, (logs / "b3").string());
  EXPECT_EQ(b.rc, 3) << b.err;
  EXPECT_EQ(lines(b.err), 1) << b.err;
  EXPECT_TRUE(has(b.err, "in use by sphdisc simulate (pid " + std::to_string(a.pid))) << b.err;
  // Other commands too.
  b = test::run({kBin, "observe", inputs().snapshot.string(), "--out", dir.string()}, (logs / "b4").string());
  EXPECT_EQ(b.rc, 3) << b.err;
  EXPECT_TRUE(has(b.err, "in use by sphdisc simulate")) << b.err;
  const std::string id = record(dir)["run_id"];

  // kill -9: the kernel drops the flock. The folder holds an unfinished run:
  // a new run is refused (naming it and the way on), --resume takes over.
  kill_and_reap(a);
  b = test::run(sod(dir), (logs / "c").string());
  EXPECT_EQ(b.rc, 3) << b.err;
  EXPECT_EQ(lines(b.err), 1) << b.err;
  for (const std::string& w : std::vector<std::string>{dir.string() + ": holds the outputs of run " + id, "sphdisc simulate of " + kSod,
                               "ended without finishing", "--resume " + dir.string(), "--overwrite"})
    EXPECT_TRUE(has(b.err, w)) << w << " in: " << b.err;
}

TEST(OutputLock, ResumeTakesOverTheLockOfAKilledRunAndKeepsItsRunId) {
  const fs::path dir = scratch("stale") / "out", logs = scratch("stale_logs");
  // Killed after its first checkpoint.
  const auto a = test::spawn(long_sod(dir), 1, (logs / "a").string());
  stop_when_holding(a, dir / ".sphdisc.lock", true);
  kill_and_reap(a);
  const std::string id = record(dir)["run_id"];
  EXPECT_EQ(record(dir)["status"], "running");  // as the killed process left it
  const auto r = test::run({kBin, "simulate", "--resume", dir.string(), "--quiet", "--checkpoint-wall", "0"},
                                    (logs / "b").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  const json m = record(dir);
  EXPECT_EQ(m["run_id"], id);
  EXPECT_EQ(m["status"], "finished");
  EXPECT_EQ(m["resumed"].size(), 1u);
  EXPECT_EQ(h5_parameter(dir / "snapshot_003.h5", "run_id"), id);  // written after the resume
  // Finished now: a new run is refused without --resume on offer.
  const auto c = test::run(sod(dir), (logs / "c").string());
  EXPECT_EQ(c.rc, 3) << c.err;
  EXPECT_TRUE(has(c.err, "finished")) << c.err;
  EXPECT_FALSE(has(c.err, "--resume")) << c.err;
}

TEST(OutputLock, TwoWritersStartedTogetherOneWinsEitherOrder) {
  const fs::path logs = scratch("race_logs");
  for (int round = 0; round < 2; ++round) {
    const fs::path dir = scratch("race" + std::to_string(round)) / "out";
    // Round 0 starts A first, round 1 B first; whichever takes the lock runs.
    auto a_args = sod(dir), b_args = sod(dir, {"--set", "sph.h=0.02"});
    if (round) std::swap(a_args, b_args);
    const auto a = test::spawn(a_args, 1, (logs / ("a" + std::to_string(round))).string());
    const auto b = test::spawn(b_args, 1, (logs / ("b" + std::to_string(round))).string());
    const int ra = test::wait_for(a), rb = test::wait_for(b);
    const std::string ea = test::slurp(a.err_file), eb = test::slurp(b.err_file);
    // One exits 0; the other is refused (in use, or, if it came after the
    // winner finished, because the folder holds the winner's run).
    ASSERT_TRUE((ra == 0 && rb == 3) || (ra == 3 && rb == 0)) << ra << " " << ea << " | " << rb << " " << eb;
    const std::string& loser = ra == 3 ? ea : eb;
    EXPECT_EQ(lines(loser), 1) << loser;
    EXPECT_TRUE(has(loser, "in use by sphdisc simulate") || has(loser, "holds the outputs of run")) << loser;
    // The folder holds one run's outputs: the winner's record, its h in every snapshot.
    const json m = record(dir);
    EXPECT_EQ(m["status"], "finished");
    const std::string winner_h = ((ra == 0) == (round == 0)) ? "0.015" : "0.02";
    for (const char* s : {"snapshot_000.h5", "snapshot_001.h5", "snapshot_002.h5"}) {
      EXPECT_EQ(h5_parameter(dir / s, "run_id"), m["run_id"].get<std::string>()) << s;
      EXPECT_EQ(h5_parameter(dir / s, "sph.h").substr(0, winner_h.size()), winner_h) << s;
    }
  }
}

TEST(OutputLock, OverwriteRefusedThenReplacesTheRunAsAWhole) {
  const fs::path dir = scratch("overwrite") / "out", logs = scratch("overwrite_logs");
  ASSERT_EQ(test::run(sod(dir), (logs / "a").string()).rc, 0);
  const std::string first = record(dir)["run_id"];
  EXPECT_EQ(test::slurp((dir / "diagnostics.csv").string()).rfind("# sphdisc run " + first + "\n", 0), 0u);
  const auto before = test::slurp((dir / "diagnostics.csv").string());

  // The previous command again: refused, nothing touched.
  auto r = test::run(sod(dir, {"--set", "time.end=0.01"}), (logs / "b").string());
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  for (const std::string& w : std::vector<std::string>{"holds the outputs of run " + first, "sphdisc simulate of " + kSod, "started ",
                               "finished ", "--overwrite", "another --out"})
    EXPECT_TRUE(has(r.err, w)) << w << " in: " << r.err;
  EXPECT_EQ(test::slurp((dir / "diagnostics.csv").string()), before);

  // --overwrite: a shorter run (snapshot 000 only); the longer run's later ones must not survive.
  ASSERT_TRUE(fs::exists(dir / "snapshot_002.h5"));
  r = test::run(sod(dir, {"--set", "time.end=0.01", "--overwrite"}), (logs / "c").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string second = record(dir)["run_id"];
  EXPECT_NE(second, first);
  EXPECT_EQ(record(dir)["status"], "finished");
  EXPECT_FALSE(fs::exists(dir / "snapshot_001.h5"));
  EXPECT_FALSE(fs::exists(dir / "snapshot_002.h5"));
  EXPECT_EQ(h5_parameter(dir / "snapshot_000.h5", "run_id"), second);
  EXPECT_EQ(test::slurp((dir / "diagnostics.csv").string()).rfind("# sphdisc run " + second + "\n", 0), 0u);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().rfind(".replaced-", 0), std::string::npos) << e.path();
}

TEST(OutputLock, OverwriteThatFailsBeforeWritingPutsTheOldRunBack) {
  const fs::path dir = scratch("restore") / "out", logs = scratch("restore_logs");
  ASSERT_EQ(test::run(sod(dir), (logs / "a").string()).rc, 0);
  const auto before = test::slurp((dir / "run.json").string());
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  // observe --overwrite of a snapshot that is not there: claimed, then bad input.
  const auto r = test::run({kBin, "observe", (dir / "none.h5").string(), "--out", dir.string(), "--overwrite"},
                                    (logs / "b").string());
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  std::set<std::string> after;
  for (const auto& e : fs::directory_iterator(dir)) after.insert(e.path().filename().string());
  EXPECT_EQ(after, names);
  EXPECT_EQ(test::slurp((dir / "run.json").string()), before);
}

TEST(OutputLock, FilesNoRunRecordedAreNeverReplaced) {
  const fs::path dir = scratch("foreign"), logs = scratch("foreign_logs");
  std::ofstream(dir / "notes.txt") << "mine\n";
  for (const bool overwrite : {false, true}) {
    const auto r = test::run(sod(dir, overwrite ? std::vector<std::string>{"--overwrite"} : std::vector<std::string>{}),
                                      (logs / "a").string());
    EXPECT_EQ(r.rc, 3) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_TRUE(has(r.err, "no sphdisc run recorded (e.g. notes.txt)")) << r.err;
  }
  EXPECT_EQ(test::slurp((dir / "notes.txt").string()), "mine\n");
  EXPECT_FALSE(fs::exists(dir / "run.json"));
}

// ---- every other command that writes --------------------------------------

struct Command {
  std::string name;
  std::function<std::vector<std::string>(const fs::path& out)> args;
  bool folder = true;       // false: --out names a file
  bool run_it = true;       // fast enough to run for real here
  bool names_run = true;    // the output itself records the run (GADGET binary has no room)
};

std::vector<Command> commands() {
  return {
      {"observe", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "observe", inputs().snapshot.string(), "--out", o.string(), "--bins", "32",
                                         "--n-phases", "8", "--products", "trailed_spectra,line_profiles"}; }},
      {"tomogram", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "tomogram", inputs().trailed.string(), "--out", o.string()}; }, false},
      {"export", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "export", inputs().snapshot.string(), "--format", "gadget", "--out",
                                         o.string()}; }, false, true, false},
      {"fit", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "fit", inputs().snapshot.string(), inputs().trailed.string(), "--free",
                                         "gamma=-100:100", "--inclination", "60", "--bootstrap", "0", "--out",
                                         o.string()}; }},
      {"compare", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "compare", inputs().map.string(), inputs().map.string(), "--out", o.string()}; }},
      {"structure", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "structure", inputs().snapshot.string(), "--out", o.string(),
                                         "--no-particle-files"}; }},
      {"pipeline", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "pipeline", kDefault, "--out", o.string(), "--quiet"}; }, true, false},
      {"tradeoff", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "tradeoff", kDefault, "--out", o.string(), "--quiet"}; }, true, false},
      {"stability", [](const fs::path& o) {
         return std::vector<std::string>{kBin, "stability", kDefault, "--out", o.string(), "--fast"}; }, true, false},
  };
}

class EachCommand : public ::testing::TestWithParam<Command> {};

TEST_P(EachCommand, RefusedWhileLockedAndOverAnotherRunOverwriteAccepted) {
  const Command& c = GetParam();
  const fs::path base = scratch("cmd_" + c.name), logs = scratch("cmd_logs_" + c.name);
  const fs::path out = base / (c.folder ? "out" : "map.fits");
  const fs::path lock = c.folder ? out / ".sphdisc.lock" : base / ".map.fits.lock";
  {
    // Locked by another process (this one): refused, exit 3, naming its pid.
    HeldLock held(lock);
    const auto r = test::run(c.args(out), (logs / "locked").string());
    EXPECT_EQ(r.rc, 3) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_TRUE(has(r.err, out.string() + ": in use by sphdisc test (pid " + std::to_string(getpid()))) << r.err;
    EXPECT_FALSE(fs::exists(out / "run.json"));
  }
  if (!c.run_it) {
    // A run recorded there: refused before any work, naming it.
    fake_finished_run(out, c.name);
    const auto r = test::run(c.args(out), (logs / "recorded").string());
    EXPECT_EQ(r.rc, 3) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    for (const std::string& w : std::vector<std::string>{"holds the outputs of run 20260101T000000Z-1-abcd", "sphdisc " + c.name + " of old-scene.toml",
                                 "finished 2026-01-01 01:00:00 UTC", "--overwrite"})
      EXPECT_TRUE(has(r.err, w)) << w << " in: " << r.err;
    EXPECT_EQ(test::slurp((out / "result.csv").string()), "old\n");
    return;
  }
  // Free: runs. Again: refused, output untouched. --overwrite: replaced.
  auto r = test::run(c.args(out), (logs / "first").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  const fs::path product = c.folder ? out / "run.json" : out;
  const auto before = test::slurp(product.string());
  r = test::run(c.args(out), (logs / "again").string());
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_TRUE(has(r.err, c.folder ? "holds the outputs of run " : "exists (written by run ")) << r.err;
  EXPECT_TRUE(has(r.err, "sphdisc " + c.name + " of ")) << r.err;
  EXPECT_TRUE(has(r.err, "--overwrite")) << r.err;
  EXPECT_EQ(test::slurp(product.string()), before);
  auto args = c.args(out);
  args.push_back("--overwrite");
  r = test::run(args, (logs / "overwrite").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  if (c.names_run) EXPECT_NE(test::slurp(product.string()), before);
}

INSTANTIATE_TEST_SUITE_P(All, EachCommand, ::testing::ValuesIn(commands()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
