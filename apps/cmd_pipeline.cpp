// sphdisc pipeline [SCENE.toml] --out DIR: simulate, then observe the final
// snapshot as the scene's [observe] section asks (the README's main job).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <toml++/toml.h>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/default_scene.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

namespace {
struct Options {
  std::string scene;  // empty: the built-in default scene
  std::string out = "out";
  std::vector<std::string> set;
  bool quiet = false;
  bool overwrite = false;
};

int run(const Options& o) {
  namespace fs = std::filesystem;
  const sphdisc::Scene scene = o.scene.empty()
                                   ? sphdisc::parse_scene(sphdisc::app::kDefaultSceneText,
                                                          sphdisc::app::kDefaultSceneName, o.set)
                                   : sphdisc::load_scene(o.scene, o.set);
  // Validate the [observe] section before hours of simulation, not after.
  toml::table observe_table;
  if (!scene.foreign_toml.empty()) observe_table = toml::parse(scene.foreign_toml);
  sphdisc::observe::ObserveConfig cfg = sphdisc::observe::observe_config_from_toml(observe_table, scene.source);
  sphdisc::observe::validate(cfg, scene.source);

  auto claim = sphdisc::OutputClaim::folder(o.out, {"pipeline", scene.source, sphdisc::new_or_overwrite(o.overwrite)});
  const std::string sim_dir = (fs::path(o.out) / "simulation").string();
  const std::string obs_dir = (fs::path(o.out) / "observe").string();
  std::printf("simulating %s -> %s\n", scene.source.c_str(), sim_dir.c_str());
  sphdisc::RunOptions ro;
  ro.progress = !o.quiet;
  const auto summary = sphdisc::run_scene(scene, sim_dir, ro);
  std::printf("%zu steps in %.1f s; %zu particles at t = %g\n", summary.steps, summary.wall_s,
              summary.final_particles, scene.end_time);
  if (const std::string c = sphdisc::describe_clamps(summary.clamps); !c.empty())
    std::printf("floors, caps and limiter that acted (counts over the run, docs/robustness.md):\n%s", c.c_str());
  if (summary.snapshots.empty()) throw sphdisc::RuntimeError("the run wrote no snapshot");
  const std::string last = summary.snapshots.back();
  std::printf("observing %s -> %s\n", last.c_str(), obs_dir.c_str());
  const auto snap = sphdisc::observe::read_snapshot(last);
  const auto result = sphdisc::observe::run_products(snap, cfg, obs_dir);
  claim.finish();
  std::printf("K1 = %.2f km/s, K2 = %.2f km/s (inclination %.1f deg)\n", result.k1_kms, result.k2_kms,
              cfg.observer.inclination_deg);
  for (const auto& f : result.files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"pipeline", "Simulate a scene, then observe its final snapshot (default: the built-in scene)",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("scene", o->scene, "scene file (TOML); default: the built-in default scene");
       sub.add_option("--out", o->out, "output directory (simulation/ and observe/ inside)");
       sub.add_option("--set", o->set, "override a scene value: section.key=value (repeatable)");
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_flag("--quiet", o->quiet, "no progress line");
       return [o] { return run(*o); };
     }}};
}  // namespace
