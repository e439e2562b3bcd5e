// Maximum-entropy Doppler tomography: see mem.hpp for the method and its references.
#include "sphdisc/observe/mem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <numeric>
#include <random>

#include "sphdisc/error.hpp"

namespace sphdisc::observe {
namespace {
std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}
}  // namespace

MemDefault parse_mem_default(const std::string& name) {
  if (name == "uniform") return MemDefault::kUniform;
  if (name == "floating") return MemDefault::kFloating;
  throw InputError("MEM default '" + name + "': expected 'uniform' or 'floating'");
}
std::string to_string(MemDefault d) { return d == MemDefault::kUniform ? "uniform" : "floating"; }

std::vector<double> gaussian_blur(const std::vector<double>& image, int n, double fwhm_pixels) {
  if (!(fwhm_pixels > 0)) return image;
  const double s = fwhm_pixels / 2.354820045;  // FWHM = 2 sqrt(2 ln 2) sigma
  const int half = std::max(1, static_cast<int>(std::ceil(3 * s)));
  std::vector<double> k(2 * half + 1);
  for (int i = -half; i <= half; ++i) k[i + half] = std::exp(-0.5 * i * i / (s * s));
  std::vector<double> tmp(image.size()), out(image.size());
  // Rows then columns; each output divided by the kernel weight that fell inside the map, so that
  // a flat image stays flat up to the edges.
#pragma omp parallel for schedule(static)
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double a = 0, w = 0;
      for (int i = std::max(-half, -x); i <= std::min(half, n - 1 - x); ++i) {
        a += k[i + half] * image[y * n + x + i];
        w += k[i + half];
      }
      tmp[y * n + x] = a / w;
    }
#pragma omp parallel for schedule(static)
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double a = 0, w = 0;
      for (int i = std::max(-half, -y); i <= std::min(half, n - 1 - y); ++i) {
        a += k[i + half] * tmp[(y + i) * n + x];
        w += k[i + half];
      }
      out[y * n + x] = a / w;
    }
  return out;
}

namespace {

constexpr double kUFloor = -30.0;  // I = D e^-30 ~ 1e-13 D: no flux
constexpr double kUMax = 200.0;    // exp overflow guard for a wild trial step

// Q(u) = -alpha S + chi^2 / 2 and its gradient in u = ln(I / D).
struct Objective {
  const MemProjection& R;
  const std::vector<double>& d;
  const std::vector<double>& w;  // 1 / sigma^2
  std::vector<double> D;
  double alpha = 1;
  std::vector<double> normal_diag;  // estimate of diag(R^T W R), for the preconditioner

  struct Eval {
    double f = 0, chi2 = 0, entropy = 0, test = 1;
    // Stationarity of Q at this alpha, in the entropy metric: |alpha a + b| / (alpha |a| + |b|),
    // 0 at the maximum of Q (TEST alone is blind to alpha: it is 0 wherever the gradients are
    // parallel, also at the maximum for another alpha).
    double stationarity = 1;
    std::vector<double> grad, image;
  };
  Eval operator()(const std::vector<double>& u) const {
    Eval e;
    const std::size_t m = u.size();
    e.image.resize(m);
    // exp(u) may underflow to 0 for pixels the data drive to zero (u ~ -g/alpha can be -1e3):
    // then I = 0 and that pixel's gradient is 0, consistently; only overflow is guarded.
    for (std::size_t j = 0; j < m; ++j) e.image[j] = D[j] * std::exp(std::min(u[j], kUMax));
    std::vector<double> r = R.forward(e.image);
    for (std::size_t k = 0; k < r.size(); ++k) {
      r[k] -= d[k];
      e.chi2 += w[k] * r[k] * r[k];
      r[k] *= w[k];
    }
    const std::vector<double> g = R.adjoint(r);  // d(chi^2/2)/dI
    e.grad.resize(m);
    double aa = 0, bb = 0, ab = 0, gg = 0;
    for (std::size_t j = 0; j < m; ++j) {
      const double I = e.image[j];
      e.entropy += I - D[j] - (I > 0 ? I * u[j] : 0.0);  // Skilling & Bryan (1984) Eq. 2, I = D e^u
      e.grad[j] = I * (alpha * u[j] + g[j]);
      // TEST in the entropy metric (1/I): a = sqrt(I) grad S, b = sqrt(I) grad(chi^2/2).
      const double a = -u[j], b = g[j];
      aa += I * a * a;
      bb += I * b * b;
      ab += I * a * b;
      gg += I * (alpha * u[j] + g[j]) * (alpha * u[j] + g[j]);
    }
    const double scale = alpha * std::sqrt(aa) + std::sqrt(bb);
    e.stationarity = scale > 0 ? std::sqrt(gg) / scale : 0.0;
    e.f = -alpha * e.entropy + 0.5 * e.chi2;
    // 0.5 |a/|a| - b/|b||^2 = 1 - cos(a, b): 0 when alpha grad S = grad chi^2/2 (the optimum).
    e.test = (aa > 0 && bb > 0) ? 1.0 - ab / std::sqrt(aa * bb) : 1.0;
    return e;
  }
};

// The maximum of Q for one alpha and one default: limited-memory BFGS (Nocedal & Wright 2006,
// Alg. 7.4/7.5) with a backtracking Armijo search, in the scaled variables v = u / p with p_j = (alpha I_j + I_j^2 diag(R^T W R)_j)^-1/2, fixed for
// the call: the diagonal of the Gauss-Newton Hessian in u, so that the scaled problem has unit
// curvature along every pixel and the orders of magnitude between bright and empty pixels do not
// have to be learnt by the BFGS updates. The step is capped at |du| <= 2 so that exp(u) cannot
// overflow on a bad first guess.
// Written here rather than taken from LBFGS++ (liblbfgspp-dev), measured on the U Gem map
// (docs/performance.md): LBFGS++'s L-BFGS and L-BFGS-B scale the whole step, with no per-pixel
// clip, and after the floating-default updates their solves end (line search failed, or
// hundreds of iterations) at stationarity 0.02-0.3, above the 0.01 asked; this one reaches it
// in 4-26 iterations per solve there, with 4-19 times fewer evaluations in all.
struct SolveOutcome {
  Objective::Eval e;
  int iterations = 0, evaluations = 0;
  bool stuck = false;
};

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

SolveOutcome maximise_q(const Objective& obj, std::vector<double>& u, int max_iter, double test_tol) {
  SolveOutcome out;
  int& iterations = out.iterations;
  bool& stuck = out.stuck;
  const int mem = 30;
  std::deque<std::vector<double>> S, Y;  // in scaled variables
  std::deque<double> rho;
  Objective::Eval& e = out.e;
  e = obj(u);
  ++out.evaluations;
  const std::size_t n = u.size();
  std::vector<double> p(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double I = e.image[j];
    p[j] = 1.0 / std::sqrt(obj.alpha * I + I * I * obj.normal_diag[j] + 1e-300);
  }
  std::vector<double> gv(n);
  auto scaled_grad = [&](const Objective::Eval& ev) {
    for (std::size_t j = 0; j < n; ++j) gv[j] = p[j] * ev.grad[j];
  };
  scaled_grad(e);
  int failures = 0;
  for (int it = 0; it < max_iter; ++it) {
    if (e.stationarity < test_tol) break;
    std::vector<double> q = gv;
    std::vector<double> a(S.size());
    for (int i = static_cast<int>(S.size()) - 1; i >= 0; --i) {
      a[i] = rho[i] * dot(S[i], q);
      for (std::size_t j = 0; j < n; ++j) q[j] -= a[i] * Y[i][j];
    }
    if (!S.empty()) {
      const double gamma = dot(S.back(), Y.back()) / dot(Y.back(), Y.back());
      for (auto& v : q) v *= gamma;
    }
    for (std::size_t i = 0; i < S.size(); ++i) {
      const double b = rho[i] * dot(Y[i], q);
      for (std::size_t j = 0; j < n; ++j) q[j] += S[i][j] * (a[i] - b);
    }
    // Direction in v: -q; in u: -p q.
    double gp = -dot(gv, q);
    if (!(gp < 0)) {
      S.clear(); Y.clear(); rho.clear();
      q = gv;
      gp = -dot(gv, q);
    }
    // Each pixel's step is clipped to |du| <= 2 (exp overflow on a bad step), and u is kept
    // >= kUFloor: I = D e^-30 ~ 1e-13 D is no flux, and a pixel far below it would ask for a huge
    // Newton step back up that, were the whole step scaled instead, would stall every pixel.
    double step = 1.0;
    std::vector<double> un(n);
    Objective::Eval en;
    bool ok = false;
    for (int ls = 0; ls < 30; ++ls) {
      for (std::size_t j = 0; j < n; ++j)
        un[j] = std::max(kUFloor, u[j] + std::clamp(-step * p[j] * q[j], -2.0, 2.0));
      // Armijo on the step actually taken (clipping and the floor change it).
      gp = 0;
      for (std::size_t j = 0; j < n; ++j) gp += e.grad[j] * (un[j] - u[j]);
      gp /= step;
      if (!(gp < 0)) {
        step *= 0.5;
        continue;
      }
      en = obj(un);
      ++out.evaluations;
      if (en.f <= e.f + 1e-4 * step * gp) {
        ok = true;
        break;
      }
      step *= 0.5;
    }
    ++iterations;
    if (!ok) {
      // No decrease along this direction: restart from the scaled gradient once, then give up
      // (the objective is flat to rounding).
      if (++failures > 1 || S.empty()) {
        stuck = true;
        break;
      }
      S.clear(); Y.clear(); rho.clear();
      continue;
    }
    failures = 0;
    // The oldest pair's storage is reused once the memory is full (no allocation per step).
    std::vector<double> sv, yv;
    if (static_cast<int>(S.size()) >= mem) {
      sv = std::move(S.front());
      yv = std::move(Y.front());
      S.pop_front(); Y.pop_front(); rho.pop_front();
    }
    sv.resize(n);
    yv.resize(n);
    const std::vector<double> gold = gv;
    scaled_grad(en);
    for (std::size_t j = 0; j < n; ++j) {
      sv[j] = (un[j] - u[j]) / p[j];
      yv[j] = gv[j] - gold[j];
    }
    const double sy = dot(sv, yv);
    const double df = e.f - en.f;
    u.swap(un);
    e = std::move(en);
    if (sy > 1e-300) {
      S.push_back(std::move(sv));
      Y.push_back(std::move(yv));
      rho.push_back(1.0 / sy);
    }
    if (df <= 1e-15 * std::abs(e.f)) break;
  }
  return out;
}


// 1 / sigma^2 per data point, from one sigma per spectrum or one per point; every input checked.
std::vector<double> inverse_variances(const TrailedSpectra& data, const std::vector<double>& sigma) {
  const std::size_t np = data.phases.size(), nv = data.velocity.n, N = np * nv;
  if (sigma.size() != np && sigma.size() != N)
    throw InputError("MEM: " + std::to_string(sigma.size()) + " sigma values for " +
                     std::to_string(np) + " spectra of " + std::to_string(nv) + " bins");
  std::vector<double> w(N);
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j < nv; ++j) {
      const double s = sigma.size() == N ? sigma[k * nv + j] : sigma[k];
      if (!(s > 0) || !std::isfinite(s))
        throw InputError("MEM: sigma of spectrum " + std::to_string(k + 1) +
                         " is not > 0 (give a noise level)");
      if (!std::isfinite(data.flux[k * nv + j]))
        throw InputError("MEM: spectrum " + std::to_string(k + 1) + " has a non-finite flux");
      w[k * nv + j] = 1.0 / (s * s);
    }
  return w;
}

// The uniform default: the mean line flux per spectrum spread evenly over the map.
double uniform_level(const TrailedSpectra& data, const MapGrid& grid) {
  double flux = 0;
  for (double f : data.flux) flux += f;
  flux *= data.velocity.dv_kms / data.phases.size();
  if (!(flux > 0))
    throw InputError("MEM: the spectra hold no net emission (mean line flux " +
                     fmt("%g", flux) + "); MEM needs a positive image");
  return flux / (grid.size() * grid.pixel_area());
}

// diag(R^T W R) by Rademacher probing (Bekas et al. 2007): E[(R^T W^1/2 z)_j^2] over random
// +-1 vectors z; 8 probes give it to ~35%, enough for a preconditioner.
std::vector<double> normal_diagonal(const MemProjection& R, const std::vector<double>& w) {
  const std::size_t N = w.size(), m = R.grid().size();
  std::mt19937 rng(12345);
  std::vector<double> diag(m, 0.0), z(N), y(m);
  const int probes = 8;
  for (int p = 0; p < probes; ++p) {
    for (std::size_t k = 0; k < N; ++k) z[k] = ((rng() & 1) ? 1.0 : -1.0) * std::sqrt(w[k]);
    R.adjoint(z.data(), y.data());
    for (std::size_t j = 0; j < m; ++j) diag[j] += y[j] * y[j] / probes;
  }
  return diag;
}

// Initial alpha: with I = D, the first Newton step is u = -grad(chi^2/2) / alpha; this alpha
// keeps it at |u| <= 0.1, so the start is regularisation-dominated (Skilling & Bryan 1984).
double starting_alpha(const MemProjection& R, const std::vector<double>& d,
                      const std::vector<double>& w, const std::vector<double>& image) {
  std::vector<double> r = R.forward(image);
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = w[k] * (r[k] - d[k]);
  double gmax = 0;
  for (double v : R.adjoint(r)) gmax = std::max(gmax, std::abs(v));
  return std::max(gmax / 0.1, 1e-300);
}

// Floating default: D = the blurred current image, floored at 1e-3 of the uniform level so that
// ln(I/D) stays finite where the image has (almost) no flux; u restarts at ln(I/D) for the new D.
// Returns the relative change sum|D' - D| / sum D.
double float_default(Objective& obj, const std::vector<double>& image, std::vector<double>& u,
                     int n, double fwhm_pixels, double d0) {
  std::vector<double> D = gaussian_blur(image, n, fwhm_pixels);
  double num = 0, den = 0;
  for (std::size_t j = 0; j < D.size(); ++j) {
    D[j] = std::max(D[j], 1e-3 * d0);
    num += std::abs(D[j] - obj.D[j]);
    den += obj.D[j];
    u[j] = std::max(kUFloor, std::log(std::max(image[j], 1e-300) / D[j]));
  }
  obj.D = std::move(D);
  return num / den;
}

// The search for the alpha at which chi^2/N = target: chi^2 grows with alpha. Each step is a
// secant of ln chi^2 against ln alpha through the last two solves, limited to a factor 4 and,
// once the target is bracketed, to the middle 80% of the bracket (else bisection).
class AlphaSearch {
 public:
  explicit AlphaSearch(double target) : target_(target) {}
  // A default that moved by more than 2% changes chi^2(alpha): the old bracket is forgotten.
  double next(double alpha, double chi, double default_change) {
    if (default_change > 0.02) lo_ = hi_ = 0;
    if (chi > target_) hi_ = alpha; else lo_ = alpha;
    const double x2 = std::log(alpha), y2 = std::log(chi);
    double x = chi > target_ ? x2 - std::log(4.0) : x2 + std::log(4.0);
    if (prev_alpha_ > 0 && prev_alpha_ != alpha) {
      const double x1 = std::log(prev_alpha_), y1 = std::log(prev_chi_);
      if (y2 != y1) {
        const double xs = x2 + (std::log(target_) - y2) * (x2 - x1) / (y2 - y1);
        if (std::isfinite(xs)) x = std::clamp(xs, x2 - std::log(4.0), x2 + std::log(4.0));
      }
    }
    if (lo_ > 0 && hi_ > 0 && hi_ > lo_) {
      const double a = std::log(lo_), b = std::log(hi_);
      if (!(x > a + 0.1 * (b - a) && x < b - 0.1 * (b - a))) x = 0.5 * (a + b);
    }
    prev_alpha_ = alpha;
    prev_chi_ = chi;
    return std::exp(x);
  }
  bool bracketed_above() const { return hi_ > 0; }

 private:
  double target_, lo_ = 0, hi_ = 0;  // alphas with chi2 below / above target (0: none yet)
  double prev_alpha_ = 0, prev_chi_ = 0;
};

// One solve of the alpha search, kept for the unreachable-target fallback.
struct Solve {
  double alpha, chi;
  Objective::Eval e;
  std::vector<double> D;
};

// Unreachable target: the most regularised solve (the first, alpha falling) that fits within 2%
// of the floor, rather than the last one, which fits the noise at a vanishing alpha.
// `floor` is set to the lowest chi^2/N of the history.
const Solve& floor_solve(const std::vector<Solve>& history, double& floor) {
  floor = history.back().chi;
  for (const auto& h : history) floor = std::min(floor, h.chi);
  for (const auto& h : history)
    if (h.chi <= 1.02 * floor) return h;
  return history.back();
}

}  // namespace

MemResult mem_reconstruct(const TrailedSpectra& data, const std::vector<double>& sigma,
                          const std::vector<double>& phase_widths, const MapGrid& grid,
                          const MemOptions& o) {
  const std::size_t np = data.phases.size(), nv = data.velocity.n, N = np * nv;
  if (np == 0 || nv < 2 || data.flux.size() != N)
    throw InputError("MEM: no spectra, or flux does not match phases x velocity bins");
  if (!(o.target_chi2_reduced > 0)) throw InputError("MEM: target reduced chi^2 must be > 0");
  const std::vector<double> w = inverse_variances(data, sigma);
  const MemProjection R(grid, data.velocity, data.phases, phase_widths, data.gamma_kms,
                        o.exposure_substeps, o.pixel_subdivision);
  const std::size_t m = grid.size();
  const double d0 = uniform_level(data, grid);
  Objective obj{R, data.flux, w, std::vector<double>(m, d0), 1.0, normal_diagonal(R, w)};
  std::vector<double> u(m, 0.0), image(m, d0);
  obj.alpha = starting_alpha(R, data.flux, w, image);

  MemResult res;
  const double target = o.target_chi2_reduced;
  AlphaSearch search(target);
  Objective::Eval e;
  double prev_chi = -1;
  // Floating default: D is replaced by the blurred image only after a solve on target, so that
  // alpha is always searched for a fixed D (a D updated at every step chases its own tail:
  // measured limit cycles of +-5% in chi^2). Converged: on target just after an update that
  // moved D by less than 1%.
  bool update_default = false, updated_once = false;
  int stalls = 0;
  std::vector<Solve> history;
  for (int step = 0; step < o.max_alpha_steps; ++step) {
    double dchange = 0;
    if (o.default_map == MemDefault::kFloating && update_default) {
      dchange = float_default(obj, image, u, grid.n, o.blur_fwhm_pixels, d0);
      updated_once = true;
    }
    const bool just_updated = update_default;
    update_default = false;
    SolveOutcome so = maximise_q(obj, u, o.max_bfgs_iterations, o.test_tolerance);
    e = std::move(so.e);
    res.bfgs_iterations += so.iterations;
    res.evaluations += so.evaluations;
    res.alpha_steps = step + 1;
    image = e.image;
    const double chi = e.chi2 / N;
    res.report += fmt("alpha %.4e  chi2/N %.5f  S %.4e  TEST %.2e", obj.alpha, chi, e.entropy,
                      e.test) +
                  fmt("  stationarity %.2e", e.stationarity) +
                  fmt("  iterations %.0f  evaluations %.0f", so.iterations, so.evaluations) +
                  fmt("  default change %.2e", dchange) +
                  (so.stuck ? "  (line search stalled)\n" : "\n");
    history.push_back({obj.alpha, chi, e, obj.D});
    const bool on_target = std::abs(chi / target - 1) < o.chi2_tolerance;
    res.alpha = obj.alpha;
    const bool default_settled = o.default_map == MemDefault::kUniform ||
                                 (updated_once && just_updated && dchange < 1e-2);
    // Stationary: the gradient test passed, or Q cannot be decreased further at rounding level
    // (then the stationarity left is reported, not hidden).
    if (on_target && (e.stationarity < 10 * o.test_tolerance || so.stuck) && default_settled) {
      if (e.stationarity >= 10 * o.test_tolerance)
        res.report += fmt("stationary to rounding (no decrease along the gradient) with "
                          "stationarity %.2e\n", e.stationarity);
      res.converged = true;
      break;
    }
    if (on_target) {  // same alpha again, after a default update (or to settle the solution)
      update_default = true;
      continue;
    }
    // Stall: chi^2 no longer falls as alpha falls; the data cannot be fitted to the target.
    if (!search.bracketed_above() || chi > target) {
      // Two alpha steps in a row (each a factor ~4) that moved chi^2 by less than 1%: a floor.
      if (prev_chi > 0 && chi > target && std::abs(prev_chi - chi) < 1e-2 * chi) ++stalls;
      else stalls = 0;
      if (stalls >= 2) {
        double floor = 0;
        const Solve& h = floor_solve(history, floor);
        e = h.e;
        obj.D = h.D;
        res.alpha = h.alpha;
        image = e.image;
        res.report += fmt("chi2/N floor %.5f above the target %.5f: not converged; returning the "
                          "solve at alpha %.4e, chi2/N %.5f (within 2%% of the floor)\n",
                          floor, target, res.alpha, h.chi);
        break;
      }
    }
    prev_chi = chi;
    obj.alpha = search.next(obj.alpha, chi, dchange);
  }
  if (!res.converged && res.report.find("floor") == std::string::npos)
    res.report += "not converged within the alpha steps allowed\n";
  res.map = DopplerMap(grid);
  res.map.image = image;
  res.default_map = DopplerMap(grid);
  res.default_map.image = obj.D;
  res.predicted = TrailedSpectra(data.velocity, data.phases, data.gamma_kms);
  res.predicted.flux = R.forward(image);
  res.chi2 = e.chi2;
  res.chi2_reduced = e.chi2 / N;
  res.entropy = e.entropy;
  res.test = e.test;
  return res;
}

}  // namespace sphdisc::observe
