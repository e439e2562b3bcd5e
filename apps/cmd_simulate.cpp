// sphdisc simulate SCENE.toml --out DIR: run a scene, write snapshots, diagnostics
// and restart checkpoints; sphdisc simulate --resume DIR: continue from the
// newest intact checkpoint in DIR (docs/robustness.md).
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/checkpoint.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/health.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/processes.hpp"
#include "sphdisc/scene.hpp"

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

// SIGINT / SIGTERM: ask the run loop to checkpoint after the current step and
// stop. SA_RESETHAND: a second signal of the same kind kills at once.
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

struct Options {
  std::string scene;
  std::string out = "out";
  std::string resume;
  std::vector<std::string> set;
  double checkpoint_wall_s = -1;
  double checkpoint_interval = -1;
  bool quiet = false;
  bool overwrite = false;
};

int run(const Options& o) {
  using namespace sphdisc;
  // Under mpirun the processes run one simulation together (Spread); rank 0
  // alone claims the folder, writes and prints.
  const bool root = processes::is_root();
  if (o.scene.empty() == o.resume.empty())
    throw InputError("simulate: give either a scene file or --resume DIR (not both)");
  RunOptions ro;
  ro.progress = !o.quiet;
  ro.checkpoint_wall_s = o.checkpoint_wall_s;
  ro.checkpoint_interval = o.checkpoint_interval;
  ro.stop = &g_stop_signal;
  ro.spread = true;
  Scene scene;
  Checkpoint resumed;
  std::optional<OutputClaim> claim;
  std::string out_dir = o.out;
  if (!o.resume.empty()) {
    // Only the end time may change on resume: no step before the old end reads it
    // (outputs and diagnostics fall on the same times), so a run extended this way
    // is the run that had the later end from the start.
    for (const auto& s : o.set)
      if (s.rfind("time.end=", 0) != 0)
        throw InputError(o.resume + ": --set " + s +
                         ": a resumed run keeps the scene stored in its checkpoint (only time.end=T may be raised)");
    if (o.overwrite) throw InputError(o.resume + ": --overwrite: a resumed run continues its own outputs");
    std::vector<std::string> passed_over;
    resumed = load_newest_checkpoint(o.resume, &passed_over);
    for (const auto& s : o.set) resumed.scene.overrides.push_back(s);
    scene = scene_of(resumed);
    if (!o.set.empty() && scene.end_time <= resumed.state.time)
      throw InputError(o.resume + ": --set " + o.set.back() + ": the checkpoint is at t = " +
                       std::to_string(resumed.state.time) + "; expected a later end time");
    if (root) claim.emplace(OutputClaim::folder(o.resume, {"simulate", "", ClaimMode::kResume}));
    if (root)
      for (const auto& why : passed_over) std::fprintf(stderr, "sphdisc: warning: skipped %s\n", why.c_str());
    ro.scene_source = resumed.scene;
    ro.resume = &resumed;
    out_dir = o.resume;
    if (root) std::printf("resuming %s at t = %.10g (step %zu)\n", resumed.path.c_str(), resumed.state.time,
                resumed.state.steps);
  } else {
    std::error_code ec;
    if (std::filesystem::exists(o.scene, ec) && !std::filesystem::is_regular_file(o.scene, ec))
      throw sphdisc::InputError(o.scene + ": not a regular file (expected a scene TOML file)");
    std::ifstream in(o.scene, std::ios::binary);
    if (!in) throw InputError(o.scene + ": cannot open scene file");
    std::stringstream ss;
    ss << in.rdbuf();
    ro.scene_source = {o.scene, ss.str(), o.set};
    scene = parse_scene(ro.scene_source.text, o.scene, o.set);
    if (root) claim.emplace(OutputClaim::folder(o.out, {"simulate", o.scene, new_or_overwrite(o.overwrite)}));
  }
  const MemoryEstimate m = estimate_memory(scene);
  if (root) std::printf("memory: about %.1f MiB for up to %zu particles (%s); %.0f MiB available\n",
              m.bytes / 1048576.0, m.particles, m.basis.c_str(), m.available / 1048576.0);
  std::fflush(stdout);
  refuse_if_too_large(scene, m);
  install_stop_handlers();
  const auto summary = run_scene(scene, out_dir, ro);
  if (!root) return summary.stopped_by_signal ? 128 + summary.stopped_by_signal : 0;
  if (summary.stopped_by_signal) {
    std::printf("stopped by signal %d at step %zu; checkpoint: %s (continue with: sphdisc simulate --resume %s)\n",
                summary.stopped_by_signal, summary.steps, summary.last_checkpoint.c_str(), out_dir.c_str());
    return 128 + summary.stopped_by_signal;  // as a shell reports a signal (130 SIGINT, 143 SIGTERM)
  }
  claim->finish();
  std::printf("%zu steps in %.1f s; %zu particles at t = %g\n", summary.steps, summary.wall_s,
              summary.final_particles, scene.end_time);
  for (const auto& s : summary.snapshots) std::printf("snapshot: %s\n", s.c_str());
  std::printf("diagnostics: %s\n", summary.diagnostics.c_str());
  if (!summary.decomposition.empty()) std::printf("decomposition: %s\n", summary.decomposition.c_str());
  if (const std::string c = describe_clamps(summary.clamps); !c.empty())
    std::printf("floors, caps and limiter that acted (counts over the run, docs/robustness.md):\n%s", c.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"simulate", "Run an SPH scene (TOML) and write HDF5 snapshots and restart checkpoints",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("scene", o->scene, "scene file (TOML)");
       sub.add_option("--out", o->out, "output directory");
       sub.add_option("--resume", o->resume,
                      "continue the run in this directory from its newest intact checkpoint");
       sub.add_option("--set", o->set, "override a scene value: section.key=value (repeatable; with --resume only time.end=T, to run on)");
       sub.add_option("--checkpoint-wall", o->checkpoint_wall_s,
                      "checkpoint every this many wall-clock seconds (0: off; default: [time] checkpoint_wall_s)")
           ->check(CLI::NonNegativeNumber);
       sub.add_option("--checkpoint-every", o->checkpoint_interval,
                      "checkpoint every this much simulated time (0: off; default: [time] checkpoint_interval)")
           ->check(CLI::NonNegativeNumber);
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_flag("--quiet", o->quiet, "no progress line");
       return [o] { return run(*o); };
     },
     sphdisc::app::Processes::kAll}};
}  // namespace
