#pragma once
// `sphdisc tomogram` for any trailed spectra: our FITS, observed FITS (wavelength or velocity
// axis) or an ASCII list set, by filtered back-projection or maximum entropy. Writes the map, the
// spectra the map predicts (so that the fit can be looked at), the data as reconstructed, PNGs
// and a JSON summary with the convergence of MEM. The logic lives here; the app only parses.
#include <limits>
#include <string>
#include <vector>

#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/mem.hpp"
#include "sphdisc/observe/observed.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

struct ObservedTomogramOptions {
  ObservedOptions observed;                                   // ingestion (ASCII, wavelength FITS)
  double gamma_kms = std::numeric_limits<double>::quiet_NaN();  // NaN: GAMMA keyword, else 0
  double sigma = 0;        // > 0: noise per data point (continuum units), overriding the estimate
  bool photon_noise = true;  // observed data: sigma scaled by sqrt(1 + f) in the line
  MemOptions mem;
  // Binary, for headers and overlays (0: unknown; overlays need q, K1 and the inclination).
  double q = 0, k1_kms = 0, inclination_deg = 0;
};

// The trailed spectra and what MEM needs besides them.
struct TomogramData {
  TrailedSpectra spectra;
  std::vector<double> sigma;        // per spectrum, or per data point (photon noise); > 0
  std::vector<double> phase_width;  // per spectrum
  std::string sigma_note;           // where sigma came from
  FitsMetadata meta;
  bool observed = false;            // read through observed.hpp (continuum-normalised)
};

// A velocity-axis FITS in the docs/conventions.md layout goes through read_trailed_spectra_fits unchanged
// (unless continuum division/subtraction or phase binning is asked for); an ASCII list or a
// wavelength-axis FITS through read_observed (continuum normalised, rebinned).
// `map_pixel_kms` > 0 sets the rebinned velocity step of observed data when none is given (a
// spectral bin finer than the map pixel only costs time).
TomogramData load_tomogram_data(const std::string& path, const ObservedTomogramOptions& o,
                                double map_pixel_kms = 0);

// True if `path` is FITS whose first 2-D image has a velocity axis 1 (VELO/VRAD/VOPT).
bool is_velocity_fits(const std::string& path);

struct TomogramOutcome {
  DopplerMap map;
  TrailedSpectra predicted;
  std::vector<std::string> files;
  double chi2_reduced = 0;  // of the predicted spectra against the data, with the sigma used
  MemResult mem;            // for method mem
};

// method: "fbp" or "mem". pixels / v_max: 0 for the defaults (observed data: 100 pixels over the
// data's velocity range; velocity FITS: one pixel per velocity bin over the axis' span).
// Writes OUT (map), OUT_predicted.fits, OUT_data.fits, OUT.png, OUT_predicted.png,
// OUT_data.png and OUT.json, each atomically.
TomogramOutcome run_observed_tomogram(const std::string& input, const std::string& out,
                                      const std::string& method, int pixels, double v_max_kms,
                                      FbpWindow window, double cutoff,
                                      const ObservedTomogramOptions& o);

// "OUT.fits" -> "OUT<suffix>" (suffix like "_predicted.fits").
std::string sibling_path(const std::string& out, const std::string& suffix);

// Reduced chi^2 of model against data with per-spectrum or per-point sigma.
double reduced_chi2(const TrailedSpectra& model, const TrailedSpectra& data,
                    const std::vector<double>& sigma);

}  // namespace sphdisc::observe
