// A simulated disc fitted to observed trailed spectra (see fit.hpp).
#include "sphdisc/observe/fit.hpp"

#include <Eigen/Dense>
#include <LBFGSB.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>

#include "sphdisc/error.hpp"
#include "sphdisc/internal/json_file.hpp"
#include "sphdisc/observe/compare.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;
using Params = std::array<double, kFitParameterCount>;

const std::array<std::string, kFitParameterCount>& fit_parameter_names() {
  static const std::array<std::string, kFitParameterCount> n{
      "gamma", "phase0", "scale", "inclination", "density_exponent", "temperature_exponent",
      "fwhm", "secondary"};
  return n;
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Default bounds, and the typical size of each parameter's error, which sets the optimiser's
// variable scaling and the finite-difference steps (1e-3 of it: far below any error, far above
// rounding, since the profiles are smooth in every parameter: exact erf bin integrals).
constexpr Params kLo{-1000, -0.5, 0, 1, -5, -5, 0, 0};
constexpr Params kHi{1000, 0.5, kInf, 90, 5, 5, 1000, 10};
constexpr Params kTypical{10, 0.01, 1, 1, 0.1, 0.1, 10, 0.01};

double parse_number(const std::string& s, const std::string& item) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v))
    throw InputError("--free " + item + ": '" + s + "' is not a number (expected NAME=LO:HI)");
  return v;
}

// Model spectra at p without the flux scale, averaged over exposures and snapshots.
TrailedSpectra predict_unscaled(const FitProblem& pr, const FitOptions& o, const Params& p) {
  EmissionModel em = o.emission;
  em.density_exponent = p[kFitDensityExponent];
  em.temperature_exponent = p[kFitTemperatureExponent];
  Observer ob;
  ob.inclination_deg = p[kFitInclination];
  ob.gamma_kms = p[kFitGamma];
  const auto& obs = pr.observed;
  // Instantaneous spectra (no exposure widths) need one phase each.
  const bool widths = std::any_of(pr.phase_width.begin(), pr.phase_width.end(),
                                  [](double w) { return w > 0; });
  const int sub = widths ? std::max(1, o.exposure_substeps) : 1;
  std::vector<double> phases;
  phases.reserve(obs.phases.size() * sub);
  for (std::size_t k = 0; k < obs.phases.size(); ++k) {
    const double w = pr.phase_width.empty() ? 0 : pr.phase_width[k];
    for (int s = 0; s < sub; ++s)
      phases.push_back(obs.phases[k] + p[kFitPhaseZero] + w * ((s + 0.5) / sub - 0.5));
  }
  TrailedSpectra out(obs.velocity, obs.phases, p[kFitGamma]);
  const double f = 1.0 / (sub * static_cast<double>(pr.snapshots.size()));
  for (const auto& snap : pr.snapshots) {
    const TrailedSpectra fine =
        line_profiles(make_emitters(snap, em), ob, phases, obs.velocity, p[kFitFwhm]);
    for (std::size_t k = 0; k < obs.phases.size(); ++k)
      for (int s = 0; s < sub; ++s)
        for (int j = 0; j < obs.velocity.n; ++j) out.at(k, j) += f * fine.at(k * sub + s, j);
  }
  // The secondary's irradiated face: absent (and not computed) at strength 0.
  if (p[kFitSecondary] != 0) {
    const Snapshot& s0 = pr.snapshots.front();
    const SecondaryFace face = pr.secondary.weight.empty() ? irradiated_secondary(s0.q) : pr.secondary;
    // Thermal width of the emitter at 10^4 K (a chromosphere), with the model's turbulence.
    const double th = std::sqrt(cgs::k_B * 1e4 / (em.emitter_mass_amu * cgs::m_p)) * 1e-5;
    const double sig = std::hypot(th, em.turbulence_kms);
    const TrailedSpectra sec = secondary_profiles(face, s0.q, s0.velocity_unit_kms(), sig, ob, phases,
                                                  obs.velocity, p[kFitFwhm]);
    const double fs = p[kFitSecondary] / sub;
    for (std::size_t k = 0; k < obs.phases.size(); ++k)
      for (int s = 0; s < sub; ++s)
        for (int j = 0; j < obs.velocity.n; ++j) out.at(k, j) += fs * sec.at(k * sub + s, j);
  }
  return out;
}

// The chi^2 of the problem as a function of the free nonlinear parameters, in scaled variables
// x_k = (p_k - start_k) / typical_k; the flux scale, if free, is solved exactly (clamped to its
// bounds, which is the constrained minimum of a quadratic).
class Objective {
 public:
  Objective(const FitProblem& pr, const FitOptions& o) : pr_(pr), o_(o), base_(o.start) {
    const std::size_t np = pr.observed.phases.size(), nv = pr.observed.velocity.n;
    sw_.resize(np * nv);
    for (std::size_t k = 0; k < np; ++k)
      for (std::size_t j = 0; j < nv; ++j)
        sw_[k * nv + j] = 1.0 / (pr.sigma.size() == np ? pr.sigma[k] : pr.sigma[k * nv + j]);
    for (const auto& f : o.free) {
      if (f.id == kFitScale) {
        scale_free_ = true;
        s_lo_ = f.lo;
        s_hi_ = f.hi;
      } else {
        ids_.push_back(f.id);
        lo_.push_back(f.lo);
        hi_.push_back(f.hi);
      }
    }
    best_p_ = base_;
  }
  std::size_t dim() const { return ids_.size(); }
  const std::vector<int>& ids() const { return ids_; }
  const std::vector<double>& sw() const { return sw_; }
  Eigen::VectorXd lower() const { return scaled(lo_); }
  Eigen::VectorXd upper() const { return scaled(hi_); }
  Eigen::VectorXd x0() const { return Eigen::VectorXd::Zero(dim()); }
  void set_base(const Params& p) { base_ = p; }

  Params params(const Eigen::VectorXd& x) const {
    Params p = base_;
    for (std::size_t k = 0; k < ids_.size(); ++k)
      p[ids_[k]] = o_.start[ids_[k]] + x[k] * kTypical[ids_[k]];
    return p;
  }
  // chi^2 at p; p[kFitScale] is replaced by the solved scale when it is free.
  double chi2(Params& p, TrailedSpectra* model = nullptr) const {
    TrailedSpectra m = predict_unscaled(pr_, o_, p);
    const auto& o = pr_.observed.flux;
    if (scale_free_) {
      double mm = 0, mo = 0;
      for (std::size_t i = 0; i < o.size(); ++i) {
        const double w = sw_[i] * sw_[i];
        mm += w * m.flux[i] * m.flux[i];
        mo += w * m.flux[i] * o[i];
      }
      p[kFitScale] = std::clamp(mm > 0 ? mo / mm : 0.0, s_lo_, s_hi_);
    }
    const double s = p[kFitScale];
    double c = 0;
    for (std::size_t i = 0; i < o.size(); ++i) {
      const double r = (o[i] - s * m.flux[i]) * sw_[i];
      c += r * r;
    }
    if (model) {
      for (auto& v : m.flux) v *= s;
      *model = std::move(m);
    }
    return c;
  }
  // LBFGS++ interface: value and central-difference gradient (one-sided at a bound).
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    Params p = params(x);
    const double f = chi2(p);
    if (f < best_f_) best_f_ = f, best_p_ = p;
    const Eigen::VectorXd lb = lower(), ub = upper();
    for (std::size_t k = 0; k < dim(); ++k) {
      Eigen::VectorXd xp = x, xm = x;
      xp[k] = std::min(x[k] + 1e-3, ub[k]);
      xm[k] = std::max(x[k] - 1e-3, lb[k]);
      Params pp = params(xp), pm = params(xm);
      grad[k] = (chi2(pp) - chi2(pm)) / (xp[k] - xm[k]);
    }
    return f;
  }
  double best_f() const { return best_f_; }
  const Params& best_p() const { return best_p_; }

 private:
  Eigen::VectorXd scaled(const std::vector<double>& v) const {
    Eigen::VectorXd x(dim());
    for (std::size_t k = 0; k < dim(); ++k) x[k] = (v[k] - o_.start[ids_[k]]) / kTypical[ids_[k]];
    return x;
  }
  const FitProblem& pr_;
  const FitOptions& o_;
  Params base_;
  std::vector<double> sw_;
  std::vector<int> ids_;
  std::vector<double> lo_, hi_;
  bool scale_free_ = false;
  double s_lo_ = 0, s_hi_ = kInf;
  double best_f_ = kInf;
  Params best_p_{};
};

struct Minimum {
  Params p;
  double chi2;
  int iterations;
};

Minimum minimise(const FitProblem& pr, FitOptions o) {
  // A free gamma is first scanned over its bounds at half a velocity bin: chi^2(gamma) can have
  // several minima hundreds of km/s apart (a double-peaked line against itself), which a local
  // optimiser would not sort out.
  for (const auto& f : o.free)
    if (f.id == kFitGamma && o.scan_gamma && std::isfinite(f.lo) && std::isfinite(f.hi)) {
      const double step = 0.5 * pr.observed.velocity.dv_kms;
      const int n = static_cast<int>(std::floor((f.hi - f.lo) / step));
      if (n > 0 && n <= 4000) {
        FitOptions scan = o;
        scan.free.clear();
        for (const auto& g : o.free)
          if (g.id == kFitScale) scan.free.push_back(g);
        Objective obj(pr, scan);
        double best = kInf;
        for (int i = 0; i <= n; ++i) {
          Params p = o.start;
          p[kFitGamma] = f.lo + i * step;
          const double c = obj.chi2(p);
          if (c < best) best = c, o.start[kFitGamma] = p[kFitGamma];
        }
      }
    }
  Objective obj(pr, o);
  Params p = o.start;
  Minimum m{p, obj.chi2(p), 0};
  if (obj.dim() == 0) {
    m.p = p;
    return m;
  }
  LBFGSpp::LBFGSBParam<double> param;
  // Gradient in units of chi^2 per typical error: 1e-3 leaves the minimum found within ~1e-3 of
  // an error of the true one; likewise a relative change of chi^2 (~N) below 1e-9.
  param.epsilon = 1e-3;
  param.epsilon_rel = 0;
  param.past = 2;
  param.delta = 1e-9;
  param.max_iterations = 300;
  LBFGSpp::LBFGSBSolver<double> solver(param);
  Eigen::VectorXd x = obj.x0();
  double fx = 0;
  try {
    m.iterations = solver.minimize(obj, x, fx, obj.lower(), obj.upper());
  } catch (const std::exception&) {
    // The line search gives up when the finite-difference gradient no longer descends, i.e. at
    // the minimum to within the steps: the best point evaluated is kept.
    m.iterations = -1;
  }
  m.p = obj.best_p();
  m.chi2 = obj.best_f();
  return m;
}

// The rows of a problem picked by `rows` (a bootstrap sample of spectra).
FitProblem resample(const FitProblem& pr, const std::vector<std::size_t>& rows) {
  const std::size_t np = pr.observed.phases.size(), nv = pr.observed.velocity.n;
  FitProblem s;
  s.snapshots = pr.snapshots;
  s.secondary = pr.secondary;
  std::vector<double> ph;
  for (auto k : rows) ph.push_back(pr.observed.phases[k]);
  s.observed = TrailedSpectra(pr.observed.velocity, ph, pr.observed.gamma_kms);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::size_t k = rows[r];
    for (std::size_t j = 0; j < nv; ++j) s.observed.flux[r * nv + j] = pr.observed.flux[k * nv + j];
    if (pr.sigma.size() == np) s.sigma.push_back(pr.sigma[k]);
    else
      for (std::size_t j = 0; j < nv; ++j) s.sigma.push_back(pr.sigma[k * nv + j]);
    if (!pr.phase_width.empty()) s.phase_width.push_back(pr.phase_width[k]);
  }
  return s;
}
}  // namespace

std::vector<FreeParameter> parse_free_parameters(const std::string& spec) {
  std::vector<FreeParameter> out;
  const auto& names = fit_parameter_names();
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    const std::string name = item.substr(0, eq);
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw InputError("--free: unknown parameter '" + name + "' (expected one of " + known + ")");
    }
    FreeParameter f;
    f.id = static_cast<int>(it - names.begin());
    f.lo = kLo[f.id];
    f.hi = kHi[f.id];
    if (eq != std::string::npos) {
      const std::string b = item.substr(eq + 1);
      const auto colon = b.find(':');
      if (colon == std::string::npos)
        throw InputError("--free " + item + ": expected bounds as NAME=LO:HI");
      f.lo = parse_number(b.substr(0, colon), item);
      f.hi = parse_number(b.substr(colon + 1), item);
      if (!(f.lo < f.hi)) throw InputError("--free " + item + ": expected LO < HI");
    }
    for (const auto& g : out)
      if (g.id == f.id) throw InputError("--free: parameter '" + name + "' given twice");
    out.push_back(f);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return out;
}

SecondaryFace irradiated_secondary(double q, int directions) {
  const Binary b{q};
  const double phi_crit = b.effective_potential(Vec3(b.l1(), 0, 0));
  SecondaryFace f;
  const Vec3 centre(1, 0, 0);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  double total = 0;
  for (int k = 0; k < directions; ++k) {
    // Fibonacci directions: equal solid angle 4 pi / directions each.
    const double z = 1 - (k + 0.5) * 2.0 / directions, rho = std::sqrt(1 - z * z);
    const Vec3 d(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
    if (d.x() >= 0) continue;  // the far hemisphere is never lit
    const Vec3 r = centre + secondary_lobe_radius(b, d, phi_crit) * d;
    const Vec3 n = b.effective_potential_gradient(r).normalized();  // outward: Phi_eff rises
    const double lit = n.dot(-r.normalized());
    if (!(lit > 0)) continue;
    // Surface element of a star-shaped surface: R^2 dOmega / cos(normal, radial).
    const double R = (r - centre).norm(), cosnr = std::max(n.dot(d), 1e-3);
    const double w = lit / r.squaredNorm() * R * R / cosnr;
    f.r.push_back(r);
    f.normal.push_back(n);
    f.weight.push_back(w);
    total += w;
  }
  for (auto& w : f.weight) w /= total;
  return f;
}

TrailedSpectra secondary_profiles(const SecondaryFace& face, double q, double v0_kms,
                                  double sigma_kms, const Observer& obs,
                                  const std::vector<double>& phases, const VelocityAxis& axis,
                                  double fwhm_kms) {
  const Binary b{q};
  Emitters em;
  em.q = q;
  em.v0_kms = v0_kms;
  for (const auto& r : face.r) {
    const Vec3 v = b.inertial_velocity(r, Vec3::Zero()) * v0_kms;
    em.vx.push_back(v.x());
    em.vy.push_back(v.y());
    em.vz.push_back(v.z());
    em.sigma_kms.push_back(sigma_kms);
  }
  em.weight.assign(face.r.size(), 0.0);
  TrailedSpectra out(axis, phases, obs.gamma_kms);
  const double si = obs.sin_i(), ci = obs.cos_i();
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const double a = 2 * M_PI * phases[k];
    const Vec3 n(si * std::cos(a), -si * std::sin(a), ci);  // towards the observer
    for (std::size_t j = 0; j < face.r.size(); ++j)
      em.weight[j] = face.weight[j] * std::max(0.0, face.normal[j].dot(n));
    const TrailedSpectra one = line_profiles(em, obs, {phases[k]}, axis, fwhm_kms);
    for (int j = 0; j < axis.n; ++j) out.at(k, j) = one.at(0, j);
  }
  return out;
}

bool at_bound(const FreeParameter& f, double v) {
  const double tol = 1e-6 * kTypical[f.id];
  return std::abs(v - f.lo) < tol || std::abs(v - f.hi) < tol;
}

TrailedSpectra predict_fit_spectra(const FitProblem& pr, const FitOptions& o, const Params& p) {
  TrailedSpectra m = predict_unscaled(pr, o, p);
  for (auto& v : m.flux) v *= p[kFitScale];
  return m;
}

FitResult fit_spectra(const FitProblem& pr, const FitOptions& o) {
  const auto& names = fit_parameter_names();
  const std::size_t np = pr.observed.phases.size(), nv = pr.observed.velocity.n, N = np * nv;
  if (pr.snapshots.empty()) throw InputError("fit: no model snapshot");
  bool secondary = o.start[kFitSecondary] != 0;
  for (const auto& f : o.free) secondary |= f.id == kFitSecondary;
  if (secondary && pr.secondary.weight.empty()) {  // the face once, not at every evaluation
    FitProblem with = pr;
    with.secondary = irradiated_secondary(pr.snapshots.front().q);
    return fit_spectra(with, o);
  }
  if (np < 3)
    throw InputError("fit: the observed set has " + std::to_string(np) +
                     " spectra; at least 3 phases are needed (an orbital S-wave has three "
                     "parameters: mean, amplitude and phase)");
  if (pr.sigma.size() != np && pr.sigma.size() != N)
    throw InputError("fit: sigma must be one per spectrum or one per data point");
  for (double s : pr.sigma)
    if (!(s > 0)) throw InputError("fit: every sigma must be > 0");
  if (!pr.phase_width.empty() && pr.phase_width.size() != np)
    throw InputError("fit: phase widths must be one per spectrum");
  for (const auto& f : o.free) {
    if (f.id == kFitScale) continue;  // solved exactly: its start is not used
    const double v = o.start[f.id];
    if (!(v >= f.lo && v <= f.hi)) {
      std::ostringstream m;
      m << "--free " << names[f.id] << "=" << f.lo << ":" << f.hi << ": the start " << v
        << " (" << o.start_option[f.id] << ") is outside the bounds";
      throw InputError(m.str());
    }
  }
  if (!(o.start[kFitInclination] > 0 && o.start[kFitInclination] <= 90))
    throw InputError("fit: --inclination must give a start in (0, 90] degrees");
  if (o.free.size() >= N) throw InputError("fit: as many free parameters as data points");

  FitResult r;
  r.n = N;
  r.dof = N - o.free.size();
  for (const auto& f : o.free) r.is_free[f.id] = true;
  {
    Objective start(pr, o);
    Params p = o.start;
    r.chi2_start = start.chi2(p, &r.model_at_start);
  }
  const Minimum m = minimise(pr, o);
  r.iterations = m.iterations;
  r.value = m.p;
  Objective obj(pr, o);
  Params best = m.p;
  r.chi2 = obj.chi2(best, &r.model_at_data);
  r.value = best;
  r.residual = r.model_at_data;
  for (std::size_t i = 0; i < N; ++i) r.residual.flux[i] = pr.observed.flux[i] - r.model_at_data.flux[i];

  // Curvature: J_ik = d r_i / d p_k of the weighted residuals r = (o - s m) / sigma, central
  // differences (one-sided at a bound); the scale column is -m / sigma.
  const std::size_t nf = o.free.size();
  Eigen::MatrixXd J(N, nf);
  const TrailedSpectra m0 = predict_unscaled(pr, o, best);
  const auto& sw = obj.sw();
  for (std::size_t c = 0; c < nf; ++c) {
    const auto& f = o.free[c];
    if (f.id == kFitScale) {
      for (std::size_t i = 0; i < N; ++i) J(i, c) = -m0.flux[i] * sw[i];
      continue;
    }
    const double h = 1e-3 * kTypical[f.id];
    Params pp = best, pm = best;
    pp[f.id] = std::min(best[f.id] + h, f.hi);
    pm[f.id] = std::max(best[f.id] - h, f.lo);
    const TrailedSpectra a = predict_unscaled(pr, o, pp), b = predict_unscaled(pr, o, pm);
    const double d = pp[f.id] - pm[f.id];
    for (std::size_t i = 0; i < N; ++i) J(i, c) = -best[kFitScale] * (a.flux[i] - b.flux[i]) / d * sw[i];
  }
  r.error.fill(0.0);
  r.bootstrap_error.fill(std::numeric_limits<double>::quiet_NaN());
  if (nf > 0) {
    const Eigen::MatrixXd H = J.transpose() * J;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(H);
    Eigen::MatrixXd C = Eigen::MatrixXd::Constant(nf, nf, std::numeric_limits<double>::quiet_NaN());
    if (lu.isInvertible()) C = lu.inverse();
    // sigma estimated from the data: its scale is set by the fit itself (chi^2/dof = 1).
    if (o.sigma_estimated && r.dof > 0) C *= r.chi2 / r.dof;
    r.covariance.assign(nf, std::vector<double>(nf));
    for (std::size_t a = 0; a < nf; ++a)
      for (std::size_t b = 0; b < nf; ++b) r.covariance[a][b] = C(a, b);
    for (std::size_t c = 0; c < nf; ++c) r.error[o.free[c].id] = std::sqrt(C(c, c));
  }

  // Bootstrap over spectra: np spectra drawn with replacement, refitted from the best fit.
  if (o.bootstrap > 0 && nf > 0) {
    std::mt19937_64 rng(o.seed);
    std::uniform_int_distribution<std::size_t> pick(0, np - 1);
    FitOptions bo = o;
    bo.start = best;
    bo.scan_gamma = false;
    bo.bootstrap = 0;
    Params sum{}, sum2{};
    int n = 0;
    for (int b = 0; b < o.bootstrap; ++b) {
      std::vector<std::size_t> rows(np);
      for (auto& k : rows) k = pick(rng);
      const Minimum mb = minimise(resample(pr, rows), bo);
      for (int k = 0; k < kFitParameterCount; ++k) sum[k] += mb.p[k], sum2[k] += mb.p[k] * mb.p[k];
      ++n;
    }
    r.bootstrap_samples = n;
    if (n > 1)
      for (const auto& f : o.free) {
        const double mean = sum[f.id] / n;
        r.bootstrap_error[f.id] = std::sqrt(std::max(0.0, (sum2[f.id] - n * mean * mean) / (n - 1)));
      }
  }
  return r;
}

FitFilesResult fit_files(const std::vector<std::string>& models, const std::string& observed,
                         const FitFilesOptions& fo, const std::string& out_dir) {
  if (models.empty()) throw InputError("fit: no MODEL snapshot given");
  FitProblem pr;
  for (const auto& m : models) pr.snapshots.push_back(read_snapshot(m));
  const TomogramData od = load_tomogram_data(observed, fo.observed);
  pr.observed = od.spectra;
  pr.sigma = od.sigma;
  pr.phase_width = od.phase_width;
  FitOptions o = fo.fit;
  o.sigma_estimated = !(fo.observed.sigma > 0);
  FitFilesResult out;
  out.fit = fit_spectra(pr, o);
  const FitResult& r = out.fit;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(out_dir + ": cannot create the output directory (" + ec.message() + ")");
  auto path = [&](const std::string& n) { return (fs::path(out_dir) / n).string(); };
  FitsMetadata meta;
  meta.scene = "fit " + fs::path(observed).filename().string();
  meta.snapshot = fs::path(models.front()).filename().string();
  meta.inclination_deg = r.value[kFitInclination];
  meta.q = pr.snapshots.front().q;
  meta.gamma_kms = r.value[kFitGamma];
  const FluxUnit unit = od.observed ? FluxUnit::kContinuum : FluxUnit::kLineFraction;
  TrailedSpectra data = pr.observed;
  data.gamma_kms = r.value[kFitGamma];
  struct Out {
    std::string name;
    const TrailedSpectra* s;
    std::string title;
    bool residual;
  };
  const Out spectra[] = {{"model", &r.model_at_data, "Best-fit model spectra", false},
                         {"residual", &r.residual, "Residual spectra, data - best-fit model", true},
                         {"data", &data, "Observed spectra, as fitted", false}};
  for (const auto& s : spectra) {
    write_trailed_spectra_fits(path(s.name + ".fits"), *s.s, meta);
    write_trailed_png(path(s.name + ".png"), *s.s, {s.title, unit, s.residual});
    out.files.push_back(path(s.name + ".fits"));
    out.files.push_back(path(s.name + ".png"));
  }

  // Doppler maps of the model's predicted spectra and of the data by the same FBP, on one grid,
  // each projected about its own systemic velocity.
  const VelocityAxis& ax = pr.observed.velocity;
  const double reach = std::min(std::abs(ax.centre(0)), std::abs(ax.centre(ax.n - 1)));
  const double vmax = reach - std::abs(r.value[kFitGamma]);
  if (vmax > 0 && fo.map_pixels >= 8) {
    const MapGrid grid{fo.map_pixels, vmax};
    TrailedSpectra model_start = r.model_at_start;
    model_start.gamma_kms = o.start[kFitGamma];
    const DopplerMap map_data = filtered_back_projection(data, grid);
    const DopplerMap map_model = filtered_back_projection(r.model_at_data, grid);
    const DopplerMap map_start = filtered_back_projection(model_start, grid);
    out.map_correlation_fit = compare_maps(map_model, map_data).correlation;
    out.map_correlation_start = compare_maps(map_start, map_data).correlation;
    write_doppler_map_fits(path("map_model.fits"), map_model, meta, "fbp", "best-fit model spectra");
    write_doppler_map_fits(path("map_data.fits"), map_data, meta, "fbp", "observed spectra");
    write_map_png(path("map_model.png"), map_model, {}, {"FBP map of the best-fit model spectra", unit});
    write_map_png(path("map_data.png"), map_data, {}, {"FBP map of the observed spectra", unit});
    for (const char* n : {"map_model.fits", "map_data.fits", "map_model.png", "map_data.png"})
      out.files.push_back(path(n));
  }

  Json j;
  j["models"] = models;
  j["observed"] = observed;
  const auto& names = fit_parameter_names();
  for (int k = 0; k < kFitParameterCount; ++k) {
    Json p;
    p["value"] = r.value[k];
    p["free"] = r.is_free[k];
    p["start"] = o.start[k];
    if (r.is_free[k]) {
      p["error"] = std::isfinite(r.error[k]) ? Json(r.error[k]) : Json();
      p["bootstrap_error"] = std::isfinite(r.bootstrap_error[k]) ? Json(r.bootstrap_error[k])
                                                                 : Json();
      for (const auto& f : o.free)
        if (f.id == k) {
          p["lo"] = std::isfinite(f.lo) ? Json(f.lo) : Json();
          p["hi"] = std::isfinite(f.hi) ? Json(f.hi) : Json();
          // At a bound the minimum is constrained: the curvature error there is not a
          // confidence interval (the data would move the parameter past the bound).
          p["at_bound"] = at_bound(f, r.value[k]);
        }
    }
    j["parameters"][names[k]] = p;
  }
  j["free"] = Json::array();
  for (const auto& f : o.free) j["free"].push_back(names[f.id]);
  j["chi2"] = r.chi2;
  j["chi2_start"] = r.chi2_start;
  j["n"] = r.n;
  j["dof"] = r.dof;
  j["chi2_over_n"] = r.chi2 / r.n;
  j["chi2_over_dof"] = r.dof > 0 ? r.chi2 / r.dof : 0.0;
  j["sigma_note"] = od.sigma_note;
  j["errors_scaled_by_chi2_over_dof"] = o.sigma_estimated;
  j["bootstrap_samples"] = r.bootstrap_samples;
  j["iterations"] = r.iterations;
  j["correlation"] = pearson_correlation(r.model_at_data.flux, pr.observed.flux);
  j["map_correlation_start"] = out.map_correlation_start;
  j["map_correlation_fit"] = out.map_correlation_fit;
  j["files"] = out.files;
  out.json = write_json_file(path("fit.json"), j);
  out.files.push_back(path("fit.json"));
  return out;
}

}  // namespace sphdisc::observe
