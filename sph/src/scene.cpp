#include "sphdisc/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "sphdisc/boundaries.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/roche.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Reads typed values out of the TOML tree, remembering which keys were used so
// that anything left over is reported as unknown.
class Reader {
 public:
  Reader(toml::table& root, std::string file) : root_(root), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& sec, const std::string& key, const std::string& what) const {
    throw InputError(file_ + ": [" + sec + "] " + key + ": " + what);
  }

  const toml::node* node(const std::string& sec, const std::string& key) {
    used_.insert(sec + "." + key);
    const toml::table* t = root_[sec].as_table();
    return t ? t->get(key) : nullptr;
  }
  bool has(const std::string& sec, const std::string& key) {
    const toml::table* t = root_[sec].as_table();
    return t && t->contains(key);
  }

  struct Range {
    double lo = -HUGE_VAL, hi = HUGE_VAL;
    bool lo_open = false, hi_open = false;
    std::string text() const {
      std::string s = lo_open ? "(" : "[";
      s += std::isinf(lo) ? "-inf" : fmt(lo);
      s += ", ";
      s += std::isinf(hi) ? "inf" : fmt(hi);
      s += hi_open ? ")" : "]";
      return s;
    }
    bool ok(double v) const {
      return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }
  };

  double number(const std::string& sec, const std::string& key, double def, Range r) {
    const toml::node* n = node(sec, key);
    double v = def;
    if (n) {
      if (auto f = n->value<double>(); f && (n->is_floating_point() || n->is_integer())) v = *f;
      else fail(sec, key, "expected a number in " + r.text());
    }
    if (!r.ok(v)) fail(sec, key, "expected a number in " + r.text() + ", got " + fmt(v));
    flat_[sec + "." + key] = fmt(v);
    return v;
  }
  int integer(const std::string& sec, const std::string& key, int def, int lo, int hi) {
    const toml::node* n = node(sec, key);
    long long v = def;
    if (n) {
      if (!n->is_integer()) fail(sec, key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      v = *n->value<long long>();
    }
    if (v < lo || v > hi)
      fail(sec, key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
    flat_[sec + "." + key] = std::to_string(v);
    return static_cast<int>(v);
  }
  bool boolean(const std::string& sec, const std::string& key, bool def) {
    const toml::node* n = node(sec, key);
    bool v = def;
    if (n) {
      if (!n->is_boolean()) fail(sec, key, "expected true or false");
      v = *n->value<bool>();
    }
    flat_[sec + "." + key] = v ? "true" : "false";
    return v;
  }
  std::string choice(const std::string& sec, const std::string& key, const std::string& def,
                     const std::vector<std::string>& allowed) {
    const toml::node* n = node(sec, key);
    std::string v = def;
    std::string list;
    for (auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
    if (n) {
      if (!n->is_string()) fail(sec, key, "expected one of " + list);
      v = *n->value<std::string>();
    }
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end())
      fail(sec, key, "expected one of " + list + ", got \"" + v + "\"");
    flat_[sec + "." + key] = v;
    return v;
  }
  std::vector<double> numbers(const std::string& sec, const std::string& key, Range r) {
    const toml::node* n = node(sec, key);
    std::vector<double> out;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(sec, key, "expected an array of numbers in " + r.text());
    std::string text;
    for (const auto& e : *a) {
      auto f = e.value<double>();
      if (!f || !(e.is_floating_point() || e.is_integer()) || !r.ok(*f))
        fail(sec, key, "expected an array of numbers in " + r.text());
      out.push_back(*f);
      text += (text.empty() ? "" : ",") + fmt(*f);
    }
    flat_[sec + "." + key] = "[" + text + "]";
    return out;
  }
  std::vector<bool> booleans3(const std::string& sec, const std::string& key) {
    const toml::node* n = node(sec, key);
    std::vector<bool> out(3, false);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(sec, key, "expected an array of 3 booleans (x, y, z)");
    for (std::size_t k = 0; k < 3; ++k) {
      if (!(*a)[k].is_boolean()) fail(sec, key, "expected an array of 3 booleans (x, y, z)");
      out[k] = *(*a)[k].value<bool>();
    }
    return out;
  }

  // Sections owned by other consumers are passed over here.
  void check_unknown(const std::set<std::string>& foreign_sections) const {
    for (const auto& [sec, val] : root_) {
      const std::string s(sec.str());
      if (foreign_sections.count(s)) continue;
      const toml::table* t = val.as_table();
      if (!t) throw InputError(file_ + ": " + s + ": unknown top-level key (expected a [section])");
      bool known_section = false;
      for (auto& u : used_)
        if (u.rfind(s + ".", 0) == 0) known_section = true;
      if (!known_section) throw InputError(file_ + ": [" + s + "]: unknown section");
      for (const auto& [key, v] : *t) {
        (void)v;
        if (!used_.count(s + "." + std::string(key.str())))
          throw InputError(file_ + ": [" + s + "] " + std::string(key.str()) + ": unknown key");
      }
    }
  }
  std::map<std::string, std::string>& flat() { return flat_; }

 private:
  toml::table& root_;
  std::string file_;
  std::set<std::string> used_;
  std::map<std::string, std::string> flat_;
};

void apply_override(toml::table& root, const std::string& ov, const std::string& file) {
  const auto eq = ov.find('=');
  const auto dot = ov.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq)
    throw InputError(file + ": --set " + ov + ": expected section.key=value");
  const std::string sec = ov.substr(0, dot), key = ov.substr(dot + 1, eq - dot - 1);
  const std::string value = ov.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    // A bare word (kernel=wendland_c2) is taken as a string.
    parsed = toml::table{{"v", value}};
  }
  if (!root.contains(sec)) root.insert(sec, toml::table{});
  toml::table* t = root[sec].as_table();
  if (!t) throw InputError(file + ": --set " + ov + ": " + sec + " is not a section");
  t->insert_or_assign(key, *parsed.get("v"));
}

}  // namespace

std::vector<double> Scene::output_times() const {
  std::vector<double> t;
  for (double s : snapshot_times)
    if (s > 0 && s < end_time) t.push_back(s);
  if (snapshot_interval > 0)
    for (int k = 1; k * snapshot_interval < end_time * (1 - 1e-12); ++k) t.push_back(k * snapshot_interval);
  t.push_back(end_time);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }), t.end());
  return t;
}

double Scene::nozzle_distance() const {
  return nozzle_radius / std::sin(0.5 * injector_aperture_deg * M_PI / 180.0);
}

double Scene::injector_distance() const {
  return injector_layout == InjectorLayout::kNozzle ? nozzle_distance() : injector_distance_h * h;
}

Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << source << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw InputError(m.str());
  }
  // An empty file is a mistake (a truncated copy, a wrong path), not a request
  // for every default: say so rather than run a 22-orbit-time default scene.
  if (root.empty() && overrides.empty())
    throw InputError(source + ": empty scene (no [section] at all; expected e.g. [binary], [sph], [time])");
  for (const auto& ov : overrides) apply_override(root, ov, source);

  Reader r(root, source);
  using R = Reader::Range;
  Scene s;
  s.source = source;

  // [binary]: M1 and M2, or M1 and q; separation in cm or the period.
  s.m1_msun = r.number("binary", "m1_msun", 1.0, R{0, 1e3, true, false});
  if (r.has("binary", "q") && r.has("binary", "m2_msun"))
    r.fail("binary", "q", "give either q or m2_msun, not both");
  if (r.has("binary", "q")) s.m2_msun = s.m1_msun * r.number("binary", "q", 1.0, R{0, 1e3, true, false});
  else s.m2_msun = r.number("binary", "m2_msun", 1.0, R{0, 1e3, true, false});
  const int n_sep = r.has("binary", "separation_cm") + r.has("binary", "period_hours") + r.has("binary", "period_days");
  if (n_sep > 1) r.fail("binary", "separation_cm", "give one of separation_cm, period_hours, period_days");
  if (r.has("binary", "period_hours"))
    s.separation_cm = Units::separation_from_period(
        s.m1_msun, s.m2_msun, 3600.0 * r.number("binary", "period_hours", 1, R{0, 1e6, true, false}));
  else if (r.has("binary", "period_days"))
    s.separation_cm = Units::separation_from_period(
        s.m1_msun, s.m2_msun, cgs::day * r.number("binary", "period_days", 1, R{0, 1e6, true, false}));
  else
    s.separation_cm = r.number("binary", "separation_cm", 1e11, R{0, 1e18, true, false});
  r.flat()["binary.separation_cm"] = fmt(s.separation_cm);
  r.flat()["binary.m2_msun"] = fmt(s.m2_msun);

  // [gas]
  s.gamma = r.number("gas", "gamma", 1.01, R{1, 5.0 / 3.0 + 1e-12, true, false});
  s.mean_molecular_weight = r.number("gas", "mean_molecular_weight", 1.0, R{0, 100, true, false});
  s.initial_temperature_K = r.number("gas", "initial_temperature_K", 1e4, R{0, 1e10, true, false});

  // [sph]
  s.kernel = kernel_from_name(r.choice("sph", "kernel", "m4", {"m4", "wendland_c2"}));
  s.h = r.number("sph", "h", 0.005, R{0, 1, true, false});
  s.alpha = r.number("sph", "alpha", 1.0, R{0, 10});
  s.beta = r.number("sph", "beta", 2.0, R{0, 20});
  s.xi = r.number("sph", "xi", 0.01, R{0, 1, true, false});
  s.dimensions = r.integer("sph", "dimensions", 3, 1, 3);
  s.particle_mass = r.number("sph", "particle_mass", 0.0, R{0, 1e30});
  s.max_particles = static_cast<std::size_t>(r.integer("sph", "max_particles", 10000000, 1, 2000000000));
  s.adaptive_h = r.choice("sph", "smoothing", "fixed", {"fixed", "adaptive"}) == "adaptive";
  {
    const double default_n = s.dimensions == 1 ? 4.8 : s.dimensions == 2 ? 18.1 : 57.9;  // eta = 1.2
    s.target_neighbours = r.number("sph", "target_neighbours", default_n, R{1, 10000, true, true});
    s.h_min_h = r.number("sph", "h_min", 0.0, R{0, 1e6});
    s.h_max_h = r.number("sph", "h_max", 8.0, R{0, 1e6, true, true});
    s.h_tolerance = r.number("sph", "h_tolerance", 1e-4, R{1e-12, 0.1, true, true});
    if (!(s.h_max_h > s.h_min_h)) r.fail("sph", "h_max", "must exceed [sph] h_min");
  }

  // [physics]
  const std::string frame = r.choice("physics", "frame", "binary", {"binary", "point_mass", "none"});
  s.frame = frame == "binary" ? Frame::kBinary : frame == "point_mass" ? Frame::kPointMass : Frame::kNone;
  s.artificial_viscosity = r.boolean("physics", "artificial_viscosity", true);

  // [injection]
  s.injection = r.boolean("injection", "enabled", s.frame == Frame::kBinary);
  if (s.injection && s.frame != Frame::kBinary)
    r.fail("injection", "enabled", "L1 injection needs [physics] frame = \"binary\"");
  s.injection_velocity_kms = r.number("injection", "velocity_kms", 130.0, R{0, 1e5, true, false});
  s.injection_temperature_K = r.number("injection", "temperature_K", 1e4, R{0, 1e10, true, false});
  s.injector_layout = r.choice("injection", "layout", "paper", {"paper", "nozzle"}) == "nozzle"
                          ? InjectorLayout::kNozzle : InjectorLayout::kPaper;
  s.injector_aperture_deg = r.number("injection", "aperture_deg", 57.0, R{0, 180, true, true});
  // Each layout's own keys; one given for the other layout is a mistake, not a no-op.
  const bool nozzle = s.injector_layout == InjectorLayout::kNozzle;
  for (const char* k : {"injectors", "distance_h"})
    if (nozzle && r.has("injection", k))
      r.fail("injection", k, "applies to layout = \"paper\" only (the nozzle is sized by nozzle_radius)");
  for (const char* k : {"nozzle_radius", "density"})
    if (!nozzle && r.has("injection", k)) r.fail("injection", k, "applies to layout = \"nozzle\" only");
  if (nozzle) {
    s.nozzle_radius = r.number("injection", "nozzle_radius", 0.0074635, R{0, 0.1, true, false});
    s.injection_density = r.number("injection", "density", 1.0, R{0, 1e12, true, false});
  } else {
    s.injector_count = r.integer("injection", "injectors", 7, 1, 1000);
    s.injector_distance_h = r.number("injection", "distance_h", 1.0, R{0, 100, true, false});
  }

  // [viscosity]
  s.physical_viscosity = r.boolean("viscosity", "enabled", false);
  s.viscosity_law = r.choice("viscosity", "law", "shakura_sunyaev", {"shakura_sunyaev", "constant"}) == "constant"
                        ? ViscosityLaw::kConstant : ViscosityLaw::kShakuraSunyaev;
  s.alpha_ss = r.number("viscosity", "alpha_ss", 0.0, R{0, 10});
  s.nu = r.number("viscosity", "nu", 0.0, R{0, 1e6});
  s.zeta_v = r.number("viscosity", "zeta_v", 0.0, R{0, 1e6});
  s.viscous_integrator = r.choice("viscosity", "integrator", "explicit", {"explicit", "rkl2"}) == "rkl2"
                             ? ViscousIntegrator::kRKL2 : ViscousIntegrator::kExplicit;
  if (s.physical_viscosity && s.viscosity_law == ViscosityLaw::kShakuraSunyaev && s.frame == Frame::kNone)
    r.fail("viscosity", "law", "shakura_sunyaev needs a central mass ([physics] frame binary or point_mass)");

  // [boundaries]
  s.accretion_radius_h = r.number("boundaries", "accretion_radius_h", 4.0, R{0, 1e6});
  s.outer_radius = r.number("boundaries", "outer_radius", 0.6, R{0, 1e6, true, false});
  const auto per = r.booleans3("boundaries", "periodic");
  const auto bmin = r.numbers("boundaries", "box_min", R{});
  const auto bmax = r.numbers("boundaries", "box_max", R{});
  for (int k = 0; k < 3; ++k) {
    s.periodic[k] = per[k];
    if (!bmin.empty()) s.box_min[k] = bmin.at(k);
    if (!bmax.empty()) s.box_max[k] = bmax.at(k);
  }
  if ((!bmin.empty() && bmin.size() != 3) || (!bmax.empty() && bmax.size() != 3))
    r.fail("boundaries", "box_min", "expected 3 numbers");
  for (int k = 0; k < 3; ++k)
    if (s.periodic[k] && !(s.box_max[k] > s.box_min[k] + 6 * s.h))
      r.fail("boundaries", "box_max", "a periodic box must be wider than 6 h in every periodic direction");

  // [time]
  s.end_time = r.number("time", "end", 22.0, R{0, 1e9});
  s.snapshot_times = r.numbers("time", "snapshots", R{0, 1e9});
  std::sort(s.snapshot_times.begin(), s.snapshot_times.end());
  s.snapshot_interval = r.number("time", "snapshot_interval", 0.0, R{0, 1e9});
  s.diagnostics_interval = r.number("time", "diagnostics_interval", 0.1, R{0, 1e9, true, false});
  s.courant = r.number("time", "courant", 0.3, R{0, 1, true, false});
  s.force_factor = r.number("time", "force_factor", 0.25, R{0, 1, true, false});
  s.energy_factor = r.number("time", "energy_factor", 0.3, R{0, 1, true, false});
  s.viscous_factor = r.number("time", "viscous_factor", 0.25, R{0, 1, true, false});
  s.max_dt = r.number("time", "max_dt", 0.05, R{0, 1e9, true, false});
  s.reorder_every = r.integer("time", "reorder_every", 25, 0, 1000000);
  s.block_steps = r.choice("time", "stepping", "global", {"global", "block"}) == "block";
  s.step_limiter = r.boolean("time", "limiter", true);
  // Run health and restart checkpoints (docs/robustness.md).
  s.min_dt = r.number("time", "min_dt", 1e-10, R{0, 1e9});
  s.checkpoint_wall_s = r.number("time", "checkpoint_wall_s", 900.0, R{0, 1e9});
  s.checkpoint_interval = r.number("time", "checkpoint_interval", 0.0, R{0, 1e9});

  // [initial]
  const std::string setup = r.choice("initial", "setup", "none", {"none", "sod", "shear_wave", "ring", "lattice"});
  s.setup = setup == "sod" ? InitialSetup::kSod : setup == "shear_wave" ? InitialSetup::kShearWave
          : setup == "ring" ? InitialSetup::kRing : setup == "lattice" ? InitialSetup::kLattice
          : InitialSetup::kNone;
  // Setup parameters (documented in docs/scenes.md), each range-checked.
  struct P { const char* key; double def; R range; };
  const std::vector<P> params = {
      {"spacing", 0.0, R{0, 1e6}},            // lattice spacing (0: h / 1.2)
      {"rho_left", 1.0, R{0, 1e12, true}}, {"p_left", 1.0, R{0, 1e12, true}},
      {"rho_right", 0.125, R{0, 1e12, true}}, {"p_right", 0.1, R{0, 1e12, true}},
      {"x_min", -1.0, R{}}, {"x_max", 1.0, R{}},
      {"amplitude", 1e-3, R{0, 1e3}}, {"density", 1.0, R{0, 1e12, true}}, {"pressure", 1.0, R{0, 1e12, true}},
      {"radius", 1.0, R{0, 1e6, true}}, {"tau0", 0.016, R{0, 10, true}}, {"ring_mass", 1e-3, R{0, 1e6, true}},
      {"particles", 20000, R{1, 1e8}}, {"thickness", 0.0, R{0, 1e6}}, {"seed", 1, R{0, 1e12}},
  };
  for (const auto& p : params)
    if (r.has("initial", p.key) || s.setup != InitialSetup::kNone)
      s.setup_params[p.key] = r.number("initial", p.key, p.def, p.range);

  // Injectors outside the ejection sphere would lose every new particle at once
  // (e.g. q = 0.05, where L1 lies at 0.81 d12, with the paper's 0.6).
  if (s.injection && s.frame == Frame::kBinary) {
    const double x_l1 = Binary{s.q()}.l1();
    if (s.injector_layout == InjectorLayout::kNozzle && s.nozzle_distance() >= 0.5 * x_l1)
      r.fail("injection", "nozzle_radius",
             "the nozzle's cap (" + fmt(s.nozzle_distance()) + " d12 from L1 for aperture_deg " +
                 fmt(s.injector_aperture_deg) + ") must lie within half the distance from L1 to the primary (" +
                 fmt(x_l1) + " d12)");
    if (s.injector_layout == InjectorLayout::kNozzle) {
      // Lattice cells in the nozzle (boundaries.cpp): a typo in h or the radius
      // must not become a billion injectors.
      const double a = kNozzleSpacing * s.h;
      const double cells = s.dimensions == 2 ? 2 * s.nozzle_radius / a
                                             : M_PI * s.nozzle_radius * s.nozzle_radius / (0.5 * std::sqrt(3.0) * a * a);
      if (cells > 1e6)
        r.fail("injection", "nozzle_radius",
               "the nozzle would hold ~" + fmt(cells) + " injectors at [sph] h = " + fmt(s.h) + " (at most 1e6)");
    }
    if (x_l1 - s.injector_distance() >= s.outer_radius)
      r.fail("boundaries", "outer_radius",
             "must exceed the injectors' distance from the primary (L1 at " + fmt(x_l1) +
                 " d12 for q = " + fmt(s.q()) + "), got " + fmt(s.outer_radius));
  }
  r.check_unknown({"observe"});
  if (const toml::table* obs = root["observe"].as_table()) {
    std::ostringstream o;
    o << toml::table{{"observe", *obs}};
    s.foreign_toml = o.str();
  }
  if (s.setup == InitialSetup::kNone && !s.injection)
    r.fail("initial", "setup", "no initial particles and no injection: the run would be empty");
  s.flat = r.flat();
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path, overrides);
}

KernelKind kernel_from_name(const std::string& name) {
  if (name == "m4") return KernelKind::kM4CubicSpline;
  if (name == "wendland_c2") return KernelKind::kWendlandC2;
  throw InputError("kernel: expected \"m4\" or \"wendland_c2\", got \"" + name + "\"");
}
const char* kernel_name(KernelKind k) {
  return k == KernelKind::kM4CubicSpline ? "m4" : "wendland_c2";
}

}  // namespace sphdisc
