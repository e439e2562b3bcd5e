// Stability at the extremes: see stability.hpp.
#include "sphdisc/studies/stability.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <unordered_map>

#include "sphdisc/error.hpp"
#include "sphdisc/health.hpp"
#include "sphdisc/roche.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::studies {
namespace {

std::string num(double v, const char* f = "%.6g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

std::vector<StabilityCase> stability_matrix(double gamma, double mu, double t_inj_K, double m1_msun,
                                            double h, double r_acc) {
  std::vector<StabilityCase> m;
  auto add = [&](std::string name, std::string varied, std::vector<std::string> ov, bool fast) {
    m.push_back({std::move(name), std::move(varied), std::move(ov), fast, {}});
  };
  for (double g : {1.0001, 1.01, 5.0 / 3.0})
    add("gamma=" + num(g, "%.5g"), "gamma", {"gas.gamma=" + num(g, "%.17g")}, true);
  add("alpha_ss=0", "alpha_ss", {"viscosity.enabled=true", "viscosity.alpha_ss=0"}, true);
  add("alpha_ss=1", "alpha_ss", {"viscosity.enabled=true", "viscosity.alpha_ss=1"}, true);
  const double cs_kms = std::sqrt(gamma * cgs::k_B * t_inj_K / (mu * cgs::m_p)) / cgs::km;
  for (double mach : {1.0, 14.0, 50.0})
    add("mach=" + num(mach), "mach", {"injection.velocity_kms=" + num(mach * cs_kms, "%.17g")}, true);
  for (double q : {0.05, 1.0, 10.0}) {
    add("q=" + num(q), "q", {"binary.m2_msun=" + num(q * m1_msun, "%.17g")}, true);
    // The paper's outer radius is 1.2 x_L1 for q = 1: the same ratio at other q.
    if (q != 1.0)
      add("q=" + num(q) + ",outer=1.2xL1", "q",
          {"binary.m2_msun=" + num(q * m1_msun, "%.17g"),
           "boundaries.outer_radius=" + num(1.2 * Binary{q}.l1(), "%.17g")},
          true);
  }
  for (double f : {0.5, 2.0})
    add("h=" + num(f) + "h0", "h",
        {"sph.h=" + num(f * h, "%.17g"), "boundaries.accretion_radius_h=" + num(r_acc / (f * h), "%.17g")},
        true);
  return m;
}

std::vector<StabilityCase> stability_product(double gamma, double mu, double t_inj_K, double m1_msun, double h,
                                             double r_acc) {
  (void)gamma;  // every case sets its own
  std::vector<StabilityCase> m;
  for (double g : {1.0001, 1.01, 5.0 / 3.0}) {
    // The Mach number at the case's own gamma.
    const double cs_kms = std::sqrt(g * cgs::k_B * t_inj_K / (mu * cgs::m_p)) / cgs::km;
    for (double a : {0.0, 1.0})
      for (double mach : {1.0, 14.0, 50.0})
        for (double q : {0.05, 1.0, 10.0})
          for (double f : {0.5, 1.0, 2.0}) {
            StabilityCase c;
            c.varied = "product";
            c.fast = false;
            const std::string outer = q != 1.0 ? num(1.2 * Binary{q}.l1()) : std::string();
            c.settings = {{"gamma", num(g, "%.5g")}, {"alpha_ss", num(a)}, {"mach", num(mach)},
                          {"q", num(q)},             {"h_factor", num(f)}, {"outer_radius", outer}};
            c.name = "gamma=" + num(g, "%.5g") + ",alpha_ss=" + num(a) + ",mach=" + num(mach) + ",q=" + num(q) +
                     ",h=" + num(f) + "h0" + (outer.empty() ? "" : ",outer=1.2xL1");
            c.overrides = {"gas.gamma=" + num(g, "%.17g"), "viscosity.enabled=true",
                           "viscosity.alpha_ss=" + num(a),
                           "injection.velocity_kms=" + num(mach * cs_kms, "%.17g")};
            if (q != 1.0) {
              // The paper's outer radius is 1.2 x_L1 for q = 1: the same ratio at other q.
              c.overrides.push_back("binary.m2_msun=" + num(q * m1_msun, "%.17g"));
              c.overrides.push_back("boundaries.outer_radius=" + num(1.2 * Binary{q}.l1(), "%.17g"));
            }
            if (f != 1.0) {
              c.overrides.push_back("sph.h=" + num(f * h, "%.17g"));
              c.overrides.push_back("boundaries.accretion_radius_h=" + num(r_acc / (f * h), "%.17g"));
            }
            m.push_back(std::move(c));
          }
  }
  return m;
}

bool stability_case_matches(const StabilityCase& c, const std::string& filter) {
  if (filter.empty()) return true;
  if (c.settings.empty())
    throw InputError("--only " + filter + ": parameter=value filters apply to the product's cases only (case " +
                     c.name + ")");
  auto number = [&](std::string v, const std::string& term) {
    // A number or a fraction a/b ("5/3").
    const auto slash = v.find('/');
    try {
      std::size_t n = 0;
      if (slash == std::string::npos) {
        const double x = std::stod(v, &n);
        if (n == v.size()) return x;
      } else {
        const std::string a = v.substr(0, slash), b = v.substr(slash + 1);
        std::size_t nb = 0;
        const double x = std::stod(a, &n), y = std::stod(b, &nb);
        if (n == a.size() && nb == b.size() && y != 0) return x / y;
      }
    } catch (const std::exception&) {
    }
    throw InputError("--only: '" + term + "': the value must be a number, e.g. gamma=1.01 or gamma=5/3");
  };
  std::size_t start = 0;
  bool all = true;
  while (start <= filter.size()) {
    const std::size_t end = std::min(filter.find(',', start), filter.size());
    const std::string term = filter.substr(start, end - start);
    const std::size_t eq = term.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == term.size())
      throw InputError("--only: '" + term +
                       "' is not parameter=value (parameters: gamma, alpha_ss, mach, q, h; e.g. mach=50,h=0.5)");
    std::string key = term.substr(0, eq);
    std::string val = term.substr(eq + 1);
    if (key == "h") key = "h_factor";
    if (key == "h_factor" && val.size() > 2 && val.compare(val.size() - 2, 2, "h0") == 0) val.resize(val.size() - 2);
    if (key != "gamma" && key != "alpha_ss" && key != "mach" && key != "q" && key != "h_factor")
      throw InputError("--only: '" + term + "': unknown parameter '" + key +
                       "' (expected gamma, alpha_ss, mach, q or h)");
    const double want = number(val, term);
    const auto it = std::find_if(c.settings.begin(), c.settings.end(), [&](const auto& kv) { return kv.first == key; });
    if (it == c.settings.end() || it->second.empty()) {
      all = false;
    } else {
      const double have = std::stod(it->second);
      if (!(std::abs(have - want) <= 1e-4 * std::abs(have))) all = false;
    }
    start = end + 1;
  }
  return all;
}

StabilityOutcome run_stability_case(const std::string& scene_path, const std::vector<std::string>& base_overrides,
                                    const StabilityCase& c, const StabilityBounds& b) {
  std::vector<std::string> ov = base_overrides;
  ov.insert(ov.end(), c.overrides.begin(), c.overrides.end());
  ov.push_back("time.end=" + num(b.end_time, "%.17g"));
  ov.push_back("time.checkpoint_wall_s=0");
  if (!b.stepping.empty()) ov.push_back("time.stepping=\"" + b.stepping + "\"");
  StabilityOutcome out;
  out.c = c;
  const auto t0 = std::chrono::steady_clock::now();
  auto finish = [&](std::string status, std::string msg) {
    out.status = std::move(status);
    out.message = std::move(msg);
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  // A geometry that cannot work (injectors outside the ejection sphere) is
  // refused by the scene parser, naming [boundaries] outer_radius.
  Scene s;
  try {
    s = load_scene(scene_path, ov);
  } catch (const InputError& e) {
    return finish("stopped", e.what());
  }
  try {
    Simulation sim(s);
    sim.set_update_limit(b.max_updates);
    check_health(sim);
    const Binary& bin = sim.binary();
    const bool binary = s.frame == Frame::kBinary;
    auto e_of = [&](const Particles& p, std::size_t i) {
      const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
      const Vec3 r(p.x[i], p.y[i], p.z[i]);
      const double phi = binary ? bin.effective_potential(r) : s.frame == Frame::kPointMass ? -1.0 / r.norm() : 0.0;
      return p.mass[i] * (0.5 * v2 + p.internal_energy[i] + phi);
    };
    std::unordered_map<std::uint64_t, double> prev, cur;
    double E0 = 0;
    for (std::size_t i = 0; i < sim.particles().size(); ++i) {
      const double e = e_of(sim.particles(), i);
      prev[sim.particles().id[i]] = e;
      E0 += e;
    }
    double A = 0, D = 0, through = std::abs(E0), E = E0;
    out.dt_first = sim.next_dt();
    out.dt_min = out.dt_first;
    out.particles_max = sim.particles().size();
    while (sim.time() < b.end_time) {
      sim.step(b.end_time);
      check_health(sim);
      const Particles& p = sim.particles();
      cur.clear();
      cur.reserve(p.size());
      E = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double e = e_of(p, i);
        cur[p.id[i]] = e;
        E += e;
        if (!prev.count(p.id[i])) {
          A += e;
          through += std::abs(e);
        }
      }
      for (const auto& [id, e] : prev)
        if (!cur.count(id)) {
          D += e;
          through += std::abs(e);
        }
      std::swap(prev, cur);
      out.steps = sim.steps();
      out.time_reached = sim.time();
      out.particles_max = std::max(out.particles_max, p.size());
      out.particles_final = p.size();
      out.injected = sim.counts().injected;
      out.accreted = sim.counts().accreted;
      out.ejected = sim.counts().ejected;
      if (sim.time() < b.end_time) out.dt_min = std::min(out.dt_min, sim.next_dt());
      if (p.size() > b.max_particles)
        return finish("failed", std::to_string(p.size()) + " particles at t = " + num(sim.time()) +
                                    " exceed the bound " + std::to_string(b.max_particles));
      // With block steps one particle's short step does not pace the others:
      // only the health check's [time] min_dt applies there.
      if (!s.block_steps && sim.time() < b.end_time && sim.next_dt() < b.min_dt_ratio * out.dt_first)
        return finish("failed", "time-step " + num(sim.next_dt()) + " at t = " + num(sim.time()) + " fell below " +
                                    num(b.min_dt_ratio) + " x the first step's " + num(out.dt_first));
    }
    for (const auto& [id, e] : prev) through += std::abs(e);
    out.energy_residual = through > 0 ? std::abs(E - E0 - A + D) / through : 0.0;
    if (!s.block_steps && !(out.energy_residual <= b.energy_tolerance))
      return finish("failed", "energy budget residual " + num(out.energy_residual) + " above " + num(b.energy_tolerance));
    return finish("ok", "");
  } catch (const HealthError& e) {
    return finish("stopped", e.what());
  } catch (const RuntimeError& e) {
    return finish("stopped", e.what());
  }
}

std::string stability_csv(const std::vector<StabilityOutcome>& rows) {
  std::ostringstream o;
  // A column per setting (the product's), after the case and varied columns,
  // in the order of first appearance; none for the one-at-a-time matrix.
  std::vector<std::string> keys;
  for (const auto& r : rows)
    for (const auto& kv : r.c.settings)
      if (std::find(keys.begin(), keys.end(), kv.first) == keys.end()) keys.push_back(kv.first);
  o << "case,varied,";
  for (const auto& k : keys) o << k << ',';
  o << "status,time_reached,steps,particles_final,particles_max,injected,accreted,ejected,"
       "dt_first,dt_min,energy_residual,wall_s,message\n";
  for (const auto& r : rows) {
    std::string msg = r.message;
    std::replace(msg.begin(), msg.end(), '"', '\'');
    o << '"' << r.c.name << "\"," << r.c.varied << ',';
    for (const auto& k : keys) {
      const auto it =
          std::find_if(r.c.settings.begin(), r.c.settings.end(), [&](const auto& kv) { return kv.first == k; });
      if (it != r.c.settings.end()) o << it->second;
      o << ',';
    }
    o << r.status << ',' << num(r.time_reached) << ',' << r.steps
      << ',' << r.particles_final << ',' << r.particles_max << ',' << r.injected << ',' << r.accreted << ','
      << r.ejected << ',' << num(r.dt_first) << ',' << num(r.dt_min) << ',' << num(r.energy_residual) << ','
      << num(r.wall_s, "%.2f") << ",\"" << msg << "\"\n";
  }
  return o.str();
}

}  // namespace sphdisc::studies
