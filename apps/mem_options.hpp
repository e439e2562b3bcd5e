#pragma once
// Command-line options of observed-data ingestion and MEM, shared by `tomogram` and `compare`;
// the work is done by observe/observed_tomogram.hpp.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/observed_tomogram.hpp"

namespace sphdisc::app {

struct ObservedCli {
  observe::ObservedTomogramOptions o;
  std::string continuum = "auto", mem_default = "floating";
  std::vector<double> bands;  // lo,hi,lo,hi,... Angstrom

  // Turns the strings into the typed options (checked at the edge).
  observe::ObservedTomogramOptions resolve() const {
    observe::ObservedTomogramOptions r = o;
    if (continuum == "auto") r.observed.continuum = observe::ContinuumMode::kAuto;
    else if (continuum == "divide") r.observed.continuum = observe::ContinuumMode::kDivide;
    else if (continuum == "subtract") r.observed.continuum = observe::ContinuumMode::kSubtract;
    else if (continuum == "none") r.observed.continuum = observe::ContinuumMode::kNone;
    else throw InputError("--continuum: '" + continuum + "' (expected auto, divide, subtract or none)");
    if (bands.size() % 2) throw InputError("--continuum-bands: expected pairs lo,hi (Angstrom)");
    for (std::size_t i = 0; i + 1 < bands.size(); i += 2)
      r.observed.continuum_bands.push_back({bands[i], bands[i + 1]});
    r.mem.default_map = observe::parse_mem_default(mem_default);
    return r;
  }
};

inline void add_observed_options(CLI::App& sub, ObservedCli& c) {
  auto& o = c.o;
  sub.add_option("--rest-wavelength", o.observed.rest_wavelength_A,
                 "rest wavelength, Angstrom (overrides RESTWAV; needed for ASCII sets)");
  sub.add_option("--gamma", o.gamma_kms, "systemic velocity, km/s (default: GAMMA keyword, else 0)");
  sub.add_option("--data-v-max", o.observed.v_max_kms,
                 "observed data: velocity half-range kept, km/s (default 1200)");
  sub.add_option("--dv", o.observed.dv_kms, "observed data: velocity step, km/s (default: map pixel)");
  sub.add_option("--continuum", c.continuum, "observed data: auto, divide, subtract or none");
  sub.add_option("--continuum-order", o.observed.continuum_order, "continuum polynomial order (2)");
  sub.add_option("--continuum-bands", c.bands,
                 "continuum bands lo,hi,... in Angstrom (default: beyond the velocity range)")
      ->delimiter(',');
  sub.add_option("--phase-bins", o.observed.phase_bins, "average into N phase bins");
  sub.add_option("--phase-width", o.observed.phase_width, "exposure width in phase (overrides the list)");
  sub.add_option("--sigma", o.sigma, "noise per data point (default: estimated from the continuum)");
  sub.add_option("--target-chi2", o.mem.target_chi2_reduced, "MEM target reduced chi^2 (1)");
  sub.add_option("--default", c.mem_default, "MEM default: floating or uniform");
  sub.add_option("--blur", o.mem.blur_fwhm_pixels, "MEM floating default blur FWHM, pixels (3)");
  sub.add_option("--q", o.q, "mass ratio M2/M1 (headers, overlays)");
  sub.add_option("--k1", o.k1_kms, "K1, km/s (headers, overlays)");
  sub.add_option("--inclination", o.inclination_deg, "inclination, degrees (headers, overlays)");
}

// Whether `tomogram` takes the observed-data path: MEM, input that is not a velocity-axis FITS,
// or normalisation / phase binning asked for.
inline bool wants_observed_path(const std::string& input, const std::string& method,
                                const ObservedCli& c) {
  return method == "mem" || !observe::is_velocity_fits(input) || c.continuum == "divide" ||
         c.continuum == "subtract" || c.o.observed.phase_bins > 0;
}

// Runs the tomogram through the library and prints what it did.
inline int run_observed_tomogram_cli(const std::string& input, const std::string& out,
                                     const std::string& method, int pixels, double v_max,
                                     const std::string& window, double cutoff, const ObservedCli& c) {
  const auto r = observe::run_observed_tomogram(input, out, method, pixels, v_max,
                                                observe::parse_fbp_window(window), cutoff,
                                                c.resolve());
  if (method == "mem") std::printf("%s", r.mem.report.c_str());
  std::printf("%s map %d x %d pixels, +-%.1f km/s; chi2/N of the predicted spectra %.4f%s\n",
              method.c_str(), r.map.grid.n, r.map.grid.n, r.map.grid.v_max_kms, r.chi2_reduced,
              method == "mem" ? (r.mem.converged ? " (MEM converged)" : " (MEM NOT converged)") : "");
  for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
  // An unreached target is reported, not fatal: the map is the best at the chi^2 floor reached,
  // and the JSON says "converged": false.
  if (method == "mem" && !r.mem.converged)
    std::fprintf(stderr, "sphdisc: warning: MEM did not reach the target chi^2 (see the report)\n");
  return 0;
}

}  // namespace sphdisc::app
