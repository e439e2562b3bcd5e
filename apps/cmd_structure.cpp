// sphdisc structure SNAPSHOT.h5 --out DIR [--compare OTHER.h5] [--diagnostics FILE.csv]
// [--alpha-ss A]: disc-structure measurements (paper Sect. 4) as CSV
// files plus summary.txt; --compare puts two models side by side (the paper's
// inviscid / viscous comparison). Definitions: docs/structure.md.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace {
namespace fs = std::filesystem;
using namespace sphdisc::observe;

struct Options {
  std::string snapshot, out, compare, diagnostics, compare_diagnostics;
  std::optional<double> alpha_ss, compare_alpha_ss;
  bool no_particle_files = false;
  bool overwrite = false;
  StructureOptions structure;
};

struct Model {
  Snapshot snapshot;
  ParticleMeasures particles;
  StructureResult result;
  std::optional<AccretionHistory> history;
  AccretionSummary accretion;
  std::string alpha_source;
};

Model measure(const std::string& path, const std::optional<double>& alpha, const std::string& diagnostics,
              StructureOptions o) {
  Model m;
  m.snapshot = read_snapshot(path);
  // alpha_ss enters only Eq. 23: the option, else the scene value the simulation
  // stored in /Parameters, else 0 (inviscid).
  double a = 0;
  if (alpha) {
    a = *alpha;
    m.alpha_source = "--alpha-ss";
  } else if (std::string on; read_snapshot_parameter_text(path, sphdisc::layout::kParamViscosityEnabled, on) &&
                               (on == "false" || on == "0")) {
    a = 0;  // physical viscosity off: the inviscid model, whatever alpha_ss says
    m.alpha_source = "the snapshot's /Parameters (viscosity.enabled = " + on + ")";
  } else if (read_snapshot_parameter(path, sphdisc::layout::kParamAlphaSs, a)) {
    m.alpha_source = "the snapshot's /Parameters";
  } else {
    a = 0;
    m.alpha_source = "default (no --alpha-ss, none in /Parameters)";
  }
  o.alpha_ss = a;
  // The diagnostics CSV: the one named, else diagnostics.csv beside the snapshot if any.
  std::string diag = diagnostics;
  if (diag.empty()) {
    const fs::path beside = fs::path(path).parent_path() / "diagnostics.csv";
    if (fs::exists(beside)) diag = beside.string();
  }
  if (!diag.empty()) {
    m.history = read_diagnostics(diag);
    m.accretion = summarise_accretion(*m.history, m.snapshot.time);
  }
  m.particles = measure_particles(m.snapshot, o);
  m.result = measure_structure(m.snapshot, m.particles, o);
  return m;
}

std::string text_of(const Model& m) {
  char b[160];
  std::snprintf(b, sizeof b, "alpha_ss = %g for Eq. 23, from %s\n", m.result.alpha_ss, m.alpha_source.c_str());
  return summary_text(m.result, m.accretion) + b;
}

int run(const Options& o) {
  const auto& s = o.structure;
  if (!(s.max_eccentricity > 0)) throw sphdisc::InputError("--max-eccentricity: expected a number > 0");
  if (!(s.enclosed_fraction > 0 && s.enclosed_fraction <= 1))
    throw sphdisc::InputError("--enclosed-fraction: expected a number in (0, 1]");
  if (!(s.spread_fraction > 0 && s.spread_fraction <= 1))
    throw sphdisc::InputError("--spread-fraction: expected a number in (0, 1]");
  if (!(s.profile_dr > 0)) throw sphdisc::InputError("--profile-dr: expected a number > 0");
  if (!(s.profile_rmax > s.profile_dr)) throw sphdisc::InputError("--profile-rmax: expected a number > --profile-dr");
  if (s.azimuth_bins < 1) throw sphdisc::InputError("--azimuth-bins: expected an integer >= 1");
  if (!(s.fit_rmax > s.fit_rmin)) throw sphdisc::InputError("--fit-rmax: expected a number > --fit-rmin");

  auto claim = sphdisc::OutputClaim::folder(o.out, {"structure", o.snapshot, sphdisc::new_or_overwrite(o.overwrite)});
  const Model a = measure(o.snapshot, o.alpha_ss, o.diagnostics, s);
  write_structure_csvs(o.out, a.snapshot, a.particles, a.result, a.history ? &*a.history : nullptr,
                       a.accretion, !o.no_particle_files);
  std::string text = text_of(a);
  if (!o.compare.empty()) {
    const Model b = measure(o.compare, o.compare_alpha_ss, o.compare_diagnostics, s);
    const std::string dir_b = (fs::path(o.out) / "compare").string();
    write_structure_csvs(dir_b, b.snapshot, b.particles, b.result, b.history ? &*b.history : nullptr,
                         b.accretion, !o.no_particle_files);
    sphdisc::write_file_atomically((fs::path(o.out) / "comparison.csv").string(),
                                   sphdisc::csv_run_comment() +
                                       comparison_csv(a.result, a.accretion, b.result, b.accretion));
    text += "\n" + comparison_text(a.result, a.accretion, b.result, b.accretion);
    text += "\nB's own measurements are in " + dir_b + "\n";
  }
  sphdisc::write_file_atomically((fs::path(o.out) / "summary.txt").string(), text);
  claim.finish();
  std::fputs(text.c_str(), stdout);
  return 0;
}

const sphdisc::app::Register reg{
    {"structure", "Disc-structure measurements of a snapshot (radius, spread, Mach numbers, profiles)",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("snapshot", o->snapshot, "snapshot (HDF5, GADGET-4 layout)")->required();
       sub.add_option("--out", o->out, "output directory (created if missing)")->required();
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--compare", o->compare, "a second snapshot to put side by side (e.g. the viscous model)");
       sub.add_option("--diagnostics", o->diagnostics,
                      "diagnostics CSV for the accretion rate (default: diagnostics.csv beside the snapshot)");
       sub.add_option("--compare-diagnostics", o->compare_diagnostics,
                      "diagnostics CSV of the --compare model (default: beside it)");
       sub.add_option("--alpha-ss", o->alpha_ss,
                      "alpha_ss of the model, for Eq. 23 (default: /Parameters of the snapshot, else 0)");
       sub.add_option("--compare-alpha-ss", o->compare_alpha_ss, "alpha_ss of the --compare model");
       sub.add_option("--max-eccentricity", o->structure.max_eccentricity,
                      "disc particles: osculating eccentricity below this (1 = bound only)")
           ->capture_default_str();
       sub.add_option("--enclosed-fraction", o->structure.enclosed_fraction,
                      "disc radius enclosing this fraction of the disc mass")
           ->capture_default_str();
       sub.add_option("--spread-fraction", o->structure.spread_fraction,
                      "latitude containing this fraction of the disc mass")
           ->capture_default_str();
       sub.add_option("--profile-dr", o->structure.profile_dr, "radial profile bin width (d12)")
           ->capture_default_str();
       sub.add_option("--profile-rmax", o->structure.profile_rmax, "outer radius of the profiles (d12)")
           ->capture_default_str();
       sub.add_option("--fit-rmin", o->structure.fit_rmin, "inner r_xy of the log J, log T fits (d12)")
           ->capture_default_str();
       sub.add_option("--fit-rmax", o->structure.fit_rmax, "outer r_xy of the log J, log T fits (d12)");
       sub.add_option("--azimuth-bins", o->structure.azimuth_bins, "azimuth bins per Fig. 9 shell")
           ->capture_default_str();
       sub.add_flag("--no-particle-files", o->no_particle_files,
                    "skip particles.csv and radial_mach_selections.csv (one row per particle)");
       return [o] { return run(*o); };
     }}};
}  // namespace
