// MEM's linear model R (mem.hpp): map -> spectra at the data's phases, each averaged over its
// exposure, precomputed once as a band of weights per (spectrum, pixel).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/mem.hpp"

namespace sphdisc::observe {
namespace {
constexpr double kTwoPi = 6.283185307179586;
}  // namespace

MemProjection::MemProjection(const MapGrid& grid, const VelocityAxis& velocity,
                             std::vector<double> phases, std::vector<double> phase_widths,
                             double gamma_kms, int exposure_substeps, int pixel_subdivision)
    : grid_(grid), velocity_(velocity), phases_(std::move(phases)), gamma_(gamma_kms) {
  if (grid_.n < 2 || !(grid_.v_max_kms > 0)) throw InputError("MEM: map grid must be n >= 2, v_max > 0");
  if (velocity_.n < 2 || !(velocity_.dv_kms > 0)) throw InputError("MEM: empty velocity axis");
  if (!phase_widths.empty() && phase_widths.size() != phases_.size())
    throw InputError("MEM: " + std::to_string(phase_widths.size()) + " phase widths for " +
                     std::to_string(phases_.size()) + " spectra");
  if (phase_widths.empty()) phase_widths.assign(phases_.size(), 0.0);
  // The forward projection shares each pixel's flux between the two bins around its v_r; a
  // pixel wider than a bin would leave bins between neighbouring pixels empty, so pixels are
  // cut into sub x sub sub-pixels no wider than a bin (flux per area kept: replication).
  sub_ = pixel_subdivision > 0
             ? pixel_subdivision
             : std::max(1, static_cast<int>(std::ceil(grid_.pixel_kms() / velocity_.dv_kms - 1e-6)));
  // An exposure of width w in phase smears a pixel at speed V over 2 pi w V in v_r; steps of
  // less than one map pixel at the map's corner speed sqrt(2) v_max make that smearing explicit
  // (Marsh & Horne 1988 integrate the projection over the exposure in the same way).
  const double wmax = *std::max_element(phase_widths.begin(), phase_widths.end());
  substeps_ = exposure_substeps > 0
                  ? exposure_substeps
                  : std::clamp(static_cast<int>(std::ceil(kTwoPi * wmax * std::sqrt(2.0) *
                                                          grid_.v_max_kms / grid_.pixel_kms())),
                               1, 32);
  build_bands(phase_widths);
}

// R is linear and the same for every image: it is computed once, as one run of consecutive
// bins per (spectrum, pixel) holding that pixel's weights summed over its sub-pixels and the
// exposure's sub-steps, each sub-pixel shared between its two bins by forward_project's kernel
// (linear_bin_weights). R I and R^T s then cost one pass over the weights each, instead of a
// projection of the sub-pixel grid at every sub-step.
void MemProjection::build_bands(const std::vector<double>& phase_widths) {
  const int n = grid_.n, nf = n * sub_, nv = velocity_.n;
  const std::size_t np = phases_.size(), m = grid_.size();
  const MapGrid fine{nf, grid_.v_max_kms};
  const double scale = fine.pixel_area() / velocity_.dv_kms / substeps_;
  std::vector<std::vector<double>> weights(np);
  std::vector<std::vector<std::uint32_t>> lengths(np);
  first_.assign(np * m, 0);
#pragma omp parallel for schedule(dynamic)
  for (std::size_t k = 0; k < np; ++k) {
    std::vector<double> c(substeps_), sn(substeps_);
    for (int s = 0; s < substeps_; ++s) {
      const double ph = phases_[k] + phase_widths[k] * ((s + 0.5) / substeps_ - 0.5);
      c[s] = std::cos(kTwoPi * ph);
      sn[s] = std::sin(kTwoPi * ph);
    }
    std::vector<double> acc(nv, 0.0);
    lengths[k].resize(m);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        int lo = nv, hi = -1;
        for (int s = 0; s < substeps_; ++s)
          for (int sy = 0; sy < sub_; ++sy)
            for (int sx = 0; sx < sub_; ++sx) {
              const BinWeights h = linear_bin_weights(
                  velocity_, gamma_ - fine.centre(ix * sub_ + sx) * c[s] + fine.centre(iy * sub_ + sy) * sn[s]);
              if (h.j0 >= 0 && h.j0 < nv) {
                acc[h.j0] += scale * h.w0;
                lo = std::min(lo, h.j0), hi = std::max(hi, h.j0);
              }
              if (h.j0 + 1 >= 0 && h.j0 + 1 < nv) {
                acc[h.j0 + 1] += scale * h.w1;
                lo = std::min(lo, h.j0 + 1), hi = std::max(hi, h.j0 + 1);
              }
            }
        const std::size_t p = k * m + static_cast<std::size_t>(iy) * n + ix;
        if (hi < lo) {
          lengths[k][p - k * m] = 0;
          continue;
        }
        first_[p] = lo;
        lengths[k][p - k * m] = static_cast<std::uint32_t>(hi - lo + 1);
        for (int j = lo; j <= hi; ++j) {
          weights[k].push_back(acc[j]);
          acc[j] = 0.0;
        }
      }
  }
  offset_.assign(np * m + 1, 0);
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j < m; ++j) offset_[k * m + j + 1] = offset_[k * m + j] + lengths[k][j];
  weights_.reserve(offset_.back());
  for (auto& w : weights) {
    weights_.insert(weights_.end(), w.begin(), w.end());
    std::vector<double>().swap(w);
  }
}

std::vector<double> MemProjection::forward(const std::vector<double>& image) const {
  std::vector<double> out(n_data(), 0.0);
  forward(image.data(), out.data());
  return out;
}

void MemProjection::forward(const double* image, double* out) const {
  const std::size_t np = phases_.size(), m = grid_.size(), nv = velocity_.n;
  // One spectrum per thread: each writes only its own row, in pixel order (bitwise the same
  // for any number of threads).
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < np; ++k) {
    double* row = out + k * nv;
    std::fill(row, row + nv, 0.0);
    for (std::size_t j = 0; j < m; ++j) {
      const double x = image[j];
      const std::size_t a = offset_[k * m + j], b = offset_[k * m + j + 1];
      if (x == 0.0 || a == b) continue;
      double* r = row + first_[k * m + j];
      for (std::size_t i = a; i < b; ++i) r[i - a] += weights_[i] * x;
    }
  }
}

std::vector<double> MemProjection::adjoint(const std::vector<double>& spectra) const {
  std::vector<double> out(grid_.size(), 0.0);
  adjoint(spectra.data(), out.data());
  return out;
}

void MemProjection::adjoint(const double* spectra, double* out) const {
  const std::size_t np = phases_.size(), m = grid_.size(), nv = velocity_.n;
  // Blocks of pixels, each summed over the spectra in order (spectrum-major, as the weights are
  // stored, so that both are read in sequence); every pixel's sum runs over k = 0, 1, ... in
  // the same order for any number of threads. The same weights as forward, so
  // <R m, s> = <m, R^T s> to rounding.
  constexpr std::size_t kBlock = 256;
  const std::ptrdiff_t nblocks = static_cast<std::ptrdiff_t>((m + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t b = 0; b < nblocks; ++b) {
    const std::size_t j0 = b * kBlock, j1 = std::min(m, j0 + kBlock);
    std::fill(out + j0, out + j1, 0.0);
    for (std::size_t k = 0; k < np; ++k) {
      const double* row = spectra + k * nv;
      for (std::size_t j = j0; j < j1; ++j) {
        const std::size_t a = offset_[k * m + j], e = offset_[k * m + j + 1];
        const double* s = row + first_[k * m + j];
        double sum = 0;
        for (std::size_t i = a; i < e; ++i) sum += weights_[i] * s[i - a];
        out[j] += sum;
      }
    }
  }
}

}  // namespace sphdisc::observe
