// sphdisc fit SNAPSHOT... OBSERVED --out DIR --free gamma=0:100,inclination=50:85,scale: the
// model's predicted trailed spectra (several snapshots averaged) fitted to observed spectra in
// data space. The work is observe::fit_files; this file only maps options onto it.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "mem_options.hpp"
#include "output_options.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fit.hpp"

namespace {
namespace ob = sphdisc::observe;

struct Options {
  std::vector<std::string> files;  // snapshots..., observed
  std::string out = "fit", emitter = "H";
  std::vector<std::string> free;
  sphdisc::app::ObservedCli observed_cli;
  ob::FitFilesOptions f;
  bool overwrite = false;
};

int run(Options& o) {
  if (o.files.size() < 2)
    throw sphdisc::InputError("fit: expected one or more MODEL snapshots and then OBSERVED");
  const std::string observed = o.files.back();
  const std::vector<std::string> models(o.files.begin(), o.files.end() - 1);
  o.f.observed = o.observed_cli.resolve();
  auto& fit = o.f.fit;
  std::string spec;
  for (const auto& s : o.free) spec += s + ",";
  fit.free = ob::parse_free_parameters(spec);
  if (fit.free.empty()) throw sphdisc::InputError("--free: name at least one parameter to fit");
  const double g = o.f.observed.gamma_kms;
  fit.start[ob::kFitGamma] = std::isfinite(g) ? g : 0.0;
  fit.start[ob::kFitInclination] = o.f.observed.inclination_deg;
  fit.emission.emitter_mass_amu = ob::emitter_mass_amu(o.emitter);
  if (fit.exposure_substeps < 1) throw sphdisc::InputError("--exposure-substeps: expected >= 1");
  if (fit.bootstrap < 0) throw sphdisc::InputError("--bootstrap: expected >= 0");
  std::string what;
  for (const auto& m : models) what += m + " ";
  auto claim = sphdisc::OutputClaim::folder(
      o.out, {"fit", what + "against " + observed, sphdisc::new_or_overwrite(o.overwrite)});
  const auto r = ob::fit_files(models, observed, o.f, o.out);
  claim.finish();
  const auto& names = ob::fit_parameter_names();
  auto boot = [](double e) {
    if (!std::isfinite(e)) return std::string("none");
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", e);
    return std::string(b);
  };
  std::printf("chi2/N %.4f (chi2 %.6g, N %zu, dof %zu; start chi2 %.6g)\n", r.fit.chi2 / r.fit.n,
              r.fit.chi2, r.fit.n, r.fit.dof, r.fit.chi2_start);
  for (int k = 0; k < ob::kFitParameterCount; ++k) {
    bool bound = false;
    for (const auto& f : fit.free) bound |= f.id == k && ob::at_bound(f, r.fit.value[k]);
    if (r.fit.is_free[k])
      std::printf("%-21s %12.6g +- %-10.3g (bootstrap %s)%s\n", names[k].c_str(), r.fit.value[k],
                  r.fit.error[k], boot(r.fit.bootstrap_error[k]).c_str(),
                  bound ? " AT A BOUND: widen it, the error is not a confidence interval" : "");
    else
      std::printf("%-21s %12.6g (fixed)\n", names[k].c_str(), r.fit.value[k]);
  }
  std::printf("map correlation, model against data (FBP): %.4f at the start, %.4f at the fit\n",
              r.map_correlation_start, r.map_correlation_fit);
  for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"fit", "Fit snapshots' predicted trailed spectra to observed spectra (data space)",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("files", o->files,
                      "MODEL snapshot(s) (.h5; several are averaged), then OBSERVED (trailed "
                      "spectra FITS or ASCII list file)")
           ->required();
       sub.add_option("--out", o->out, "output directory (default: fit)");
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--free", o->free,
                      "parameters to fit, NAME[=LO:HI],...: gamma, phase0, scale, inclination, "
                      "density_exponent, temperature_exponent, fwhm, secondary")
           ->required();
       auto& s = o->f.fit.start;
       sub.add_option("--phase0", s[ob::kFitPhaseZero], "phase-zero offset start, cycles (0)");
       sub.add_option("--scale", s[ob::kFitScale], "flux scale when not free (1)");
       sub.add_option("--density-exponent", s[ob::kFitDensityExponent], "emissivity rho exponent (0)");
       sub.add_option("--temperature-exponent", s[ob::kFitTemperatureExponent],
                      "emissivity T exponent (0)");
       sub.add_option("--instrumental-fwhm", s[ob::kFitFwhm], "instrumental FWHM start, km/s (0)");
       sub.add_option("--secondary", s[ob::kFitSecondary],
                      "line flux of the secondary's irradiated face relative to the disc's (0: none)");
       sub.add_option("--emitter", o->emitter, "emitting element for thermal widths (H)");
       sub.add_option("--exposure-substeps", o->f.fit.exposure_substeps,
                      "phases averaged per exposure (5)");
       sub.add_option("--bootstrap", o->f.fit.bootstrap, "bootstrap resamplings of the spectra (20)");
       sub.add_option("--seed", o->f.fit.seed, "bootstrap seed (1)");
       sub.add_option("--map-pixels", o->f.map_pixels, "FBP map pixels per side (100)");
       sphdisc::app::add_observed_options(sub, o->observed_cli);
       o->f.fit.bootstrap = 20;
       return [o] { return run(*o); };
     }}};
}  // namespace
