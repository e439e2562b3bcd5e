// Model against observation (see compare.hpp).
#include "sphdisc/observe/compare.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/observed.hpp"

namespace sphdisc::observe {

double pearson_correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n == 0 || b.size() != n) throw InputError("correlation: arrays of different sizes or empty");
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (!(saa > 0 && sbb > 0)) return 0.0;
  return sab / std::sqrt(saa * sbb);
}

namespace {
// Bilinear interpolation of a map at (vx, vy); 0 outside its pixel centres' hull.
double sample(const DopplerMap& m, double vx, double vy) {
  const MapGrid& g = m.grid;
  const double fx = (vx - g.centre(0)) / g.pixel_kms(), fy = (vy - g.centre(0)) / g.pixel_kms();
  if (fx < 0 || fy < 0 || fx > g.n - 1 || fy > g.n - 1) return 0.0;
  const int ix = std::min(static_cast<int>(fx), g.n - 2), iy = std::min(static_cast<int>(fy), g.n - 2);
  const double tx = fx - ix, ty = fy - iy;
  return (1 - tx) * (1 - ty) * m.at(ix, iy) + tx * (1 - ty) * m.at(ix + 1, iy) +
         (1 - tx) * ty * m.at(ix, iy + 1) + tx * ty * m.at(ix + 1, iy + 1);
}
}  // namespace

MapComparison compare_maps(const DopplerMap& model, const DopplerMap& observed, double sigma) {
  if (model.grid.n < 2 || observed.grid.n < 2) throw InputError("compare: empty map");
  const double vlim = std::min(model.grid.v_max_kms, observed.grid.v_max_kms);
  const MapGrid& g = observed.grid;
  MapComparison c;
  c.model_regridded = DopplerMap(g);
  c.observed_normalised = DopplerMap(g);
  c.residual = DopplerMap(g);
  std::vector<double> mv, ov;
  std::vector<std::size_t> idx;
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix) {
      const double vx = g.centre(ix), vy = g.centre(iy);
      if (std::abs(vx) > vlim || std::abs(vy) > vlim) continue;
      mv.push_back(sample(model, vx, vy));
      ov.push_back(observed.at(ix, iy));
      idx.push_back(static_cast<std::size_t>(iy) * g.n + ix);
    }
  if (mv.size() < 4) throw InputError("compare: the maps share fewer than 4 pixels");
  // Unit total flux over the common square: the maps' own units (fraction of line flux, or
  // continuum units of observed data) drop out.
  const double sm = std::accumulate(mv.begin(), mv.end(), 0.0);
  const double so = std::accumulate(ov.begin(), ov.end(), 0.0);
  if (!(sm > 0) || !(so > 0))
    throw InputError("compare: a map has no positive flux in the common velocity range");
  for (auto& v : mv) v /= sm;
  for (auto& v : ov) v /= so;
  double mm = 0, mo = 0, oo = 0;
  for (std::size_t i = 0; i < mv.size(); ++i) mm += mv[i] * mv[i], mo += mv[i] * ov[i], oo += ov[i] * ov[i];
  c.scale = mm > 0 ? mo / mm : 0;
  c.sigma = sigma > 0 ? sigma : std::sqrt(oo / ov.size());
  for (std::size_t i = 0; i < mv.size(); ++i) {
    const double r = ov[i] - c.scale * mv[i];
    c.chi2 += r * r / (c.sigma * c.sigma);
    c.model_regridded.image[idx[i]] = mv[i];
    c.observed_normalised.image[idx[i]] = ov[i];
    c.residual.image[idx[i]] = r;
  }
  c.n = mv.size();
  c.chi2_reduced = c.chi2 / c.n;
  c.correlation = pearson_correlation(mv, ov);
  return c;
}

TrailedSpectra model_at_observed(const TrailedSpectra& model, const TrailedSpectra& observed,
                                 double shift_kms, double fwhm_kms) {
  const std::size_t nmp = model.phases.size();
  const int nmv = model.velocity.n;
  if (nmp == 0 || nmv < 2) throw InputError("compare: the model has no spectra");
  // Instrumental broadening of the model: a Gaussian of the given FWHM, in model bins.
  std::vector<double> broad = model.flux;
  if (fwhm_kms > 0) {
    const double s = fwhm_kms / 2.354820045 / model.velocity.dv_kms;
    const int half = std::max(1, static_cast<int>(std::ceil(4 * s)));
    std::vector<double> k(2 * half + 1);
    double ks = 0;
    for (int i = -half; i <= half; ++i) ks += k[i + half] = std::exp(-0.5 * i * i / (s * s));
    for (auto& v : k) v /= ks;
    for (std::size_t p = 0; p < nmp; ++p)
      for (int j = 0; j < nmv; ++j) {
        double a = 0;
        for (int i = -half; i <= half; ++i)
          if (j + i >= 0 && j + i < nmv) a += k[i + half] * model.flux[p * nmv + j + i];
        broad[p * nmv + j] = a;
      }
  }
  // Model phases folded into [0, 1) and sorted, for periodic linear interpolation.
  std::vector<std::pair<double, std::size_t>> ph;
  for (std::size_t p = 0; p < nmp; ++p) ph.push_back({model.phases[p] - std::floor(model.phases[p]), p});
  std::sort(ph.begin(), ph.end());
  std::vector<double> centres(nmv);
  for (int j = 0; j < nmv; ++j) centres[j] = model.velocity.centre(j);
  const int nov = observed.velocity.n;
  std::vector<double> edges(nov + 1);
  for (int j = 0; j <= nov; ++j) edges[j] = observed.velocity.lower_edge(j) - shift_kms;
  // Each model spectrum resampled once onto the (shifted) observed bins: averaged over each bin
  // (integral of the linear interpolant) when the model's bins are finer than 3/4 of the
  // observed ones, else interpolated at the bin centres, so that a model on the observed axis
  // is reproduced exactly at zero shift. Bins off the model's axis get 0 (no emission there).
  const bool average = model.velocity.dv_kms < 0.75 * observed.velocity.dv_kms;
  std::vector<std::vector<double>> rebinned(nmp);
  for (std::size_t p = 0; p < nmp; ++p) {
    std::vector<double> y(broad.begin() + p * nmv, broad.begin() + (p + 1) * nmv);
    if (average) {
      rebinned[p] = rebin_linear(centres, y, edges);
    } else {
      rebinned[p].resize(nov);
      for (int j = 0; j < nov; ++j) {
        const double x = (observed.velocity.centre(j) - shift_kms - model.velocity.v_first_kms) /
                         model.velocity.dv_kms;
        if (x < 0 || x > nmv - 1) {
          rebinned[p][j] = 0;
          continue;
        }
        const int i = std::min(static_cast<int>(x), nmv - 2);
        const double t = x - i;
        rebinned[p][j] = (1 - t) * y[i] + t * y[i + 1];
      }
    }
    for (auto& v : rebinned[p])
      if (!std::isfinite(v)) v = 0.0;
  }
  TrailedSpectra out(observed.velocity, observed.phases, model.gamma_kms + shift_kms);
  for (std::size_t k = 0; k < observed.phases.size(); ++k) {
    const double f = observed.phases[k] - std::floor(observed.phases[k]);
    std::size_t a, b;
    double t;
    if (nmp == 1) {
      a = b = ph[0].second;
      t = 0;
    } else {
      auto it = std::upper_bound(ph.begin(), ph.end(), std::make_pair(f, std::size_t(-1)));
      const std::size_t i1 = (it == ph.end()) ? 0 : it - ph.begin();
      const std::size_t i0 = (i1 == 0) ? ph.size() - 1 : i1 - 1;
      double p0 = ph[i0].first, p1 = ph[i1].first, x = f;
      if (p1 <= p0) p1 += 1;  // wrap
      if (x < p0) x += 1;
      t = (p1 > p0) ? (x - p0) / (p1 - p0) : 0;
      a = ph[i0].second;
      b = ph[i1].second;
    }
    for (int j = 0; j < nov; ++j) out.at(k, j) = (1 - t) * rebinned[a][j] + t * rebinned[b][j];
  }
  return out;
}

namespace {
struct Fit {
  double chi2, scale;
};
Fit fit_scale(const TrailedSpectra& m, const TrailedSpectra& o, const std::vector<double>& w) {
  double mm = 0, mo = 0, oo = 0;
  for (std::size_t i = 0; i < o.flux.size(); ++i) {
    mm += w[i] * m.flux[i] * m.flux[i];
    mo += w[i] * m.flux[i] * o.flux[i];
    oo += w[i] * o.flux[i] * o.flux[i];
  }
  const double s = mm > 0 ? mo / mm : 0;
  return {std::max(0.0, oo - 2 * s * mo + s * s * mm), s};
}
}  // namespace

SpectraComparison compare_spectra(const TrailedSpectra& model, const TrailedSpectra& observed,
                                  const std::vector<double>& sigma,
                                  const SpectraCompareOptions& o) {
  const std::size_t np = observed.phases.size(), nv = observed.velocity.n, N = np * nv;
  if (N == 0) throw InputError("compare: no observed spectra");
  std::vector<double> w(N);
  if (sigma.size() != np && sigma.size() != N)
    throw InputError("compare: sigma must be one per spectrum or one per data point");
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j < nv; ++j) {
      const double s = sigma.size() == N ? sigma[k * nv + j] : sigma[k];
      if (!(s > 0)) throw InputError("compare: sigma of spectrum " + std::to_string(k + 1) + " is not > 0");
      w[k * nv + j] = 1 / (s * s);
    }
  auto chi2_at = [&](double shift) {
    return fit_scale(model_at_observed(model, observed, shift, o.instrumental_fwhm_kms), observed, w)
        .chi2;
  };
  double shift = o.fixed_shift_kms;
  if (o.fit_gamma) {
    // Scan at half the finer bin, then golden-section search in the best cell: chi2(shift) is
    // smooth on that scale (linear interpolation of smooth spectra) but may have several minima
    // over hundreds of km/s, which the scan sorts out.
    const double step = 0.5 * std::min(model.velocity.dv_kms, observed.velocity.dv_kms);
    const int n = static_cast<int>(std::ceil(o.gamma_search_kms / step));
    double best = 1e300;
    for (int i = -n; i <= n; ++i) {
      const double c = chi2_at(i * step);
      if (c < best) best = c, shift = i * step;
    }
    double a = shift - step, b = shift + step;
    const double gr = 0.6180339887498949;
    double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
    double f1 = chi2_at(x1), f2 = chi2_at(x2);
    for (int it = 0; it < 40 && b - a > 1e-4; ++it) {
      if (f1 < f2) {
        b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); f1 = chi2_at(x1);
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); f2 = chi2_at(x2);
      }
    }
    const double xm = 0.5 * (a + b);
    if (chi2_at(xm) < best) shift = xm;
  }
  SpectraComparison c;
  TrailedSpectra m = model_at_observed(model, observed, shift, o.instrumental_fwhm_kms);
  const Fit f = fit_scale(m, observed, w);
  for (auto& v : m.flux) v *= f.scale;
  c.scale = f.scale;
  c.shift_kms = shift;
  c.gamma_kms = model.gamma_kms + shift;
  c.n = N;
  c.residual = m;
  for (std::size_t i = 0; i < N; ++i) {
    c.residual.flux[i] = observed.flux[i] - m.flux[i];
    c.chi2 += w[i] * c.residual.flux[i] * c.residual.flux[i];
  }
  c.chi2_reduced = c.chi2 / N;
  c.correlation = pearson_correlation(m.flux, observed.flux);
  c.model_at_data = std::move(m);
  return c;
}

}  // namespace sphdisc::observe
