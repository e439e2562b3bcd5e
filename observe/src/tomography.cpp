#include "sphdisc/observe/tomography.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>

#include "sphdisc/error.hpp"

namespace sphdisc::observe {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;

// FFTW's planner is not thread-safe (fftw_execute is): plans are made and
// destroyed under this lock, so FBP may be called from several threads.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// Shared kernel of back_project and filtered_back_projection: for each pixel,
// sum over phases of factor[k] * (spectrum k linearly interpolated at v_r).
DopplerMap interpolate_back(const TrailedSpectra& s, const MapGrid& grid,
                            const std::vector<double>& factor) {
  DopplerMap map(grid);
  const int n = grid.n, nv = s.velocity.n;
  const std::size_t np = s.phases.size();
  std::vector<double> c(np), sn(np);
  for (std::size_t k = 0; k < np; ++k) {
    c[k] = std::cos(kTwoPi * s.phases[k]);
    sn[k] = std::sin(kTwoPi * s.phases[k]);
  }
#pragma omp parallel for schedule(static)
  for (int iy = 0; iy < n; ++iy) {
    const double vy = grid.centre(iy);
    for (int ix = 0; ix < n; ++ix) {
      const double vx = grid.centre(ix);
      double sum = 0;
      for (std::size_t k = 0; k < np; ++k) {
        const BinWeights h = linear_bin_weights(s.velocity, s.gamma_kms - vx * c[k] + vy * sn[k]);
        const double* row = &s.flux[k * nv];
        double v = 0;
        if (h.j0 >= 0 && h.j0 < nv) v += h.w0 * row[h.j0];
        if (h.j0 + 1 >= 0 && h.j0 + 1 < nv) v += h.w1 * row[h.j0 + 1];
        sum += factor[k] * v;
      }
      map.at(ix, iy) = sum;
    }
  }
  return map;
}

double window_value(FbpWindow w, double x) {
  // x = frequency / (cutoff * Nyquist)
  if (x > 1.0) return 0.0;
  switch (w) {
    case FbpWindow::RamLak: return 1.0;
    case FbpWindow::SheppLogan: return x == 0 ? 1.0 : std::sin(0.5 * M_PI * x) / (0.5 * M_PI * x);
    case FbpWindow::Cosine: return std::cos(0.5 * M_PI * x);
    case FbpWindow::Hamming: return 0.54 + 0.46 * std::cos(M_PI * x);
    case FbpWindow::Hann: return 0.5 * (1.0 + std::cos(M_PI * x));
  }
  return 1.0;
}

}  // namespace

VelocityAxis VelocityAxis::symmetric(double v_max_kms, int n) {
  VelocityAxis a;
  a.n = n;
  a.dv_kms = 2.0 * v_max_kms / n;
  a.v_first_kms = -v_max_kms + 0.5 * a.dv_kms;
  return a;
}

BinWeights linear_bin_weights(const VelocityAxis& a, double v) {
  const double u = (v - a.v_first_kms) / a.dv_kms;
  if (!(u > -2.0 && u < a.n + 1.0)) return {-2, 0.0, 0.0};  // off the axis (and no int overflow)
  const double f = std::floor(u);
  const double t = u - f;
  return {static_cast<int>(f), 1.0 - t, t};
}

double doppler_radial_velocity(double vx, double vy, double phase, double gamma_kms) {
  return gamma_kms - vx * std::cos(kTwoPi * phase) + vy * std::sin(kTwoPi * phase);
}

TrailedSpectra forward_project(const DopplerMap& map, const VelocityAxis& velocity,
                               const std::vector<double>& phases, double gamma_kms) {
  TrailedSpectra s(velocity, phases, gamma_kms);
  const MapGrid& g = map.grid;
  const double scale = g.pixel_area() / velocity.dv_kms;  // pixel flux -> flux per km/s
  const int nv = velocity.n;
  // One phase per thread: each writes only its own spectrum.
#pragma omp parallel for schedule(dynamic)
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const double c = std::cos(kTwoPi * phases[k]), sn = std::sin(kTwoPi * phases[k]);
    double* row = &s.flux[k * nv];
    for (int iy = 0; iy < g.n; ++iy) {
      const double vy = g.centre(iy);
      for (int ix = 0; ix < g.n; ++ix) {
        const double m = map.at(ix, iy);
        if (m == 0.0) continue;
        const BinWeights h = linear_bin_weights(velocity, gamma_kms - g.centre(ix) * c + vy * sn);
        if (h.j0 >= 0 && h.j0 < nv) row[h.j0] += scale * h.w0 * m;
        if (h.j0 + 1 >= 0 && h.j0 + 1 < nv) row[h.j0 + 1] += scale * h.w1 * m;
      }
    }
  }
  return s;
}

DopplerMap back_project(const TrailedSpectra& spectra, const MapGrid& grid) {
  const double scale = grid.pixel_area() / spectra.velocity.dv_kms;
  return interpolate_back(spectra, grid, std::vector<double>(spectra.phases.size(), scale));
}

FbpWindow parse_fbp_window(const std::string& name) {
  if (name == "ram-lak" || name == "ramlak" || name == "none") return FbpWindow::RamLak;
  if (name == "shepp-logan") return FbpWindow::SheppLogan;
  if (name == "cosine") return FbpWindow::Cosine;
  if (name == "hamming") return FbpWindow::Hamming;
  if (name == "hann" || name == "hanning") return FbpWindow::Hann;
  throw InputError("window: '" + name +
                   "' is not one of ram-lak, shepp-logan, cosine, hamming, hann");
}

std::string to_string(FbpWindow w) {
  switch (w) {
    case FbpWindow::RamLak: return "ram-lak";
    case FbpWindow::SheppLogan: return "shepp-logan";
    case FbpWindow::Cosine: return "cosine";
    case FbpWindow::Hamming: return "hamming";
    case FbpWindow::Hann: return "hann";
  }
  return "?";
}

std::vector<double> projection_phase_weights(const std::vector<double>& phases) {
  const std::size_t n = phases.size();
  std::vector<double> w(n, 0.0);
  if (n == 0) return w;
  if (n == 1) {
    w[0] = 0.5;
    return w;
  }
  // Projection angle modulo half an orbit, sorted; each phase gets half the
  // gap to each neighbour on that circle of circumference 0.5.
  std::vector<double> a(n);
  for (std::size_t k = 0; k < n; ++k) {
    double m = std::fmod(phases[k], 0.5);
    if (m < 0) m += 0.5;
    a[k] = m;
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return a[i] < a[j]; });
  for (std::size_t r = 0; r < n; ++r) {
    const double prev = a[order[(r + n - 1) % n]] - (r == 0 ? 0.5 : 0.0);
    const double next = a[order[(r + 1) % n]] + (r == n - 1 ? 0.5 : 0.0);
    w[order[r]] = 0.5 * (next - prev);
  }
  return w;
}

TrailedSpectra ramp_filter(const TrailedSpectra& s, FbpWindow window, double cutoff) {
  if (!(cutoff > 0 && cutoff <= 1)) throw InputError("fbp cutoff: must be in (0, 1]");
  const int nv = s.velocity.n;
  const double dv = s.velocity.dv_kms;
  // Zero-pad to a power of two >= 2 nv so that the circular convolution of the
  // FFT equals the linear one over the whole axis.
  int L = 1;
  while (L < 2 * nv) L *= 2;
  const int nf = L / 2 + 1;
  double* buf = fftw_alloc_real(L);
  fftw_complex* spec = fftw_alloc_complex(nf);
  fftw_plan fwd, inv;
  {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fwd = fftw_plan_dft_r2c_1d(L, buf, spec, FFTW_ESTIMATE);
    inv = fftw_plan_dft_c2r_1d(L, spec, buf, FFTW_ESTIMATE);
  }

  // Band-limited ramp in the velocity domain (Kak & Slaney 1988, Eq. 3.61):
  // h(0) = 1/(4 dv^2), h(m odd) = -1/(m pi dv)^2, h(m even) = 0. Sampling it,
  // rather than |f| itself, gets the zero frequency right (no DC offset).
  for (int m = 0; m < L; ++m) {
    const int d = m <= L / 2 ? m : L - m;
    buf[m] = d == 0 ? 1.0 / (4 * dv * dv) : (d % 2 ? -1.0 / std::pow(d * M_PI * dv, 2) : 0.0);
  }
  fftw_execute(fwd);
  std::vector<double> H(nf);
  for (int k = 0; k < nf; ++k) {
    const double x = static_cast<double>(k) / (nf - 1) / cutoff;  // f / (cutoff f_Nyquist)
    // h is real and even, so its transform is real; dv turns the sum into the
    // convolution integral, 1/L normalises FFTW's inverse.
    H[k] = spec[k][0] * dv / L * window_value(window, x);
  }
  TrailedSpectra out = s;
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    std::fill(buf, buf + L, 0.0);
    std::copy(&s.flux[k * nv], &s.flux[k * nv] + nv, buf);
    fftw_execute(fwd);
    for (int f = 0; f < nf; ++f) {
      spec[f][0] *= H[f];
      spec[f][1] *= H[f];
    }
    fftw_execute(inv);
    std::copy(buf, buf + nv, &out.flux[k * nv]);
  }
  {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fftw_destroy_plan(fwd);
    fftw_destroy_plan(inv);
  }
  fftw_free(buf);
  fftw_free(spec);
  return out;
}

DopplerMap filtered_back_projection(const TrailedSpectra& s, const MapGrid& grid,
                                    FbpWindow window, double cutoff) {
  if (s.phases.empty() || s.velocity.n < 2) throw InputError("fbp: no spectra to back-project");
  const TrailedSpectra q = ramp_filter(s, window, cutoff);
  std::vector<double> factor = projection_phase_weights(s.phases);
  for (double& f : factor) f *= kTwoPi;
  return interpolate_back(q, grid, factor);
}

}  // namespace sphdisc::observe
