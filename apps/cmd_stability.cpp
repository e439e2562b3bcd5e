// sphdisc stability SCENE.toml --out DIR [--end T] [--fast] [--set k=v]: the
// stability matrix of issue 7 part 7 (sph/include/sphdisc/stability.hpp,
// docs/stability.md): one line per case and stability.csv in DIR. Exit 0 when
// every case is ok or stopped with a named limit, 1 when one failed a bound.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/stability.hpp"

namespace {
struct Options {
  std::string scene;
  std::string out = "stability";
  std::vector<std::string> set;
  sphdisc::StabilityBounds bounds;
  bool fast = false;
  std::string only;
};

int run(Options& o) {
  namespace fs = std::filesystem;
  if (o.bounds.stepping == "scene") o.bounds.stepping.clear();
  const sphdisc::Scene base = sphdisc::load_scene(o.scene, o.set);
  const auto cases = sphdisc::stability_matrix(base.gamma, base.mean_molecular_weight, base.injection_temperature_K,
                                               base.m1_msun, base.h, base.accretion_radius());
  std::vector<sphdisc::StabilityOutcome> rows;
  std::printf("%-24s %-8s %8s %7s %9s %9s %10s %10s %8s  %s\n", "case", "status", "t", "steps", "N_final", "N_max",
              "dt_min", "E_resid", "wall_s", "message");
  bool failed = false;
  for (const auto& c : cases) {
    if (o.fast && !c.fast) continue;
    if (!o.only.empty() && c.varied != o.only) continue;
    const auto r = sphdisc::run_stability_case(o.scene, o.set, c, o.bounds);
    failed |= r.status == "failed";
    std::printf("%-24s %-8s %8.4g %7zu %9zu %9zu %10.3g %10.3g %8.2f  %s\n", c.name.c_str(), r.status.c_str(),
                r.time_reached, r.steps, r.particles_final, r.particles_max, r.dt_min, r.energy_residual, r.wall_s,
                r.message.c_str());
    std::fflush(stdout);
    rows.push_back(r);
  }
  fs::create_directories(o.out);
  const std::string csv = (fs::path(o.out) / "stability.csv").string();
  sphdisc::write_file_atomically(csv, sphdisc::stability_csv(rows));
  std::printf("stepping: %s; wrote %s\n", o.bounds.stepping.empty() ? "the scene's" : o.bounds.stepping.c_str(),
              csv.c_str());
  return failed ? 1 : 0;
}

const sphdisc::app::Register reg{
    {"stability", "Short runs at the extremes (gamma, alpha_ss, Mach, q, h): ok, or stopped naming the limit",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("scene", o->scene, "base scene file (TOML)")->required();
       sub.add_option("--out", o->out, "output directory (stability.csv)");
       sub.add_option("--set", o->set, "override a base scene value: section.key=value (repeatable)");
       sub.add_option("--end", o->bounds.end_time, "simulated time of every case (default 1)");
       sub.add_option("--max-particles", o->bounds.max_particles, "bound on the particle count (default 200000)");
       sub.add_option("--energy-tolerance", o->bounds.energy_tolerance,
                      "bound on the relative energy-budget residual (default 0.05)");
       sub.add_option("--stepping", o->bounds.stepping,
                      "[time] stepping for every case: global (default), block, or scene (the base scene's)")
           ->check(CLI::IsMember({"global", "block", "scene"}));
       sub.add_option("--only", o->only, "only the cases varying this parameter (gamma, alpha_ss, mach, q, h)");
       sub.add_flag("--fast", o->fast, "only the cases the unit tests run");
       return [o] { return run(*o); };
     }}};
}  // namespace
