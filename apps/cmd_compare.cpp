// sphdisc compare MODEL OBSERVED --out DIR: a model (tomogram, trailed spectra or snapshot) against
// an observation (tomogram or trailed spectra), with correlation, chi^2 and the fitted systemic
// velocity and flux scale printed and written as DIR/compare.json, the residual as FITS and PNG.
// The work is observe::compare_files; this file only maps options onto it.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "output_options.hpp"
#include "mem_options.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/compare_files.hpp"

namespace {
namespace ob = sphdisc::observe;

struct Options {
  std::string model, observed, out = "compare";
  sphdisc::app::ObservedCli observed_cli;
  ob::CompareFilesOptions c;
  bool no_fit_gamma = false;
  bool overwrite = false;
};

int run(Options& o) {
  o.c.observed = o.observed_cli.resolve();
  o.c.spectra.fit_gamma = !o.no_fit_gamma;
  if (o.c.spectra.instrumental_fwhm_kms < 0) throw sphdisc::InputError("--instrumental-fwhm: expected >= 0");
  if (!(o.c.spectra.gamma_search_kms >= 0)) throw sphdisc::InputError("--gamma-search: expected >= 0");
  // A snapshot model takes the inclination of --inclination (shared with the overlay option).
  if (!(o.c.inclination_deg > 0)) o.c.inclination_deg = o.c.observed.inclination_deg;
  auto claim = sphdisc::OutputClaim::folder(o.out, {"compare", o.model + " against " + o.observed,
                                                     sphdisc::new_or_overwrite(o.overwrite)});
  const auto r = ob::compare_files(o.model, o.observed, o.c, o.out);
  claim.finish();
  std::printf("%s", r.json.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"compare", "Model (map, spectra or snapshot) against observation (map or spectra)",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("model", o->model, "model: Doppler map FITS, trailed spectra, or snapshot .h5")
           ->required();
       sub.add_option("observed", o->observed,
                      "observation: Doppler map FITS, trailed spectra FITS, or ASCII list file")
           ->required();
       sub.add_option("--out", o->out, "output directory (default: compare)");
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--instrumental-fwhm", o->c.spectra.instrumental_fwhm_kms,
                      "instrumental FWHM applied to the model spectra, km/s");
       sub.add_flag("--no-fit-gamma", o->no_fit_gamma, "do not fit the systemic velocity shift");
       sub.add_option("--shift", o->c.spectra.fixed_shift_kms, "fixed model shift, km/s (with --no-fit-gamma)");
       sub.add_option("--gamma-search", o->c.spectra.gamma_search_kms, "largest |shift| searched, km/s (300)");
       sub.add_option("--map-sigma", o->c.map_sigma, "maps: per-pixel sigma, normalised units");
       sphdisc::app::add_observed_options(sub, o->observed_cli);
       return [o] { return run(*o); };
     }}};
}  // namespace
