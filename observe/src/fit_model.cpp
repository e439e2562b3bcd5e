// The fit's model: its parameters and their names, the snapshots' and the secondary's predicted
// spectra, and a scene's [fit] section (see fit.hpp).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "fit_internal.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::observe {
using namespace fit_detail;

const std::array<std::string, kFitParameterCount>& fit_parameter_names() {
  static const std::array<std::string, kFitParameterCount> n{
      "gamma", "phase0", "scale", "inclination", "density_exponent", "temperature_exponent",
      "fwhm", "secondary", "radius_exponent", "dissipation_exponent", "shadow", "polar"};
  return n;
}

namespace {
double parse_number(const std::string& s, const std::string& item, const std::string& what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v))
    throw InputError(what + " " + item + ": '" + s + "' is not a number (expected NAME=LO:HI)");
  return v;
}
}  // namespace

namespace fit_detail {
// Model spectra at p without the flux scale, averaged over exposures and snapshots.
bool same_disc(const Params& p, const Params& q) {
  for (int k = 0; k < kFitParameterCount; ++k)
    if (changes_disc(k) && p[k] != q[k]) return false;
  return true;
}

TrailedSpectra predict_unscaled(const FitProblem& pr, const FitOptions& o, const Params& p,
                                DiscCache* cache) {
  EmissionModel em = o.emission;
  em.density_exponent = p[kFitDensityExponent];
  em.temperature_exponent = p[kFitTemperatureExponent];
  em.radius_exponent = p[kFitRadiusExponent];
  em.dissipation_exponent = p[kFitDissipationExponent];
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
  if (cache && cache->valid && same_disc(cache->key, p)) {
    out = cache->disc;
  } else {
    const double f = 1.0 / (sub * static_cast<double>(pr.snapshots.size()));
    for (const auto& snap : pr.snapshots) {
      const TrailedSpectra fine =
          line_profiles(make_emitters(snap, em), ob, phases, obs.velocity, p[kFitFwhm]);
      for (std::size_t k = 0; k < obs.phases.size(); ++k)
        for (int s = 0; s < sub; ++s)
          for (int j = 0; j < obs.velocity.n; ++j) out.at(k, j) += f * fine.at(k * sub + s, j);
    }
    if (cache) *cache = {true, p, out};
  }
  // The secondary's irradiated face: absent (and not computed) at strength 0.
  if (p[kFitSecondary] != 0) {
    const Snapshot& s0 = pr.snapshots.front();
    const SecondaryFace face =
        shade_secondary(pr.secondary.weight.empty() ? irradiated_secondary(s0.q) : pr.secondary,
                        p[kFitShadow], p[kFitPolar]);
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
}  // namespace fit_detail

std::vector<FreeParameter> parse_free_parameters(const std::string& spec, const std::string& what) {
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
      throw InputError(what + ": unknown parameter '" + name + "' (expected one of " + known + ")");
    }
    FreeParameter f;
    f.id = static_cast<int>(it - names.begin());
    f.lo = kLo[f.id];
    f.hi = kHi[f.id];
    if (eq != std::string::npos) {
      const std::string b = item.substr(eq + 1);
      const auto colon = b.find(':');
      if (colon == std::string::npos)
        throw InputError(what + " " + item + ": expected bounds as NAME=LO:HI");
      f.lo = parse_number(b.substr(0, colon), item, what);
      f.hi = parse_number(b.substr(colon + 1), item, what);
      if (!(f.lo < f.hi)) throw InputError(what + " " + item + ": expected LO < HI");
    }
    for (const auto& g : out)
      if (g.id == f.id) throw InputError(what + ": parameter '" + name + "' given twice");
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
    f.elevation_deg.push_back(std::atan2(std::abs(r.z()), std::hypot(r.x(), r.y())) * 180 / M_PI);
    f.cos_colatitude.push_back((r - centre).z() / R);
    total += w;
  }
  for (auto& w : f.weight) w /= total;
  return f;
}

SecondaryFace shade_secondary(const SecondaryFace& face, double shadow_deg, double polar) {
  if (shadow_deg == 0 && polar == 0) return face;
  SecondaryFace f = face;
  double total = 0;
  for (std::size_t j = 0; j < f.weight.size(); ++j) {
    double w = f.weight[j];
    if (shadow_deg != 0) w *= 0.5 * (1 + std::tanh((f.elevation_deg[j] - shadow_deg) / 1.5));
    if (polar != 0) w *= std::max(0.0, 1 + polar * f.cos_colatitude[j] * f.cos_colatitude[j]);
    f.weight[j] = w;
    total += w;
  }
  if (!(total > 0))
    throw InputError("fit: the disc's shadow (" + std::to_string(shadow_deg) +
                     " deg) leaves none of the secondary's face lit");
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

FitSceneConfig fit_config_from_toml(const std::string& foreign_toml, const std::string& file) {
  FitSceneConfig c;
  if (foreign_toml.empty()) return c;
  const toml::table root = toml::parse(foreign_toml);
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(file + ": [fit] " + key + ": " + what);
  };
  auto number = [&](const toml::node& n, const std::string& key) {
    if (!(n.is_floating_point() || n.is_integer())) fail(key, "expected a number");
    const double v = *n.value<double>();
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  };
  // Starts of gamma and the inclination from [observe], where the scene's observer is set.
  if (const toml::table* obs = root["observe"].as_table()) {
    if (const toml::node* n = obs->get("gamma_kms"))
      c.start[kFitGamma] = number(*n, "gamma_kms"), c.has_start[kFitGamma] = true;
    if (const toml::node* n = obs->get("inclination_deg"))
      c.start[kFitInclination] = number(*n, "inclination_deg"), c.has_start[kFitInclination] = true;
  }
  const toml::node* fit_node = root.get("fit");
  if (!fit_node) return c;
  const toml::table* fit = fit_node->as_table();
  if (!fit) throw InputError(file + ": fit: expected a [fit] section");
  const auto& names = fit_parameter_names();
  for (const auto& [k, v] : *fit) {
    const std::string key(k.str());
    if (key == "free") {
      if (!v.is_string()) fail(key, "expected a string such as \"gamma=-100:150,scale\"");
      c.free = *v.value<std::string>();
      parse_free_parameters(c.free, file + ": [fit] free");  // refused here, before any run
    } else if (key == "average_orbits") {
      c.average_orbits = number(v, key);
      if (!(c.average_orbits >= 0)) fail(key, "expected >= 0 (0: the last snapshot alone)");
    } else if (key == "start") {
      const toml::table* t = v.as_table();
      if (!t) fail(key, "expected a table of parameter = value");
      for (const auto& [pk, pv] : *t) {
        const std::string name(pk.str());
        const auto it = std::find(names.begin(), names.end(), name);
        if (it == names.end()) fail("start." + name, "unknown parameter");
        const int id = static_cast<int>(it - names.begin());
        c.start[id] = number(pv, "start." + name);
        c.has_start[id] = true;
      }
    } else {
      fail(key, "unknown key (expected free, average_orbits, start)");
    }
  }
  return c;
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

}  // namespace sphdisc::observe
