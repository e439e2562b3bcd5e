// sphdisc tradeoff SCENE.toml --out DIR [--ladder quick|full] [--end T] [--set k=v]:
// the speed/accuracy trade of a scene (apps/studies/include/sphdisc/studies/tradeoff.hpp,
// docs/tradeoff.md): tradeoff.csv and tradeoff.png in DIR.
// sphdisc tradeoff --replot DIR/tradeoff.csv [--out PNG]: the plot again.
// Under mpirun -np N the ladder's runs are shared out over the N processes.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/ensemble.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/processes.hpp"
#include "sphdisc/studies/tradeoff.hpp"

namespace {
struct Options {
  std::string scene;
  std::string replot;
  std::string out = "tradeoff";
  sphdisc::studies::TradeoffOptions t;
  bool quiet = false;
  bool overwrite = false;
  CLI::Option* out_option = nullptr;  // given or not, for --replot's default
};

int run(Options& o) {
  // Under mpirun the ladder's runs are spread over the processes
  // (run_tradeoff); the root alone claims the folder, writes and prints.
  const bool root = sphdisc::processes::job_rank() == 0;
  if (!o.replot.empty()) {
    // Re-draw the plot of an existing table (no runs), on the root.
    sphdisc::ensemble::agree([&] {
      if (!root) return;
      const auto r = sphdisc::studies::read_tradeoff_csv(o.replot);
      const std::string png = o.out_option->count() > 0 ? o.out : (std::filesystem::path(o.replot).parent_path() / "tradeoff.png").string();
      // Re-drawing is what --replot asks for: the folder's lock only (not while a run writes there).
      const std::string folder = std::filesystem::path(png).parent_path().string();
      auto claim = sphdisc::OutputClaim::folder(folder.empty() ? "." : folder, {"tradeoff", o.replot, sphdisc::ClaimMode::kAmend});
      sphdisc::studies::write_tradeoff_png(png, r);
      std::printf("wrote %s\n", png.c_str());
    });
    return 0;
  }
  std::optional<sphdisc::OutputClaim> claim;
  sphdisc::ensemble::agree([&] {
    if (o.scene.empty()) throw sphdisc::InputError("tradeoff: give a scene file (or --replot TABLE)");
    if (root) claim.emplace(sphdisc::OutputClaim::folder(o.out, {"tradeoff", o.scene, sphdisc::new_or_overwrite(o.overwrite)}));
  });
  o.t.progress = !o.quiet;
  const auto r = sphdisc::studies::run_tradeoff(o.scene, o.t, o.out);
  if (!root) return 0;
  claim->finish();
  std::printf("%-32s %9s %7s %9s %9s %9s %9s %9s %s\n", "run", "wall_s", "steps", "particles", "line_l1",
              "map_corr", "dr/r", "dmdot", "pareto");
  for (const auto& w : r.rows)
    std::printf("%-32s %9.2f %7zu %9zu %9.4f %9.5f %9.4f %9.4f %s\n", w.entry.name.c_str(), w.wall_s, w.steps,
                w.particles, w.line_l1, w.map_corr, w.r_mean_err, w.mdot_err, w.pareto ? "*" : "");
  for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"tradeoff", "Run a scene over a ladder of h, time-step factor, kernel, stepping and smoothing (fixed or adaptive h); time vs error table and plot",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("scene", o->scene, "scene file (TOML)");
       o->out_option = sub.add_option("--out", o->out,
                                      "output directory (tradeoff.csv, tradeoff.png); with --replot the PNG path");
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--replot", o->replot, "re-draw the plot of this tradeoff.csv (no runs; default PNG beside it)");
       sub.add_option("--ladder", o->t.ladder, "quick (7 runs) or full (20 runs): h, Courant, kernel, stepping and adaptive-h rungs (docs/tradeoff.md)")
           ->check(CLI::IsMember({"quick", "full"}));
       sub.add_option("--end", o->t.end_time, "simulated time of every run (default: the scene's [time] end)");
       sub.add_option("--set", o->t.overrides, "override a scene value: section.key=value (repeatable)");
       sub.add_flag("--keep-runs", o->t.keep_runs, "keep each run's snapshot and diagnostics under DIR/runs");
       sub.add_flag("--quiet", o->quiet, "no line per run on stderr");
       return [o] { return run(*o); };
     },
     sphdisc::app::Processes::kAll}};
}  // namespace
