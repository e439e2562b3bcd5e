#pragma once
// Model against observation, quantitatively: two Doppler tomograms on a common velocity grid, or
// model trailed spectra against observed ones directly in data space, where the noise is known
// (fit of the systemic velocity and the flux scale, instrumental broadening applied to the model).
#include <string>
#include <vector>

#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

struct MapComparison {
  double correlation = 0;   // Pearson r over the common grid
  double scale = 0;         // least-squares s in observed ~ s model (both normalised to unit flux)
  double chi2 = 0;          // sum (o - s m)^2 / sigma^2
  double chi2_reduced = 0;  // chi2 / N
  double sigma = 0;         // per-pixel sigma used (normalised units)
  std::size_t n = 0;
  DopplerMap residual;      // o - s m on the common grid, normalised units
  DopplerMap model_regridded, observed_normalised;
};

// The model map is bilinearly interpolated onto the observed map's pixels inside the common square
// |Vx|, |Vy| <= min(v_max); both are normalised to unit total flux there. A tomogram carries no
// per-pixel errors: sigma <= 0 takes the rms of the observed map, so chi2_reduced is the mean
// squared residual in units of the observed map's variance about zero (0 for identical maps).
MapComparison compare_maps(const DopplerMap& model, const DopplerMap& observed, double sigma = 0);

struct SpectraCompareOptions {
  double instrumental_fwhm_kms = 0;  // Gaussian applied to the model before comparison
  bool fit_gamma = true;
  double gamma_search_kms = 300;     // |shift| searched (then refined by golden section)
  double fixed_shift_kms = 0;        // the shift used when fit_gamma is false
};

struct SpectraComparison {
  double correlation = 0;   // Pearson r of observed against the fitted model
  double scale = 0;         // flux scale s: observed ~ s model
  double shift_kms = 0;     // fitted velocity shift of the model (observed gamma - model gamma)
  double gamma_kms = 0;     // model gamma + shift: the systemic velocity of the data
  double chi2 = 0, chi2_reduced = 0;
  std::size_t n = 0;
  TrailedSpectra model_at_data;  // s M(v - shift) at the observed phases and velocities
  TrailedSpectra residual;       // observed - model_at_data
};

// Model spectra at the observed phases: linear interpolation in folded phase between the model's
// phases (periodic), then in velocity, shifted by `shift` and broadened by the instrument;
// zero outside the model's velocity axis.
TrailedSpectra model_at_observed(const TrailedSpectra& model, const TrailedSpectra& observed,
                                 double shift_kms, double instrumental_fwhm_kms);

// sigma: one per observed spectrum or one per data point, each > 0.
SpectraComparison compare_spectra(const TrailedSpectra& model, const TrailedSpectra& observed,
                                  const std::vector<double>& sigma,
                                  const SpectraCompareOptions& options = {});

double pearson_correlation(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace sphdisc::observe
