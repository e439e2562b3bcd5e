#pragma once
// Shared by the fit's sources (fit_model.cpp: the model's spectra; fit.cpp: the optimiser and
// its errors; fit_files.cpp: files in and out), not part of the library's interface.
#include <array>
#include <limits>

#include "sphdisc/observe/fit.hpp"

namespace sphdisc::observe::fit_detail {
using Params = std::array<double, kFitParameterCount>;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Default bounds, and the typical size of each parameter's error, which sets the optimiser's
// variable scaling and the finite-difference steps (1e-3 of it: far below any error, far above
// rounding, since the profiles are smooth in every parameter: exact erf bin integrals).
//                   gamma phase0 scale  i   rho   T  fwhm  sec  R    Q  shadow polar
constexpr Params kLo{-1000, -0.5, 0,    1,  -5,  -5,  0,    0,  -5,  -5,  0,    0};
constexpr Params kHi{1000,  0.5,  kInf, 90,  5,   5,  1000, 10,  5,   5,  30,   20};
constexpr Params kTypical{10, 0.01, 1,  1,  0.1, 0.1, 10, 0.01, 0.1, 0.1, 1,    0.1};

// The disc's spectra at the last parameters they were computed for: the face's parameters
// (secondary, shadow, polar) and the scale do not change them, so a step in those alone (a
// finite difference, the curvature's columns) costs the face's few hundred emitters, not the disc.
struct DiscCache {
  bool valid = false;
  Params key{};
  TrailedSpectra disc;
};
// Whether a parameter changes the disc's spectra (all but the face's and the scale do).
inline bool changes_disc(int id) {
  return id != kFitSecondary && id != kFitShadow && id != kFitPolar && id != kFitScale;
}
// Whether p and q give the same disc spectra (all but the face's parameters and the scale equal).
bool same_disc(const Params& p, const Params& q);

// Model spectra at p without the flux scale, averaged over exposures and snapshots; with a cache,
// the disc's part is reused when only the face's parameters changed.
TrailedSpectra predict_unscaled(const FitProblem& pr, const FitOptions& o, const Params& p,
                                DiscCache* cache = nullptr);
}  // namespace sphdisc::observe::fit_detail
