// sphdisc scene SCENE.toml [--set k=v ...]: check a scene and print every value
// it resolves to (the /Parameters record of its snapshots), without running it.
// sphdisc scene --keys [--markdown]: every scene key from the key table; with
// --markdown the key reference of docs/scenes.md, as that file holds it.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/scene_keys.hpp"

namespace {

struct Options {
  std::string scene;
  std::vector<std::string> set;
  bool keys = false;
  bool markdown = false;
};

int run(const Options& o) {
  using namespace sphdisc;
  if (o.keys) {
    if (!o.scene.empty() || !o.set.empty()) throw InputError("scene --keys: lists the key table; give no scene or --set");
    if (o.markdown) {
      std::fputs(scene_keys_markdown().c_str(), stdout);
      return 0;
    }
    for (const auto& k : scene_keys())
      std::printf("%-34s %-8s %s\n", k.dotted().c_str(), k.type_name(), k.allowed().c_str());
    return 0;
  }
  if (o.markdown) throw InputError("scene --markdown: goes with --keys");
  if (o.scene.empty()) throw InputError("scene: give a scene file, or --keys");
  const Scene s = load_scene(o.scene, o.set);
  for (const auto& [key, value] : s.flat) std::printf("%s = %s\n", key.c_str(), value.c_str());
  return 0;
}

const sphdisc::app::Register reg{{"scene", "Check a scene file and print its resolved values; or list every scene key",
                                  [](CLI::App& sub) {
                                    auto o = std::make_shared<Options>();
                                    sub.add_option("scene", o->scene, "scene file (TOML)");
                                    sub.add_option("--set", o->set, "override a scene value: section.key=value (repeatable)");
                                    sub.add_flag("--keys", o->keys, "list every scene key (type, allowed values)");
                                    sub.add_flag("--markdown", o->markdown,
                                                 "with --keys: the key reference of docs/scenes.md");
                                    return [o] { return run(*o); };
                                  }}};
}  // namespace
