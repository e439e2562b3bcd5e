// sphdisc simulate SCENE.toml --out DIR: run a scene, write snapshots and diagnostics.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"

namespace {
struct Options {
  std::string scene;
  std::string out = "out";
  std::vector<std::string> set;
  bool quiet = false;
};

int run(const Options& o) {
  const sphdisc::Scene scene = sphdisc::load_scene(o.scene, o.set);
  sphdisc::RunOptions ro;
  ro.progress = !o.quiet;
  const auto summary = sphdisc::run_scene(scene, o.out, ro);
  std::printf("%zu steps in %.1f s; %zu particles at t = %g\n", summary.steps, summary.wall_s,
              summary.final_particles, scene.end_time);
  for (const auto& s : summary.snapshots) std::printf("snapshot: %s\n", s.c_str());
  std::printf("diagnostics: %s\n", summary.diagnostics.c_str());
  return 0;
}

const sphdisc::app::Register reg{{"simulate", "Run an SPH scene (TOML) and write HDF5 snapshots",
                                  [](CLI::App& sub) {
                                    auto o = std::make_shared<Options>();
                                    sub.add_option("scene", o->scene, "scene file (TOML)")->required();
                                    sub.add_option("--out", o->out, "output directory");
                                    sub.add_option("--set", o->set,
                                                   "override a scene value: section.key=value (repeatable)");
                                    sub.add_flag("--quiet", o->quiet, "no progress line");
                                    return [o] { return run(*o); };
                                  }}};
}  // namespace
