#pragma once
// Observed trailed spectra in: the FITS form (a 2D image on a linear wavelength or velocity axis,
// phases in a PHASES binary table or on a linear PHASE axis) and the ASCII form of published data
// sets (one "wavelength flux" file per spectrum plus a list file of "name phase [width]" lines, as
// Marsh's molly exports and PyDoppler's test data use). The result is continuum-normalised line
// emission on a uniform line-of-sight velocity grid, which is what Doppler tomography inverts.
//
// Every defect of the input (a missing listed file, a wavelength range that misses the line,
// duplicated or unsorted phases, NaN fluxes, no rest wavelength) is one InputError naming the file,
// the line / HDU / row and what was expected; nothing partial is returned.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

// Speed of light in km/s (CODATA, exact).
inline constexpr double kSpeedOfLightKms = 299792.458;

// Line-of-sight velocity of wavelength `lambda` for a line at rest wavelength `lambda0`: the
// special-relativistic radial Doppler formula v = c (r^2 - 1) / (r^2 + 1), r = lambda / lambda0
// (as PyDoppler uses; it differs from c (lambda - lambda0) / lambda0 by 0.15 km/s at 1000 km/s).
double doppler_velocity_kms(double lambda, double lambda0);
// Its inverse: lambda = lambda0 sqrt((c + v) / (c - v)).
double doppler_wavelength(double v_kms, double lambda0);

struct ObservedSpectra {
  std::string source;                // the FITS or list file it was read from
  std::vector<double> velocity_kms;  // bin centres, uniform, true line-of-sight velocity
  std::vector<double> phase;         // orbital phase at mid-exposure, as given (may exceed 1)
  std::vector<double> phase_width;   // exposure (or phase-bin) width in phase units, >= 0
  std::vector<std::string> names;    // spectrum file names, or "row k" for a FITS image
  // Continuum-normalised line flux, n_phases x n_velocities, phase-major; with continuum
  // division it is (F / F_cont - 1), i.e. in units of the local continuum.
  std::vector<double> flux;
  // One-sigma uncertainty per spectrum, estimated from the scatter about the continuum fit at the
  // output velocity resolution (0 where it could not be estimated, e.g. noise-free synthetic data).
  std::vector<double> sigma;
  double rest_wavelength_A = 0;  // 0 when the input was on a velocity axis and carried none

  std::size_t n_phases() const { return phase.size(); }
  std::size_t n_velocities() const { return velocity_kms.size(); }
  double dv_kms() const { return velocity_kms.size() > 1 ? velocity_kms[1] - velocity_kms[0] : 0; }
  double& at(std::size_t p, std::size_t v) { return flux[p * n_velocities() + v]; }
  double at(std::size_t p, std::size_t v) const { return flux[p * n_velocities() + v]; }
};

enum class ContinuumMode {
  kAuto,      // divide for a wavelength axis (raw observed), none for a velocity axis (line-only)
  kDivide,    // F / F_cont - 1
  kSubtract,  // F - F_cont
  kNone,
};

struct ObservedOptions {
  double rest_wavelength_A = 0;  // > 0 overrides RESTWAV; required for ASCII sets
  double v_max_kms = 1200;       // the grid spans [-v_max, +v_max] (the map's velocity range)
  double dv_kms = 0;             // grid spacing; 0: the native pixel at the rest wavelength
  ContinuumMode continuum = ContinuumMode::kAuto;
  int continuum_order = 2;  // polynomial order (PyDoppler uses 2 for this data set)
  // Continuum bands in Angstrom (or km/s for a velocity axis); empty: the pixels with
  // v_max + 2 dv < |v| < 2.5 v_max, i.e. just beyond the map's velocity range on both sides (for
  // v_max = 1200 km/s and H-alpha, 6497-6535 and 6590-6629 Angstrom, close to PyDoppler's bands
  // for U Gem). The outer limit keeps a low-order polynomial local: spectra whose response
  // falls towards the detector edges, as U Gem's do, are not fitted by one over the full range.
  std::vector<std::pair<double, double>> continuum_bands;
  double phase_width = -1;  // >= 0 overrides the exposure width of every spectrum
  int phase_bins = 0;       // > 0: average into this many equal bins of orbital phase
};

// Reads a FITS file (detected by its "SIMPLE  =" card) or an ASCII list file.
ObservedSpectra read_observed(const std::string& path, const ObservedOptions& options = {});
ObservedSpectra read_observed_ascii(const std::string& list_path, const ObservedOptions& options = {});
ObservedSpectra read_observed_fits(const std::string& path, const ObservedOptions& options = {});

// Averages spectra into `n_bins` equal bins of folded phase; a bin's phase is its centre and its
// width the bin width; empty bins are dropped.
ObservedSpectra bin_phases(const ObservedSpectra& in, int n_bins);

// The phase checks of the readers, reusable: values in time order must increase, a decrease of more
// than half a cycle being read as the start of the next cycle (folded phases); a repeat of the same
// phase (mod 1, within 1e-6) is a duplicate. `where(k)` names entry k in the message.
void check_phase_sequence(const std::vector<double>& phases,
                          const std::vector<std::string>& where);

// Integral-preserving rebinning of a piecewise-linear function (x ascending) onto bins with the
// given edges; a bin not fully inside [x.front(), x.back()] gets NaN.
std::vector<double> rebin_linear(const std::vector<double>& x, const std::vector<double>& y,
                                 const std::vector<double>& edges);

// The spectra as the tomography operators take them (tomography.hpp): the same uniform axis and
// phases, with the systemic velocity the projections use.
TrailedSpectra to_trailed_spectra(const ObservedSpectra& obs, double gamma_kms);

}  // namespace sphdisc::observe
