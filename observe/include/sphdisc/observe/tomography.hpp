#pragma once
// Doppler tomography operators (Marsh & Horne 1988), reusable by every method
// that reconstructs a map from trailed spectra: filtered back-projection here,
// maximum entropy on top of forward_project / back_project.
//
// Conventions (docs/conventions.md "Observer, phases and Doppler coordinates"):
//   a map pixel at Doppler velocity (Vx, Vy) emits, at orbital phase phi, at the
//   radial velocity  v_r(phi) = gamma - Vx cos(2 pi phi) + Vy sin(2 pi phi).
// Units: velocities in km/s, phases in cycles (phase 0 = inferior conjunction of
// the secondary). Spectra are flux densities per km/s; maps are flux densities
// per (km/s)^2, so that the sum of map * pixel area is the total line flux and
// the integral of a spectrum over velocity is the flux at that phase.
#include <cstddef>
#include <string>
#include <vector>

namespace sphdisc::observe {

// Evenly spaced velocity bins; bin j covers centre(j) -+ dv/2.
struct VelocityAxis {
  double v_first_kms = 0;  // centre of bin 0
  double dv_kms = 1;       // bin width
  int n = 0;

  double centre(int j) const { return v_first_kms + dv_kms * j; }
  double lower_edge(int j) const { return centre(j) - 0.5 * dv_kms; }
  // n bins symmetric about 0 covering [-v_max, v_max].
  static VelocityAxis symmetric(double v_max_kms, int n);
};

// A square grid of n x n pixels covering [-v_max, v_max]^2 in (Vx, Vy); pixel
// (ix, iy) is stored at image[iy * n + ix], Vx along ix, Vy along iy.
struct MapGrid {
  int n = 0;
  double v_max_kms = 0;

  double pixel_kms() const { return 2.0 * v_max_kms / n; }
  double centre(int i) const { return -v_max_kms + (i + 0.5) * pixel_kms(); }
  double pixel_area() const { return pixel_kms() * pixel_kms(); }
  std::size_t size() const { return static_cast<std::size_t>(n) * n; }
};

struct DopplerMap {
  MapGrid grid;
  std::vector<double> image;  // flux per (km/s)^2, image[iy * n + ix]

  explicit DopplerMap(const MapGrid& g = {}) : grid(g), image(g.size(), 0.0) {}
  double& at(int ix, int iy) { return image[static_cast<std::size_t>(iy) * grid.n + ix]; }
  double at(int ix, int iy) const { return image[static_cast<std::size_t>(iy) * grid.n + ix]; }
};

// Spectra at arbitrary (not necessarily evenly spaced) phases, all on one axis.
// Line profiles are the same object with a few phases.
struct TrailedSpectra {
  VelocityAxis velocity;
  std::vector<double> phases;  // one per spectrum
  double gamma_kms = 0;        // systemic velocity used by the projections
  std::vector<double> flux;    // per km/s, flux[k * velocity.n + j] for phase k, bin j

  TrailedSpectra() = default;
  TrailedSpectra(const VelocityAxis& v, std::vector<double> ph, double gamma)
      : velocity(v), phases(std::move(ph)), gamma_kms(gamma),
        flux(phases.size() * static_cast<std::size_t>(v.n), 0.0) {}
  double& at(std::size_t k, int j) { return flux[k * velocity.n + j]; }
  double at(std::size_t k, int j) const { return flux[k * velocity.n + j]; }
};

// Radial velocity of the Doppler point (Vx, Vy) at a phase (Marsh & Horne 1988).
double doppler_radial_velocity(double vx, double vy, double phase, double gamma_kms);

// The kernel of forward_project and back_project: the bins j0 and j0 + 1 around velocity v and
// their linear-interpolation weights w0 + w1 = 1; a bin outside [0, n) is no bin (the S-wave left
// the axis there). One definition, so that MEM's precomputed projection is the same operator.
struct BinWeights {
  int j0;
  double w0, w1;
};
BinWeights linear_bin_weights(const VelocityAxis& axis, double v_kms);

// Forward projection R: map -> trailed spectra. Each pixel's flux (image * pixel
// area) is shared between the two velocity bins around its v_r by linear
// interpolation, then divided by the bin width (flux per km/s): a discrete
// Radon transform along the S-waves.
TrailedSpectra forward_project(const DopplerMap& map, const VelocityAxis& velocity,
                               const std::vector<double>& phases, double gamma_kms);

// Back-projection, the exact adjoint R^T of forward_project: for every map m and
// spectra s,  sum(R m * s) == sum(m * R^T s)  to rounding (the same weights are
// used). It is a map on `grid` from spectra on any axis and phases.
DopplerMap back_project(const TrailedSpectra& spectra, const MapGrid& grid);

// Windows applied to the ramp |f| of filtered back-projection; the cut-off is a
// fraction of the Nyquist frequency (1 = none).
enum class FbpWindow { RamLak, SheppLogan, Cosine, Hamming, Hann };
FbpWindow parse_fbp_window(const std::string& name);  // throws InputError
std::string to_string(FbpWindow w);

// Quadrature weights in phase for back-projection: a spectrum at phi and one at
// phi + 0.5 sample the same projection mirrored, so the weights are half the
// gaps between neighbouring phases taken modulo 0.5 (they sum to 0.5).
std::vector<double> projection_phase_weights(const std::vector<double>& phases);

// Ramp-filters each spectrum (band-limited ramp of Kak & Slaney, built in the
// velocity domain so that the zero frequency is right, applied with FFTW on a
// zero-padded axis), times the window.
TrailedSpectra ramp_filter(const TrailedSpectra& spectra, FbpWindow window, double cutoff = 1.0);

// Filtered back-projection (Marsh & Horne 1988, Sect. 3): the inverse Radon
// transform  I(V) = 2 pi sum_k w_k q_k(v_r(V, phi_k))  with q the ramp-filtered
// spectra and w_k the projection_phase_weights. Needs phases covering at least
// half an orbit for a faithful map.
DopplerMap filtered_back_projection(const TrailedSpectra& spectra, const MapGrid& grid,
                                    FbpWindow window = FbpWindow::Hann, double cutoff = 1.0);

}  // namespace sphdisc::observe
