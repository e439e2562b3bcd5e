// sphdisc stability SCENE.toml --out DIR [--matrix one-at-a-time|product]
// [--end T] [--fast] [--only P] [--set k=v]: the stability matrix
// (apps/studies/include/sphdisc/studies/stability.hpp, docs/stability.md), one
// parameter at a time or the full product: one line per case and
// stability.csv in DIR. Exit 0 when every case is ok or stopped with a named
// limit, 1 when one failed a bound, 2 for a bad option value. Under mpirun
// -np N the cases are shared out over the N processes; the table and the CSV
// are those of one process.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/ensemble.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/processes.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/studies/stability.hpp"

namespace {
struct Options {
  std::string scene;
  std::string out = "stability";
  std::vector<std::string> set;
  sphdisc::studies::StabilityBounds bounds;
  bool fast = false;
  bool overwrite = false;
  std::string only;
  std::string matrix = "one-at-a-time";
};

// One case's outcome as it travels to the root (sphdisc/ensemble.hpp).
std::string pack(const sphdisc::studies::StabilityOutcome& r) {
  sphdisc::ensemble::Record w;
  w.put(r.status).put(r.message).put(r.time_reached);
  for (std::size_t n : {r.steps, r.particles_final, r.particles_max, r.injected, r.accreted, r.ejected})
    w.put(static_cast<std::uint64_t>(n));
  w.put(r.dt_first).put(r.dt_min).put(r.energy_residual).put(r.wall_s);
  return w.bytes();
}

sphdisc::studies::StabilityOutcome unpack(const std::string& bytes, const sphdisc::studies::StabilityCase& c) {
  sphdisc::ensemble::Reader in(bytes);
  sphdisc::studies::StabilityOutcome r;
  r.c = c;
  r.status = in.str();
  r.message = in.str();
  r.time_reached = in.f64();
  for (std::size_t* n : {&r.steps, &r.particles_final, &r.particles_max, &r.injected, &r.accreted, &r.ejected})
    *n = in.u64();
  r.dt_first = in.f64();
  r.dt_min = in.f64();
  r.energy_residual = in.f64();
  r.wall_s = in.f64();
  return r;
}

int run(Options& o) {
  namespace fs = std::filesystem;
  // Under mpirun the cases are shared out over the processes (case k on
  // process k mod N, each run on one process); the root alone claims the
  // folder, prints the lines and writes the CSV, in case order.
  const bool root = sphdisc::processes::job_rank() == 0;
  if (o.bounds.stepping == "scene") o.bounds.stepping.clear();
  const bool product = o.matrix == "product";
  std::vector<sphdisc::studies::StabilityCase> cases;
  std::optional<sphdisc::OutputClaim> claim;
  sphdisc::ensemble::agree([&] {
    if (product && o.fast)
      throw sphdisc::InputError("--fast: applies to --matrix one-at-a-time only (the unit tests run no product case)");
    if (!product && !o.only.empty()) {
      const char* params[] = {"gamma", "alpha_ss", "mach", "q", "h"};
      if (std::find(std::begin(params), std::end(params), o.only) == std::end(params))
        throw sphdisc::InputError("--only: '" + o.only +
                                  "' is not a parameter of the one-at-a-time matrix (gamma, alpha_ss, mach, q, h); "
                                  "parameter=value filters are for --matrix product");
    }
    const sphdisc::Scene base = sphdisc::load_scene(o.scene, o.set);
    const auto all =
        product ? sphdisc::studies::stability_product(base.gamma, base.mean_molecular_weight, base.injection_temperature_K,
                                             base.m1_msun, base.h, base.accretion_radius())
                : sphdisc::studies::stability_matrix(base.gamma, base.mean_molecular_weight, base.injection_temperature_K,
                                            base.m1_msun, base.h, base.accretion_radius());
    // Select first, so that a bad or empty --only is reported before anything runs.
    for (const auto& c : all) {
      if (o.fast && !c.fast) continue;
      if (product ? !sphdisc::studies::stability_case_matches(c, o.only) : !o.only.empty() && c.varied != o.only) continue;
      cases.push_back(c);
    }
    if (product && cases.empty())
      throw sphdisc::InputError("--only: '" + o.only + "' selects none of the " + std::to_string(all.size()) +
                                " product cases (gamma 1.0001, 1.01, 5/3; alpha_ss 0, 1; mach 1, 14, 50; "
                                "q 0.05, 1, 10; h 0.5, 1, 2)");
    if (root) claim.emplace(sphdisc::OutputClaim::folder(o.out, {"stability", o.scene, sphdisc::new_or_overwrite(o.overwrite)}));
  });
  // The CSV is rewritten after every case, so that an interrupted run keeps
  // the cases it finished.
  const std::string csv = (fs::path(o.out) / "stability.csv").string();
  const int w = product ? 58 : 24;
  std::vector<sphdisc::studies::StabilityOutcome> rows;
  if (root)
    std::printf("%-*s %-8s %8s %7s %9s %9s %10s %10s %8s  %s\n", w, "case", "status", "t", "steps", "N_final", "N_max",
                "dt_min", "E_resid", "wall_s", "message");
  bool failed = false;
  sphdisc::ensemble::Gather gather(cases.size());
  // On the root: the cases that have arrived, in order, each printed and added to the CSV.
  auto take_arrived = [&] {
    gather.poll();
    while (rows.size() < cases.size() && gather.has(rows.size())) {
      const auto r = unpack(gather.get(rows.size()), cases[rows.size()]);
      failed |= r.status == "failed";
      std::printf("%-*s %-8s %8.4g %7zu %9zu %9zu %10.3g %10.3g %8.2f  %s\n", w, r.c.name.c_str(), r.status.c_str(),
                  r.time_reached, r.steps, r.particles_final, r.particles_max, r.dt_min, r.energy_residual, r.wall_s,
                  r.message.c_str());
      std::fflush(stdout);
      rows.push_back(r);
      sphdisc::write_file_atomically(csv, sphdisc::csv_run_comment() + sphdisc::studies::stability_csv(rows));
    }
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    if (!sphdisc::ensemble::owns(k)) continue;
    sphdisc::studies::StabilityOutcome r;
    {
      const sphdisc::processes::RunAlone alone;
      r = sphdisc::studies::run_stability_case(o.scene, o.set, cases[k], o.bounds);
    }
    gather.put(k, pack(r));
    if (root) take_arrived();
  }
  gather.finish();
  if (!root) return 0;
  take_arrived();
  sphdisc::write_file_atomically(csv, sphdisc::csv_run_comment() + sphdisc::studies::stability_csv(rows));
  claim->finish();
  std::printf("matrix: %s, %zu cases; stepping: %s; wrote %s\n", o.matrix.c_str(), rows.size(),
              o.bounds.stepping.empty() ? "the scene's" : o.bounds.stepping.c_str(), csv.c_str());
  return failed ? 1 : 0;
}

const sphdisc::app::Register reg{
    {"stability", "Short runs at the extremes (gamma, alpha_ss, Mach, q, h): ok, or stopped naming the limit",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("scene", o->scene, "base scene file (TOML)")->required();
       sub.add_option("--out", o->out, "output directory (stability.csv)");
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--set", o->set, "override a base scene value: section.key=value (repeatable)");
       sub.add_option("--end", o->bounds.end_time, "simulated time of every case (default 1)");
       sub.add_option("--max-particles", o->bounds.max_particles, "bound on the particle count (default 200000)");
       sub.add_option("--max-updates", o->bounds.max_updates,
                      "work budget per case in particle-updates plus particle-drifts; a case past it stops naming its smallest step "
                      "and the limit that sets it (default 5e8, 0: none)");
       sub.add_option("--energy-tolerance", o->bounds.energy_tolerance,
                      "bound on the relative energy-budget residual (default 0.05)");
       sub.add_option("--stepping", o->bounds.stepping,
                      "[time] stepping for every case: global (default), block, or scene (the base scene's)")
           ->check(CLI::IsMember({"global", "block", "scene"}));
       sub.add_option("--matrix", o->matrix,
                      "one-at-a-time (default): each extreme alone, 15 cases; product: every combination of gamma "
                      "{1.0001, 1.01, 5/3} x alpha_ss {0, 1} x Mach {1, 14, 50} x q {0.05, 1, 10} x h {0.5, 1, 2} h0, "
                      "162 cases, with the outer radius 1.2 x_L1 for q != 1 and the Mach number at each case's gamma")
           ->check(CLI::IsMember({"one-at-a-time", "product"}));
       sub.add_option("--only", o->only,
                      "one-at-a-time: only the cases varying this parameter (gamma, alpha_ss, mach, q, h); product: "
                      "only the cases with these settings, comma-separated parameter=value terms that must all "
                      "hold, e.g. mach=50,h=0.5 or gamma=5/3");
       sub.add_flag("--fast", o->fast, "only the cases the unit tests run (one-at-a-time only)");
       return [o] { return run(*o); };
     },
     sphdisc::app::Processes::kAll}};
}  // namespace
