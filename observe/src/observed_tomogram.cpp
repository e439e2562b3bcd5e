// Tomograms of any trailed spectra (see observed_tomogram.hpp).
#include "sphdisc/observe/observed_tomogram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fits_file.hpp"
#include "sphdisc/internal/json_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/quicklook.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;

std::string sibling_path(const std::string& out, const std::string& suffix) {
  fs::path p(out);
  std::string stem = p.filename().string();
  for (const char* ext : {".fits", ".fit", ".fts", ".json", ".png"})
    if (stem.size() > std::string(ext).size() &&
        stem.compare(stem.size() - std::string(ext).size(), std::string::npos, ext) == 0) {
      stem.resize(stem.size() - std::string(ext).size());
      break;
    }
  return (p.parent_path() / (stem + suffix)).string();
}

bool is_velocity_fits(const std::string& path) {
  const FitsFile f = FitsFile::try_open(path, FitsFile::Syntax::kExtended);
  if (!f) return false;
  for (const auto& [h, naxis] : f.image_hdus()) {
    if (naxis != 2) continue;
    f.move_to(h);
    std::string ctype1;
    const std::string c = f.read_key("CTYPE1", ctype1) ? ctype1.substr(0, 4) : "";
    return c == "VELO" || c == "VRAD" || c == "VOPT";
  }
  return false;
}

double reduced_chi2(const TrailedSpectra& model, const TrailedSpectra& data,
                    const std::vector<double>& sigma) {
  const std::size_t nv = data.velocity.n;
  double c = 0;
  for (std::size_t k = 0; k < data.phases.size(); ++k)
    for (std::size_t j = 0; j < nv; ++j) {
      const double sg = sigma.size() == data.flux.size() ? sigma[k * nv + j] : sigma[k];
      const double r = (model.flux[k * nv + j] - data.flux[k * nv + j]) / sg;
      c += r * r;
    }
  return c / data.flux.size();
}

TomogramData load_tomogram_data(const std::string& path, const ObservedTomogramOptions& o,
                                double map_pixel_kms) {
  if (!fs::exists(path)) throw InputError(path + ": file not found");
  TomogramData d;
  // A velocity-axis FITS is line-only spectra in the docs/conventions.md layout unless the user asks for
  // continuum normalisation or phase binning: then it is observed data and goes the same way as
  // a wavelength axis (read_observed handles both axes).
  const bool normalise = o.observed.continuum == ContinuumMode::kDivide ||
                         o.observed.continuum == ContinuumMode::kSubtract || o.observed.phase_bins > 0;
  if (is_velocity_fits(path) && !normalise) {
    d.spectra = read_trailed_spectra_fits(path, &d.meta);
    std::vector<std::string> where;
    for (std::size_t k = 0; k < d.spectra.phases.size(); ++k)
      where.push_back(path + " PHASES row " + std::to_string(k + 1));
    check_phase_sequence(d.spectra.phases, where);
    d.sigma.assign(d.spectra.phases.size(), 0.0);
    d.phase_width.assign(d.spectra.phases.size(), o.observed.phase_width > 0 ? o.observed.phase_width : 0.0);
  } else {
    ObservedOptions oo = o.observed;
    if (!(oo.dv_kms > 0) && map_pixel_kms > 0) oo.dv_kms = map_pixel_kms;
    const ObservedSpectra obs = read_observed(path, oo);
    d.observed = true;
    d.spectra = to_trailed_spectra(obs, 0.0);
    d.sigma = obs.sigma;
    d.phase_width = obs.phase_width;
    d.meta.snapshot = fs::path(path).filename().string();
    d.meta.scene = "observed: " + fs::path(path).filename().string();
    d.sigma_note = "sigma per spectrum from the scatter about the continuum fit";
    if (o.photon_noise && obs.n_phases() && obs.sigma[0] > 0 &&
        o.observed.continuum != ContinuumMode::kNone && o.observed.continuum != ContinuumMode::kSubtract) {
      // Photon noise grows with the flux: in continuum units F / F_c = 1 + f, so the variance in
      // the line is (1 + f) times that measured in the continuum (f from a 3-bin running mean,
      // so that the noise of f does not feed back into its own weight).
      const std::size_t nv = obs.n_velocities();
      std::vector<double> sp(obs.flux.size());
      for (std::size_t k = 0; k < obs.n_phases(); ++k)
        for (std::size_t j = 0; j < nv; ++j) {
          const std::size_t a = j ? j - 1 : j, b = std::min(nv - 1, j + 1);
          double f = 0;
          for (std::size_t i = a; i <= b; ++i) f += obs.at(k, i);
          f /= (b - a + 1);
          sp[k * nv + j] = obs.sigma[k] * std::sqrt(1.0 + std::max(0.0, f));
        }
      d.sigma = std::move(sp);
      d.sigma_note += ", scaled by sqrt(1 + f) in the line (photon noise)";
    }
  }
  if (std::isfinite(o.gamma_kms)) d.spectra.gamma_kms = o.gamma_kms;
  d.meta.gamma_kms = d.spectra.gamma_kms;
  if (o.q > 0) d.meta.q = o.q;
  if (o.inclination_deg > 0) d.meta.inclination_deg = o.inclination_deg;
  if (o.k1_kms > 0) {
    d.meta.k1_kms = o.k1_kms;
    if (d.meta.q > 0) d.meta.k2_kms = o.k1_kms / d.meta.q;  // K2 / K1 = M1 / M2 = 1 / q
  }
  // Noise: the given sigma, else the estimate, else 1% of the peak (noise-free synthetic data).
  double peak = 0;
  for (double f : d.spectra.flux) peak = std::max(peak, std::abs(f));
  bool estimated = true;
  for (double s : d.sigma) estimated = estimated && s > 0;
  if (d.sigma.size() == d.spectra.flux.size() && d.sigma.size() != d.spectra.phases.size() &&
      !(o.sigma > 0)) {
    return d;  // per-point sigma from the photon-noise model
  }
  if (o.sigma > 0) {
    d.sigma.assign(d.spectra.phases.size(), o.sigma);
    d.sigma_note = "sigma given on the command line";
  } else if (!estimated) {
    if (!(peak > 0)) throw InputError(path + ": the spectra are all zero");
    d.sigma.assign(d.spectra.phases.size(), 0.01 * peak);
    d.sigma_note = "no noise estimate in the data: sigma = 1% of the peak flux (give --sigma)";
  }
  return d;
}

TomogramOutcome run_observed_tomogram(const std::string& input, const std::string& out,
                                      const std::string& method, int pixels, double v_max_kms,
                                      FbpWindow window, double cutoff,
                                      const ObservedTomogramOptions& o) {
  if (method != "fbp" && method != "mem")
    throw InputError("--method: '" + method + "' (expected fbp or mem)");
  if (pixels < 0 || (pixels > 0 && pixels < 8)) throw InputError("--pixels: expected >= 8");
  const bool observed_input =
      !is_velocity_fits(input) || o.observed.continuum == ContinuumMode::kDivide ||
      o.observed.continuum == ContinuumMode::kSubtract || o.observed.phase_bins > 0;
  // Observed data: default 100 pixels over the data's velocity range, and spectra rebinned to the
  // pixel size (MEM's cost grows with bins x phases x pixels; finer bins add nothing the map keeps).
  int n = pixels;
  double vmax = v_max_kms;
  if (observed_input) {
    if (!(vmax > 0)) vmax = o.observed.v_max_kms;
    if (!n) n = 100;
  }
  TomogramData d = load_tomogram_data(input, o, observed_input ? 2 * vmax / n : 0.0);
  const TrailedSpectra& s = d.spectra;
  if (!observed_input) {
    const double span = std::max(std::abs(s.velocity.lower_edge(0) - s.gamma_kms),
                                 std::abs(s.velocity.lower_edge(s.velocity.n) - s.gamma_kms));
    if (!n) n = s.velocity.n;
    if (!(vmax > 0)) vmax = span;
  }
  const MapGrid grid{n, vmax};
  TomogramOutcome res;
  std::string note;
  if (method == "fbp") {
    res.map = filtered_back_projection(s, grid, window, cutoff);
    res.predicted = forward_project(res.map, s.velocity, s.phases, s.gamma_kms);
    note = "Filtered back-projection of " + fs::path(input).filename().string() + ", window " +
           to_string(window);
  } else {
    res.mem = mem_reconstruct(s, d.sigma, d.phase_width, grid, o.mem);
    res.map = res.mem.map;
    res.predicted = res.mem.predicted;
    char buf[256];
    std::snprintf(buf, sizeof buf, "MEM of %s: chi2/N %.4f (target %.4f), %s default, %s",
                  fs::path(input).filename().string().c_str(), res.mem.chi2_reduced,
                  o.mem.target_chi2_reduced, to_string(o.mem.default_map).c_str(),
                  res.mem.converged ? "converged" : "NOT converged");
    note = buf;
  }
  res.chi2_reduced = reduced_chi2(res.predicted, s, d.sigma);
  if (d.observed)
    note += "; observed data: flux in units of the continuum (F/Fc - 1), not a fraction of the line";
  FitsMetadata meta = d.meta;
  write_doppler_map_fits(out, res.map, meta, method, note);
  const std::string pred = sibling_path(out, "_predicted.fits");
  const std::string data = sibling_path(out, "_data.fits");
  write_trailed_spectra_fits(pred, res.predicted, meta);
  write_trailed_spectra_fits(data, s, meta);
  std::vector<OverlayCurve> overlays;
  if (meta.q > 0 && meta.k1_kms > 0 && meta.inclination_deg > 0) {
    // K1 = x_cm v0 sin i with x_cm = q / (1 + q) (docs/conventions.md): v0 from K1.
    const double si = std::sin(meta.inclination_deg * M_PI / 180.0);
    overlays = make_overlays(meta.q, o.k1_kms * (1 + meta.q) / (meta.q * si), meta.inclination_deg);
  }
  const std::string png = sibling_path(out, ".png");
  const std::string name = fs::path(input).filename().string();
  const FluxUnit unit = d.observed ? FluxUnit::kContinuum : FluxUnit::kLineFraction;
  write_map_png(png, res.map, overlays, {(method == "fbp" ? "FBP" : "MEM") + std::string(" map of ") + name, unit});
  write_trailed_png(sibling_path(out, "_predicted.png"), res.predicted, {"Spectra the map predicts", unit});
  write_trailed_png(sibling_path(out, "_data.png"), s, {"Spectra of " + name + " as reconstructed", unit});
  Json j;
  j["input"] = input;
  j["method"] = method;
  j["map_pixels"] = n;
  j["map_v_max_kms"] = json_number(vmax);
  j["spectra"] = s.phases.size();
  j["velocity_bins"] = s.velocity.n;
  j["dv_kms"] = json_number(s.velocity.dv_kms);
  j["gamma_kms"] = json_number(s.gamma_kms);
  j["sigma_note"] = d.sigma_note;
  j["chi2_reduced"] = json_number(res.chi2_reduced);
  if (method == "mem") {
    const auto& m = res.mem;
    j["mem"] = {{"converged", m.converged},
                {"target_chi2_reduced", json_number(o.mem.target_chi2_reduced)},
                {"chi2_reduced", json_number(m.chi2_reduced)},
                {"default", to_string(o.mem.default_map)},
                {"entropy", json_number(m.entropy)},
                {"alpha", json_number(m.alpha)},
                {"test", json_number(m.test)},
                {"alpha_steps", m.alpha_steps},
                {"bfgs_iterations", m.bfgs_iterations},
                {"report", m.report}};
  }
  const std::string json = sibling_path(out, ".json");
  write_json_file(json, j);
  res.files = {out, pred, data, png, sibling_path(out, "_predicted.png"),
               sibling_path(out, "_data.png"), json};
  return res;
}

}  // namespace sphdisc::observe
