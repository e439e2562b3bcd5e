#pragma once
// Maximum-entropy Doppler tomography (Marsh & Horne 1988, Sect. 4; the regularisation of
// Skilling & Bryan 1984): of all positive maps I whose predicted spectra R I fit the data to a
// target reduced chi-squared, take the one of largest entropy relative to a default map D,
//   S(I) = sum_j [ I_j - D_j - I_j ln(I_j / D_j) ]                  (Skilling & Bryan 1984, Eq. 2)
//   chi^2(I) = sum_k ((R I)_k - d_k)^2 / sigma_k^2.
// It is found as the maximum of Q = alpha S - chi^2 / 2 for the Lagrange multiplier alpha at which
// chi^2 / N = C_aim: for fixed alpha Q is strictly concave, so its maximum is unique; it is
// computed by limited-memory BFGS in u = ln(I / D) (positivity for free), and alpha is lowered
// from a value at which I = D until chi^2 reaches the target, then bisected in ln alpha.
// The forward projection R and its adjoint are those of tomography.hpp (forward_project,
// back_project: the same two-bin kernel, linear_bin_weights), averaged over the exposure's phase
// width and over sub-pixels where map pixels are coarser than the spectral bins, and computed
// once per reconstruction as a sparse band of weights.
#include <string>
#include <vector>

#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

enum class MemDefault {
  kUniform,   // D = the mean flux per pixel that the data imply, everywhere
  kFloating,  // D = the current image blurred by a Gaussian (Marsh & Horne 1988; Horne 1985)
};
MemDefault parse_mem_default(const std::string& name);  // "uniform" | "floating"; InputError
std::string to_string(MemDefault d);

struct MemOptions {
  double target_chi2_reduced = 1.0;  // C_aim, chi^2 / N at the solution
  double chi2_tolerance = 0.01;      // stop when |chi^2/N / C_aim - 1| < this
  MemDefault default_map = MemDefault::kFloating;
  double blur_fwhm_pixels = 3.0;   // FWHM of the floating default's Gaussian, in map pixels
  int max_alpha_steps = 60;        // outer iterations (alpha updates)
  int max_bfgs_iterations = 400;   // inner iterations per alpha
  // Inner stop: |grad Q| / (alpha |grad S| + |grad chi^2/2|) in the entropy metric below this
  // (the converged solution is also required to be within 10x of it).
  double test_tolerance = 1e-2;
  int exposure_substeps = 0;       // 0: enough that one step smears < 1 map pixel at v_max
  int pixel_subdivision = 0;       // 0: ceil(map pixel / spectral bin) sub-pixels per side
};

// The linear model: map -> spectra at the data's phases, each averaged over its exposure.
class MemProjection {
 public:
  MemProjection(const MapGrid& grid, const VelocityAxis& velocity, std::vector<double> phases,
                std::vector<double> phase_widths, double gamma_kms, int exposure_substeps = 0,
                int pixel_subdivision = 0);
  // Spectra R I (flux[k * n_velocities + j]) for the image (image[iy * n + ix]).
  std::vector<double> forward(const std::vector<double>& image) const;
  // R^T s: exact adjoint of forward for the Euclidean products of both spaces.
  std::vector<double> adjoint(const std::vector<double>& spectra) const;
  // The same into caller-owned arrays of n_data() and grid().size() values.
  void forward(const double* image, double* spectra) const;
  void adjoint(const double* spectra, double* image) const;
  std::size_t n_data() const { return phases_.size() * static_cast<std::size_t>(velocity_.n); }
  const MapGrid& grid() const { return grid_; }
  int substeps() const { return substeps_; }
  int subdivision() const { return sub_; }

 private:
  void build_bands(const std::vector<double>& phase_widths);
  MapGrid grid_;
  VelocityAxis velocity_;
  std::vector<double> phases_;
  double gamma_;
  int substeps_ = 1, sub_ = 1;
  // R as one run of bins per (spectrum k, pixel j), index k * n_pixels + j: the run starts at
  // bin first_[.] and holds weights_[offset_[.] .. offset_[. + 1]). Memory: 12 bytes per
  // (spectrum, pixel) plus 8 per weight, the run being the pixel's smear over the exposure
  // plus 2 bins (U Gem, 28 spectra on 100^2 pixels: 2.1e6 weights, 20 MB).
  std::vector<int> first_;
  std::vector<std::size_t> offset_;
  std::vector<double> weights_;
};

struct MemResult {
  DopplerMap map;                 // flux per (km/s)^2
  DopplerMap default_map;         // the default D at the end
  TrailedSpectra predicted;       // R I at the data's phases: the fit, to be looked at
  double chi2 = 0;                // at the solution
  double chi2_reduced = 0;        // chi2 / N
  double entropy = 0;             // S(I) relative to D
  double alpha = 0;               // the Lagrange multiplier reached
  double test = 0;                // 0.5 |grad S/|grad S| - grad C/|grad C||^2, metric 1/I
  int alpha_steps = 0, bfgs_iterations = 0;
  int evaluations = 0;            // of Q and its gradient (one R and one R^T each)
  bool converged = false;         // target chi^2 reached to tolerance with TEST below tolerance
  std::string report;             // one line per alpha step: what was done
};

// Reconstructs a map on `grid` from `data` (its gamma, axis and phases). sigma holds one value per
// spectrum, or one per data point; every sigma must be > 0. phase_widths: one per spectrum, or
// empty for instantaneous exposures. Throws InputError for bad arguments; an unreached target is
// not an error but converged == false, with the floor it reached in the report.
MemResult mem_reconstruct(const TrailedSpectra& data, const std::vector<double>& sigma,
                          const std::vector<double>& phase_widths, const MapGrid& grid,
                          const MemOptions& options = {});

// Gaussian blur of an image on the grid (separable, FWHM in pixels; edges renormalised).
std::vector<double> gaussian_blur(const std::vector<double>& image, int n, double fwhm_pixels);

}  // namespace sphdisc::observe
