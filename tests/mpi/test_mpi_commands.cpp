// The subcommands under mpirun (docs/robustness.md "Under mpirun"): a command
// whose work does not spread runs on rank 0 and writes what the serial call
// writes; a bad input gives one error line and exit code 2, never a hang; a
// process killed with SIGKILL ends the whole job within seconds with a
// non-zero code; tradeoff and stability share their runs out over the
// processes and write the serial table. Skipped when built without MPI or when
// mpirun is missing (but the Ensemble tests, of the one-process ensemble).
#include <gtest/gtest.h>
#include <signal.h>

#include <bit>
#include <chrono>
#include <limits>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "common/mpi.hpp"
#include "common/process.hpp"
#include "observe/observe_builders.hpp"
#include "sphdisc/ensemble.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/processes.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kScene = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml";

// The launcher as the README gives it: root in CI containers, more processes
// than cores on small machines, no binding (each process may run OpenMP
// threads), and -q so that Open MPI adds no notices to sphdisc's own lines.
const std::vector<std::string> kFlags = {"--allow-run-as-root", "--oversubscribe", "--bind-to", "none", "-q"};

std::string mpirun(int np, const std::string& args) {
  std::string cmd = test::mpirun_path();
  for (const auto& f : kFlags) cmd += " " + f;
  return cmd + " -np " + std::to_string(np) + " " + SPHDISC_BINARY + " " + args;
}


int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// A CSV's text without comment lines and without the named columns (a quoted
// cell holds no comma in the tables compared here).
std::string csv_without(const fs::path& file, const std::vector<std::string>& drop) {
  std::istringstream in(test::slurp_without_comments(file.string()));
  std::string line, out;
  std::vector<bool> keep;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (keep.empty())
      for (const auto& c : cells) keep.push_back(std::find(drop.begin(), drop.end(), c) == drop.end());
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (i >= keep.size() || keep[i]) out += cells[i] + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

// What travels between processes: doubles bit for bit (negative zero, NaN
// payloads, subnormals, the extremes), integers, strings with NULs, arrays,
// read back in order; a record read past its end is an error, not garbage.
TEST(Ensemble, RecordsRoundTripBitForBit) {
  const std::vector<double> values = {0.0, -0.0, 1.0 / 3.0, 5e-324, std::numeric_limits<double>::max(),
                                      -std::numeric_limits<double>::infinity(),
                                      std::bit_cast<double>(std::uint64_t{0x7ff8dead0000beefULL})};
  sphdisc::ensemble::Record r;
  for (double v : values) r.put(v);
  r.put(std::uint64_t{18446744073709551615ULL}).put(std::string("a\0b,\"c\"", 7)).put(values).put(std::vector<double>{});
  sphdisc::ensemble::Reader in(r.bytes());
  for (double v : values) EXPECT_EQ(std::bit_cast<std::uint64_t>(in.f64()), std::bit_cast<std::uint64_t>(v));
  EXPECT_EQ(in.u64(), 18446744073709551615ULL);
  EXPECT_EQ(in.str(), std::string("a\0b,\"c\"", 7));
  const auto back = in.f64s();
  ASSERT_EQ(back.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back[i]), std::bit_cast<std::uint64_t>(values[i]));
  EXPECT_TRUE(in.f64s().empty());
  EXPECT_THROW(in.f64(), sphdisc::RuntimeError);
}

// In a job of one process (every test program: no launcher) the ensemble is
// local: every item is this process's, a Gather holds what was put, agree()
// lets the step's own exception through, and a RunAlone changes nothing.
TEST(Ensemble, OneProcessIsLocal) {
  ASSERT_EQ(sphdisc::processes::job_size(), 1);
  for (std::size_t k : {0u, 1u, 7u}) EXPECT_TRUE(sphdisc::ensemble::owns(k));
  sphdisc::ensemble::Gather g(3);
  for (std::size_t k : {2u, 0u, 1u}) g.put(k, std::string(k + 1, 'x'));
  g.finish();
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(g.get(k), std::string(k + 1, 'x'));
  EXPECT_THROW(sphdisc::ensemble::agree([] { throw sphdisc::InputError("bad"); }), sphdisc::InputError);
  EXPECT_NO_THROW(sphdisc::ensemble::agree([] {}));
  EXPECT_EQ(sphdisc::ensemble::share_exit_code(3), 3);
  EXPECT_EQ(sphdisc::ensemble::broadcast("abc"), "abc");
  {
    const sphdisc::processes::RunAlone alone;
    EXPECT_EQ(sphdisc::processes::size(), 1);
    EXPECT_TRUE(sphdisc::processes::is_root());
  }
  EXPECT_EQ(sphdisc::processes::size(), 1);
}

// observe on 2 processes writes, byte for byte in every data unit and header
// card, the files of the serial call (the cards that name the run aside) and
// prints its lines once.
TEST(MpiCommands, ObserveOnTwoProcessesWritesTheSerialFiles) {
  SKIP_WITHOUT_MPI();
  const fs::path dir = test::scratch("observe");
  sphdisc::obstest::write_snapshot_h5((dir / "disc.h5").string(), sphdisc::obstest::constructed_disc(1.0, 4000, 1e4));
  const std::string opts =
      " --inclination 70 --n-phases 12 --bins 64 --v-max 1500 --products line_profiles,trailed_spectra,doppler_map,doppler_map_fbp";
  const auto serial = test::run_sphdisc("observe " + (dir / "disc.h5").string() + " --out " + (dir / "one").string() + opts);
  ASSERT_EQ(serial.rc, 0) << serial.err;
  const auto two = test::shell(mpirun(2, "observe " + (dir / "disc.h5").string() + " --out " + (dir / "two").string() + opts));
  ASSERT_EQ(two.rc, 0) << two.err;
  EXPECT_EQ(two.err, serial.err);
  EXPECT_EQ(replace_all(two.out, (dir / "two").string(), (dir / "one").string()), serial.out);
  int fits = 0;
  for (const auto& e : fs::directory_iterator(dir / "one")) {
    const std::string name = e.path().filename().string();
    if (name[0] == '.' || name == "run.json") continue;
    ASSERT_TRUE(fs::exists(dir / "two" / name)) << name;
    if (e.path().extension() == ".csv") {
      EXPECT_EQ(test::slurp_without_comments((dir / "two" / name).string()), test::slurp_without_comments(e.path().string()))
          << name;
    } else if (e.path().extension() == ".fits") {
      ++fits;
      const auto cmp = test::shell(
          "/usr/bin/python3 -c \"import sys, numpy as np; from astropy.io import fits\n"
          "a, b = fits.open(sys.argv[1]), fits.open(sys.argv[2])\n"
          "assert len(a) == len(b), 'HDU count'\n"
          "skip = {'DATE', 'RUNID', 'CHECKSUM', 'DATASUM'}\n"
          "for i, (x, y) in enumerate(zip(a, b)):\n"
          "  cx = [(c.keyword, str(c.value)) for c in x.header.cards if c.keyword not in skip]\n"
          "  cy = [(c.keyword, str(c.value)) for c in y.header.cards if c.keyword not in skip]\n"
          "  assert cx == cy, 'header of HDU %d' % i\n"
          "  assert (x.data is None) == (y.data is None), 'data of HDU %d' % i\n"
          "  if x.data is not None: assert x.data.tobytes() == y.data.tobytes(), 'data of HDU %d' % i\n"
          "\" " + e.path().string() + " " + (dir / "two" / name).string());
      EXPECT_EQ(cmp.rc, 0) << name << ": " << cmp.err;
    }
  }
  EXPECT_EQ(fits, 4);
}

// Bad input on 2 processes: one line on stderr, exit code 2, nothing on
// stdout, for a root-only command, a usage error and the two ensembles (whose
// processes all read the scene: one of them reports it).
TEST(MpiCommands, BadInputOnTwoProcessesIsOneLine) {
  SKIP_WITHOUT_MPI();
  const fs::path dir = test::scratch("bad");
  for (const std::string args :
       {"observe " + (dir / "missing.h5").string() + " --out " + (dir / "o").string(), std::string("observe --no-such-option"),
        "tradeoff " + kScene + " --set sph.h=-1 --out " + (dir / "t").string()}) {
    const auto r = test::shell(mpirun(2, args));
    EXPECT_EQ(r.rc, 2) << args;
    EXPECT_EQ(lines(r.err), 1) << args << ":\n" << r.err;
    EXPECT_EQ(r.err.rfind("sphdisc: error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  // A folder only the root claims: taken, refused there (exit 3), one line.
  fs::create_directories(dir / "taken");
  std::ofstream(dir / "taken" / "someone_elses.txt") << "x\n";
  const auto r = test::shell(mpirun(2, "stability " + kScene + " --fast --only gamma --out " + (dir / "taken").string()));
  EXPECT_EQ(r.err.rfind("sphdisc: error: ", 0), 0u) << r.err;
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_TRUE(fs::exists(dir / "taken" / "someone_elses.txt"));
}


// kill -9 of one process of a long command on 2 processes ends the job:
// mpirun sees the process die and kills the other, whether it was working
// (tradeoff: both are) or waiting for rank 0 (pipeline runs on rank 0 only).
struct KillCase {
  const char* name;
  const char* args;  // after the scene, before --out
  int victim;        // the rank killed
};
void PrintTo(const KillCase& k, std::ostream* os) { *os << k.name; }
class MpiKill : public ::testing::TestWithParam<KillCase> {};

TEST_P(MpiKill, EndsTheWholeJob) {
  SKIP_WITHOUT_MPI();
  const KillCase k = GetParam();
  const fs::path dir = test::scratch(std::string("kill_") + k.name);
  std::vector<std::string> args = {test::mpirun_path()};
  args.insert(args.end(), kFlags.begin(), kFlags.end());
  for (const std::string a : {std::string("-np"), std::string("2"), std::string(SPHDISC_BINARY)}) args.push_back(a);
  std::istringstream words(k.args);
  for (std::string w; words >> w;) args.push_back(w == "SCENE" ? kScene : w);
  args.push_back("--out");
  args.push_back((dir / "out").string());
  const test::Child job = test::spawn(args, 1, (dir / "job").string());
  // Both processes running, then a moment for them to be inside the work.
  std::map<int, pid_t> ranks;
  const auto t0 = std::chrono::steady_clock::now();
  while (ranks.size() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ranks = test::ranks_of(job.pid);
  }
  ASSERT_EQ(ranks.size(), 2u) << test::slurp(job.err_file);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  int rc = 0;
  ASSERT_FALSE(test::exited(job, &rc)) << "the command ended before the kill (rc " << rc << "): make it longer";
  ASSERT_EQ(kill(ranks[k.victim], SIGKILL), 0);
  const auto killed = std::chrono::steady_clock::now();
  bool ended = false;
  while (!(ended = test::exited(job, &rc)) && std::chrono::steady_clock::now() - killed < std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  if (!ended) {
    kill(job.pid, SIGKILL);
    for (const auto& [r, pid] : ranks) kill(pid, SIGKILL);
    test::wait_for(job);
  }
  ASSERT_TRUE(ended) << "the job still ran 30 s after rank " << k.victim << " was killed";
  std::printf("%s: rank %d killed, job ended %.2f s later with exit code %d\n", k.name, k.victim, took, rc);
  EXPECT_LT(took, 10.0);
  EXPECT_NE(rc, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (const auto& [r, pid] : ranks) EXPECT_FALSE(test::alive(pid)) << "rank " << r << " outlived the job";
}

INSTANTIATE_TEST_SUITE_P(
    Job, MpiKill,
    ::testing::Values(KillCase{"tradeoff_rank1", "tradeoff SCENE --ladder quick --end 40 --set sph.h=0.01 --quiet", 1},
                      KillCase{"pipeline_waiting_rank1", "pipeline SCENE --set time.end=40 --quiet", 1},
                      KillCase{"pipeline_working_rank0", "pipeline SCENE --set time.end=40 --quiet", 0}),
    [](const auto& info) { return std::string(info.param.name); });

// A tiny ladder on 2 processes writes the table of the serial run: every
// column bit for bit (the CSV prints 6 significant digits; the runs are the
// same one-process runs, deterministic, wherever they run) but wall_s, the
// run's own timing, and pareto, which is decided on wall_s.
TEST(MpiCommands, TradeoffOnTwoProcessesWritesTheSerialTable) {
  SKIP_WITHOUT_MPI();
  const fs::path dir = test::scratch("tradeoff");
  const std::string args = "tradeoff " + kScene + " --ladder quick --end 1.5 --set sph.h=0.02 --quiet --out ";
  const auto serial = test::run_sphdisc(args + (dir / "one").string());
  ASSERT_EQ(serial.rc, 0) << serial.err;
  const auto two = test::shell(mpirun(2, args + (dir / "two").string()));
  ASSERT_EQ(two.rc, 0) << two.err;
  const auto a = csv_without(dir / "one" / "tradeoff.csv", {"wall_s", "pareto"});
  const auto b = csv_without(dir / "two" / "tradeoff.csv", {"wall_s", "pareto"});
  EXPECT_EQ(lines(a), 8);  // header and 7 runs
  EXPECT_EQ(a, b);
  EXPECT_TRUE(fs::exists(dir / "two" / "tradeoff.png"));
  EXPECT_FALSE(fs::exists(dir / "two" / "runs"));
  EXPECT_EQ(lines(two.err), 0) << two.err;  // --quiet: no progress lines
}

// The stability cases on 3 processes (more than cores here: one owns one
// case, two own one each) give the serial CSV but for wall_s.
TEST(MpiCommands, StabilityOnThreeProcessesWritesTheSerialTable) {
  SKIP_WITHOUT_MPI();
  const fs::path dir = test::scratch("stability");
  const std::string args = "stability " + kScene + " --fast --only mach --end 0.5 --set sph.h=0.02 --out ";
  const auto serial = test::run_sphdisc(args + (dir / "one").string());
  ASSERT_EQ(serial.rc, 0) << serial.err;
  const auto three = test::shell(mpirun(3, args + (dir / "three").string()));
  ASSERT_EQ(three.rc, 0) << three.err;
  const auto a = csv_without(dir / "one" / "stability.csv", {"wall_s"});
  EXPECT_EQ(lines(a), 4);  // header and 3 Mach cases
  EXPECT_EQ(a, csv_without(dir / "three" / "stability.csv", {"wall_s"}));
  // The printed table once, one line per case, in case order.
  EXPECT_EQ(lines(three.out), lines(serial.out));
}
