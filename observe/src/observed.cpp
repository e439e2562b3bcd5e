// Observed trailed spectra: continuum normalisation onto a common velocity
// grid, phase checks, phase binning; the readers are observed_ascii.cpp and
// observed_fits.cpp.
#include "sphdisc/observe/observed.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "observed_raw.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;
using detail::RawSpectrum;

double doppler_velocity_kms(double lambda, double lambda0) {
  const double r2 = (lambda / lambda0) * (lambda / lambda0);
  return kSpeedOfLightKms * (r2 - 1.0) / (r2 + 1.0);
}

double doppler_wavelength(double v_kms, double lambda0) {
  return lambda0 * std::sqrt((kSpeedOfLightKms + v_kms) / (kSpeedOfLightKms - v_kms));
}

namespace {

std::string fmt(double v, int prec = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

// Puts x in ascending order (reversing a descending one); a non-monotonic axis is an error.
void make_ascending(RawSpectrum& s) {
  if (s.x.size() < 2) throw InputError(s.where + ": fewer than 2 pixels");
  const bool descending = s.x[1] < s.x[0];
  if (descending) {
    std::reverse(s.x.begin(), s.x.end());
    std::reverse(s.f.begin(), s.f.end());
  }
  for (std::size_t i = 1; i < s.x.size(); ++i)
    if (!(s.x[i] > s.x[i - 1]))
      throw InputError(s.where + ": wavelength/velocity axis is not monotonic near value " +
                       fmt(s.x[i], 10) + " (expected strictly increasing or decreasing)");
}

// Least-squares polynomial in t = (v / 1000 km/s) through (v, f): conditioning stays good for
// |v| of a few thousand km/s at order <= 5. Returns coefficients, lowest order first.
Eigen::VectorXd fit_polynomial(const std::vector<double>& v, const std::vector<double>& f,
                               int order) {
  Eigen::MatrixXd a(v.size(), order + 1);
  Eigen::VectorXd b(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double t = v[i] / 1000.0;
    double p = 1;
    for (int k = 0; k <= order; ++k, p *= t) a(i, k) = p;
    b(i) = f[i];
  }
  return a.colPivHouseholderQr().solve(b);
}

double eval_polynomial(const Eigen::VectorXd& c, double v) {
  const double t = v / 1000.0;
  double s = 0;
  for (int k = static_cast<int>(c.size()) - 1; k >= 0; --k) s = s * t + c(k);
  return s;
}

// Normalises and rebins the raw spectra onto the common grid.
}  // namespace

namespace detail {

ObservedSpectra normalise_raw_spectra(std::vector<RawSpectrum> raws, bool wavelength_axis, double lambda0,
                                      const ObservedOptions& o, const std::string& source) {
  if (raws.empty()) throw InputError(source + ": no spectra");
  if (!(o.v_max_kms > 0)) throw InputError("velocity range: v_max must be > 0 km/s");
  if (o.continuum_order < 0 || o.continuum_order > 5)
    throw InputError("continuum order " + std::to_string(o.continuum_order) +
                     ": expected 0 to 5 (a low-order polynomial)");
  for (auto& s : raws) make_ascending(s);

  std::vector<std::string> where;
  std::vector<double> phases;
  for (const auto& s : raws) {
    where.push_back(s.where);
    phases.push_back(s.phase);
  }
  check_phase_sequence(phases, where);

  // Velocities of every pixel.
  std::vector<std::vector<double>> vel(raws.size());
  for (std::size_t k = 0; k < raws.size(); ++k) {
    vel[k] = raws[k].x;
    if (wavelength_axis)
      for (auto& v : vel[k]) v = doppler_velocity_kms(v, lambda0);
  }
  // Native pixel: the step nearest v = 0 in the first spectrum.
  double dv = o.dv_kms;
  if (!(dv > 0)) {
    const auto& v0 = vel[0];
    std::size_t i = std::lower_bound(v0.begin(), v0.end(), 0.0) - v0.begin();
    i = std::clamp<std::size_t>(i, 1, v0.size() - 1);
    dv = v0[i] - v0[i - 1];
  }
  const long nhalf = std::lround(o.v_max_kms / dv);
  if (nhalf < 2) throw InputError("velocity grid: v_max / dv = " + fmt(o.v_max_kms / dv) +
                                  " is too coarse (expected at least 2 bins each side)");
  const double vlim = (nhalf + 0.5) * dv;  // outer edge of the grid
  std::vector<double> centres, edges;
  for (long j = -nhalf; j <= nhalf; ++j) centres.push_back(j * dv);
  for (long j = -nhalf; j <= nhalf + 1; ++j) edges.push_back((j - 0.5) * dv);

  ContinuumMode mode = o.continuum;
  if (mode == ContinuumMode::kAuto)
    mode = wavelength_axis ? ContinuumMode::kDivide : ContinuumMode::kNone;

  ObservedSpectra out;
  out.source = source;
  out.velocity_kms = centres;
  out.rest_wavelength_A = lambda0;
  const std::size_t nv = centres.size();
  out.flux.assign(raws.size() * nv, 0.0);
  for (std::size_t k = 0; k < raws.size(); ++k) {
    const auto& s = raws[k];
    const auto& v = vel[k];
    if (v.front() > -vlim || v.back() < vlim) {
      std::string range =
          wavelength_axis
              ? fmt(s.x.front(), 7) + "-" + fmt(s.x.back(), 7) + " Angstrom do not cover the line at " +
                    fmt(lambda0, 7) + " Angstrom +- " + fmt(vlim, 5) + " km/s (" +
                    fmt(doppler_wavelength(-vlim, lambda0), 7) + "-" +
                    fmt(doppler_wavelength(vlim, lambda0), 7) + " Angstrom)"
              : fmt(v.front(), 6) + " to " + fmt(v.back(), 6) + " km/s do not cover +-" +
                    fmt(vlim, 5) + " km/s";
      throw InputError(s.where + ": spectrum range " + range +
                       "; check the rest wavelength or reduce the velocity range");
    }
    // Continuum pixel: inside a given band (input axis units), or by default just beyond the
    // grid on either side (see ObservedOptions::continuum_bands).
    auto in_band = [&](std::size_t i) {
      if (o.continuum_bands.empty())
        return std::abs(v[i]) > vlim + 1.5 * dv && std::abs(v[i]) < 2.5 * vlim;
      for (auto [lo, hi] : o.continuum_bands)
        if (s.x[i] >= std::min(lo, hi) && s.x[i] <= std::max(lo, hi)) return true;
      return false;
    };
    std::vector<double> cv, cf;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (in_band(i)) {
        cv.push_back(v[i]);
        cf.push_back(s.f[i]);
      }
    }
    std::vector<double> norm(v.size());
    double sigma_native = 0;
    const std::size_t need = 2 * (o.continuum_order + 1);
    if (mode != ContinuumMode::kNone) {
      if (cv.size() < need)
        throw InputError(s.where + ": the continuum bands hold " + std::to_string(cv.size()) +
                         " pixels; a polynomial of order " + std::to_string(o.continuum_order) +
                         " needs at least " + std::to_string(need));
      const Eigen::VectorXd c = fit_polynomial(cv, cf, o.continuum_order);
      for (std::size_t i = 0; i < v.size(); ++i) {
        const double cont = eval_polynomial(c, v[i]);
        if (mode == ContinuumMode::kDivide) {
          if (!(cont > 0) && std::abs(v[i]) <= vlim)
            throw InputError(s.where + ": the continuum fit is " + fmt(cont) + " at " +
                             fmt(v[i], 5) + " km/s; division needs a positive continuum "
                             "(choose other bands or subtract instead of dividing)");
          norm[i] = s.f[i] / cont - 1.0;
        } else {
          norm[i] = s.f[i] - cont;
        }
      }
    } else {
      norm = s.f;
    }
    // Noise: the rms about the continuum of the normalised flux in the continuum pixels, scaled to
    // the output bin by 1/sqrt(pixels per bin) for independent pixel noise.
    if (cv.size() >= need) {
      double ss = 0;
      std::size_t n = 0;
      double native = 0;
      // residual of the normalised flux about its own low-order fit (zero mean by construction
      // when the continuum was divided or subtracted; for mode none it removes a flat offset).
      std::vector<double> rv, rf;
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (in_band(i)) {
          rv.push_back(v[i]);
          rf.push_back(norm[i]);
          if (i > 0) {
            native += v[i] - v[i - 1];
            ++n;
          }
        }
      }
      const Eigen::VectorXd rc = fit_polynomial(rv, rf, o.continuum_order);
      for (std::size_t i = 0; i < rv.size(); ++i) {
        const double r = rf[i] - eval_polynomial(rc, rv[i]);
        ss += r * r;
      }
      const std::size_t dof = rv.size() - (o.continuum_order + 1);
      sigma_native = std::sqrt(ss / std::max<std::size_t>(dof, 1));
      native = n ? native / n : dv;
      out.sigma.push_back(sigma_native / std::sqrt(std::max(1.0, dv / native)));
    } else {
      out.sigma.push_back(0.0);
    }
    const auto row = rebin_linear(v, norm, edges);
    for (std::size_t j = 0; j < nv; ++j) out.flux[k * nv + j] = row[j];
    out.phase.push_back(s.phase);
    out.phase_width.push_back(o.phase_width >= 0 ? o.phase_width : s.width);
    out.names.push_back(s.name);
  }
  if (o.phase_bins > 0) return bin_phases(out, o.phase_bins);
  return out;
}

}  // namespace detail

void check_phase_sequence(const std::vector<double>& phases,
                          const std::vector<std::string>& where) {
  for (std::size_t k = 0; k < phases.size(); ++k)
    if (!std::isfinite(phases[k]))
      throw InputError(where[k] + ": phase is not a finite number");
  // Duplicates: the same folded phase twice (two spectra at one phase would be double weight on
  // one projection; more likely a copy-paste error in the list).
  std::vector<std::pair<double, std::size_t>> folded;
  for (std::size_t k = 0; k < phases.size(); ++k)
    folded.push_back({phases[k] - std::floor(phases[k]), k});
  std::sort(folded.begin(), folded.end());
  for (std::size_t k = 0; k + 1 < folded.size(); ++k) {
    double d = folded[k + 1].first - folded[k].first;
    if (d < 1e-6) {
      const auto a = std::min(folded[k].second, folded[k + 1].second);
      const auto b = std::max(folded[k].second, folded[k + 1].second);
      throw InputError(where[b] + ": duplicated phase " + fmt(phases[b], 8) + " (also at " +
                       where[a] + "); expected each spectrum at its own phase");
    }
  }
  if (folded.size() > 1 && folded.front().first + 1.0 - folded.back().first < 1e-6)
    throw InputError(where[folded.back().second] + ": duplicated phase " +
                     fmt(phases[folded.back().second], 8) + " (same as " +
                     where[folded.front().second] + " modulo 1)");
  // Order: time order means increasing phase, or a drop of more than half a cycle (a wrap from
  // ~0.95 to ~0.05 into the next cycle). A smaller drop is a list out of order.
  for (std::size_t k = 1; k < phases.size(); ++k) {
    const double d = phases[k] - phases[k - 1];
    if (d < 0 && d > -0.5)
      throw InputError(where[k] + ": phase " + fmt(phases[k], 8) + " follows " +
                       fmt(phases[k - 1], 8) +
                       " (unsorted phases: expected spectra in time order, phase increasing "
                       "except for a wrap from near 1 to near 0)");
  }
}

std::vector<double> rebin_linear(const std::vector<double>& x, const std::vector<double>& y,
                                 const std::vector<double>& edges) {
  // Integral of the piecewise-linear interpolant from x[0] to t, accumulated per segment.
  const std::size_t n = x.size();
  std::vector<double> cum(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) cum[i] = cum[i - 1] + 0.5 * (y[i] + y[i - 1]) * (x[i] - x[i - 1]);
  auto integral = [&](double t) {
    std::size_t i = std::upper_bound(x.begin(), x.end(), t) - x.begin();
    if (i == 0) return 0.0;
    if (i >= n) return cum[n - 1];
    const double h = x[i] - x[i - 1];
    const double u = t - x[i - 1];
    const double yt = y[i - 1] + (y[i] - y[i - 1]) * u / h;
    return cum[i - 1] + 0.5 * (y[i - 1] + yt) * u;
  };
  std::vector<double> out(edges.size() - 1);
  for (std::size_t j = 0; j + 1 < edges.size(); ++j) {
    const double a = edges[j], b = edges[j + 1];
    out[j] = (a < x.front() || b > x.back()) ? std::nan("")
                                             : (integral(b) - integral(a)) / (b - a);
  }
  return out;
}
ObservedSpectra read_observed(const std::string& path, const ObservedOptions& o) {
  if (!fs::exists(path)) throw InputError(path + ": file not found");
  return sniff_file_kind(path) == FileKind::kFits ? read_observed_fits(path, o)
                                                  : read_observed_ascii(path, o);
}

ObservedSpectra bin_phases(const ObservedSpectra& in, int n_bins) {
  if (n_bins < 1) throw InputError("phase binning: the number of bins must be >= 1");
  const std::size_t nv = in.n_velocities();
  ObservedSpectra out;
  out.source = in.source;
  out.velocity_kms = in.velocity_kms;
  out.rest_wavelength_A = in.rest_wavelength_A;
  std::vector<std::vector<std::size_t>> members(n_bins);
  for (std::size_t k = 0; k < in.n_phases(); ++k) {
    const double f = in.phase[k] - std::floor(in.phase[k]);
    members[std::min(n_bins - 1, static_cast<int>(f * n_bins))].push_back(k);
  }
  for (int b = 0; b < n_bins; ++b) {
    const auto& m = members[b];
    if (m.empty()) continue;
    out.phase.push_back((b + 0.5) / n_bins);
    out.phase_width.push_back(1.0 / n_bins);
    out.names.push_back("bin " + std::to_string(b + 1) + " (" + std::to_string(m.size()) +
                        " spectra)");
    double s2 = 0;
    for (auto k : m) s2 += in.sigma[k] * in.sigma[k];
    out.sigma.push_back(std::sqrt(s2) / m.size());  // mean of independent spectra
    for (std::size_t j = 0; j < nv; ++j) {
      double s = 0;
      for (auto k : m) s += in.at(k, j);
      out.flux.push_back(s / m.size());
    }
  }
  return out;
}

TrailedSpectra to_trailed_spectra(const ObservedSpectra& obs, double gamma_kms) {
  VelocityAxis axis;
  axis.v_first_kms = obs.velocity_kms.front();
  axis.dv_kms = obs.dv_kms();
  axis.n = static_cast<int>(obs.n_velocities());
  TrailedSpectra t(axis, obs.phase, gamma_kms);
  t.flux = obs.flux;
  return t;
}

}  // namespace sphdisc::observe
