#include "sphdisc/observe/products.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::observe {
namespace {

// Typed access to one TOML table, every failure one line naming file and key.
class Section {
 public:
  Section(const toml::table* t, std::string file, std::string name)
      : t_(t), file_(std::move(file)), name_(std::move(name)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(file_ + ": [" + name_ + "] " + key + ": " + what);
  }
  const toml::node* get(const std::string& key) {
    seen_.insert(key);
    return t_ ? t_->get(key) : nullptr;
  }
  double number(const std::string& key, double def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!(n->is_floating_point() || n->is_integer())) fail(key, "expected a number");
    const double v = *n->value<double>();
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }
  int integer(const std::string& key, int def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_integer()) fail(key, "expected an integer");
    const auto v = *n->value<int64_t>();
    if (v < 0 || v > 1000000) fail(key, "expected an integer in [0, 1000000]");
    return static_cast<int>(v);
  }
  std::string text(const std::string& key, const std::string& def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_string()) fail(key, "expected a string");
    return *n->value<std::string>();
  }
  void check_unknown() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (!seen_.count(key)) fail(key, "unknown key");
    }
  }

 private:
  const toml::table* t_;
  std::string file_, name_;
  std::set<std::string> seen_;
};

std::string emissivity_text(const ObserveConfig& c) {
  char b[160];
  const auto& e = c.emission;
  std::snprintf(b, sizeof b, "m rho^%g T^%g, %g<=T<=%g K, %s", e.density_exponent,
                e.temperature_exponent, e.temperature_min_K, e.temperature_max_K,
                c.emitter.c_str());
  return b;
}

}  // namespace

ObserveProducts parse_products(const std::vector<std::string>& names) {
  ObserveProducts p{false, false, false, false, false, false, false};
  // In the order of kProductNames.
  bool* flag[] = {&p.line_profiles, &p.trailed_spectra, &p.doppler_map, &p.doppler_map_fbp,
                  &p.overlays,      &p.png,             &p.disc};
  for (const auto& name : names) {
    const auto it = std::find(kProductNames.begin(), kProductNames.end(), name);
    if (it == kProductNames.end()) {
      std::string all;
      for (const auto& k : kProductNames) all += (all.empty() ? "" : ", ") + k;
      throw InputError("'" + name + "' is not one of " + all);
    }
    *flag[it - kProductNames.begin()] = true;
  }
  return p;
}

std::vector<double> orbit_phases(int n) {
  std::vector<double> p(n);
  for (int k = 0; k < n; ++k) p[k] = static_cast<double>(k) / n;
  return p;
}

ObserveConfig observe_config_from_toml(const toml::table& scene, const std::string& file) {
  ObserveConfig c;
  const toml::node* obs_node = scene.get("observe");
  if (obs_node && !obs_node->is_table())
    throw InputError(file + ": observe: expected a [observe] section");
  const toml::table* obs = obs_node ? obs_node->as_table() : nullptr;
  Section s(obs, file, "observe");
  c.observer.inclination_deg = s.number("inclination_deg", c.observer.inclination_deg);
  c.observer.gamma_kms = s.number("gamma_kms", c.observer.gamma_kms);
  if (const toml::node* p = s.get("phases")) {
    if (p->is_string()) {
      try {
        c.phases = phase_preset(*p->value<std::string>());
      } catch (const InputError& e) {
        s.fail("phases", e.what());
      }
    } else if (const toml::array* a = p->as_array()) {
      c.phases.clear();
      for (const auto& e : *a) {
        if (!(e.is_floating_point() || e.is_integer()))
          s.fail("phases", "expected an array of numbers or a preset name");
        c.phases.push_back(*e.value<double>());
      }
    } else {
      s.fail("phases", "expected an array of numbers or a preset name");
    }
  }
  c.n_phases = s.integer("n_phases", c.n_phases);
  c.velocity_max_kms = s.number("velocity_max_kms", c.velocity_max_kms);
  c.velocity_bins = s.integer("velocity_bins", c.velocity_bins);
  c.map_pixels = s.integer("map_pixels", c.map_pixels);
  c.map_velocity_max_kms = s.number("map_velocity_max_kms", c.map_velocity_max_kms);
  try {
    c.fbp_window = parse_fbp_window(s.text("fbp_window", to_string(c.fbp_window)));
  } catch (const InputError& e) {
    s.fail("fbp_window", e.what());
  }
  c.fbp_cutoff = s.number("fbp_cutoff", c.fbp_cutoff);
  c.stream_v_start_kms = s.number("stream_v_start_kms", c.stream_v_start_kms);
  c.scene = file;
  if (const toml::node* p = s.get("products")) {
    const toml::array* a = p->as_array();
    if (!a) s.fail("products", "expected an array of product names");
    std::vector<std::string> names;
    for (const auto& e : *a) {
      const auto name = e.value<std::string>();
      if (!name) s.fail("products", "expected an array of product names");
      names.push_back(*name);
    }
    try {
      c.products = parse_products(names);
    } catch (const InputError& x) {
      s.fail("products", x.what());
    }
  }
  // [observe.emission]
  const toml::node* em_node = obs ? obs->get("emission") : nullptr;
  if (em_node && !em_node->is_table()) s.fail("emission", "expected a table [observe.emission]");
  s.get("emission");
  Section e(em_node ? em_node->as_table() : nullptr, file, "observe.emission");
  auto& m = c.emission;
  c.emitter = e.text("emitter", c.emitter);
  try {
    m.emitter_mass_amu = emitter_mass_amu(c.emitter);
  } catch (const InputError& x) {
    e.fail("emitter", x.what());
  }
  m.emitter_mass_amu = e.number("emitter_mass_amu", m.emitter_mass_amu);
  m.turbulence_kms = e.number("turbulence_kms", m.turbulence_kms);
  m.instrumental_fwhm_kms = e.number("instrumental_fwhm_kms", m.instrumental_fwhm_kms);
  m.density_exponent = e.number("density_exponent", m.density_exponent);
  m.temperature_exponent = e.number("temperature_exponent", m.temperature_exponent);
  m.density_ref = e.number("density_ref", m.density_ref);
  m.temperature_ref_K = e.number("temperature_ref_K", m.temperature_ref_K);
  m.temperature_min_K = e.number("temperature_min_K", m.temperature_min_K);
  m.temperature_max_K = e.number("temperature_max_K", m.temperature_max_K);
  e.check_unknown();
  s.check_unknown();
  validate(c, file + ": [observe]");
  return c;
}

void validate(const ObserveConfig& c, const std::string& where) {
  auto bad = [&](const std::string& key, const std::string& what) {
    throw InputError(where + " " + key + ": " + what);
  };
  if (!(c.observer.inclination_deg > 0 && c.observer.inclination_deg <= 90))
    bad("inclination_deg", "expected degrees in (0, 90]");
  if (c.phases.empty() && c.products.line_profiles) bad("phases", "expected at least one phase");
  for (double p : c.phases)
    if (!std::isfinite(p)) bad("phases", "expected finite numbers");
  if (c.n_phases < 2 && (c.products.trailed_spectra || c.products.doppler_map_fbp))
    bad("n_phases", "expected >= 2 phases for trailed spectra");
  if (c.velocity_bins < 8) bad("velocity_bins", "expected >= 8");
  if (c.velocity_max_kms < 0) bad("velocity_max_kms", "expected >= 0 (0: automatic)");
  if (c.map_pixels != 0 && c.map_pixels < 8) bad("map_pixels", "expected 0 (automatic) or >= 8");
  if (c.map_velocity_max_kms < 0) bad("map_velocity_max_kms", "expected >= 0 (0: automatic)");
  if (!(c.fbp_cutoff > 0 && c.fbp_cutoff <= 1)) bad("fbp_cutoff", "expected a number in (0, 1]");
  const auto& m = c.emission;
  if (!(m.emitter_mass_amu > 0)) bad("emitter_mass_amu", "expected > 0");
  if (m.turbulence_kms < 0) bad("turbulence_kms", "expected >= 0");
  if (m.instrumental_fwhm_kms < 0) bad("instrumental_fwhm_kms", "expected >= 0");
  if (!(m.density_ref > 0)) bad("density_ref", "expected > 0");
  if (!(m.temperature_ref_K > 0)) bad("temperature_ref_K", "expected > 0");
  if (!(m.temperature_min_K >= 0 && m.temperature_max_K > m.temperature_min_K))
    bad("temperature_min_K", "expected 0 <= temperature_min_K < temperature_max_K");
}

namespace {
std::string deg(double d) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g#uo#d", d);
  return b;
}
}  // namespace

ObserveResult run_products(const Snapshot& snap, const ObserveConfig& cfg,
                           const std::string& out_dir) {
  validate(cfg, "observe");
  const ObserveProducts& want = cfg.products;
  const Emitters em = make_emitters(snap, cfg.emission);
  const Observer& obs = cfg.observer;

  ObserveResult res;
  res.k1_kms = k1_kms(snap.q, em.v0_kms, obs.inclination_deg);
  res.k2_kms = k2_kms(snap.q, em.v0_kms, obs.inclination_deg);
  double vmax = cfg.velocity_max_kms;
  if (vmax == 0) {
    // The reach of 99.5% of the emitting particles, 5% margin, rounded up to
    // 50 km/s so that axes of similar snapshots agree. The few particles about
    // to be accreted (v_K(0.02 d12) ~ 2600 km/s) fall off the axis: they would
    // otherwise make it three times wider than the disc.
    vmax = std::ceil(1.05 * max_radial_speed_kms(em, obs, cfg.emission.instrumental_fwhm_kms,
                                                 0.995) / 50.0) * 50.0;
  }
  res.velocity_max_kms = vmax;
  const VelocityAxis axis = VelocityAxis::symmetric(vmax, cfg.velocity_bins);
  const MapGrid grid{cfg.map_pixels ? cfg.map_pixels : cfg.velocity_bins,
                     cfg.map_velocity_max_kms > 0 ? cfg.map_velocity_max_kms : vmax};

  FitsMetadata meta;
  meta.inclination_deg = obs.inclination_deg;
  meta.q = snap.q;
  meta.k1_kms = res.k1_kms;
  meta.k2_kms = res.k2_kms;
  meta.gamma_kms = obs.gamma_kms;
  meta.snapshot = std::filesystem::path(snap.source).filename().string();
  const auto scene_it = snap.parameters.find(layout::kParamSceneFile);
  meta.scene = !cfg.scene.empty() ? cfg.scene
               : scene_it != snap.parameters.end() ? scene_it->second
                                                   : meta.snapshot;
  meta.time = snap.time;
  meta.emissivity = emissivity_text(cfg);

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || !std::filesystem::is_directory(out_dir))
    throw IoError(out_dir + ": cannot create output directory");
  auto file = [&](const char* name) {
    res.files.push_back((std::filesystem::path(out_dir) / name).string());
    return res.files.back();
  };

  std::vector<OverlayCurve> overlays;
  if (want.overlays || want.disc || (want.png && (want.doppler_map || want.doppler_map_fbp))) {
    OverlayOptions oo;
    double v_start = cfg.stream_v_start_kms;
    if (v_start < 0) {
      v_start = 0;
      const auto it = snap.parameters.find(layout::kParamInjectionVelocity);
      if (it != snap.parameters.end()) {
        char* end = nullptr;
        const double v = std::strtod(it->second.c_str(), &end);
        if (end != it->second.c_str() && std::isfinite(v) && v >= 0) v_start = v;
      }
    }
    oo.stream_v_start = v_start / em.v0_kms;
    overlays = make_overlays(snap.q, em.v0_kms, obs.inclination_deg, oo);
  }
  if (want.disc) {
    write_disc_png(file("disc.png"), snap, overlays);
    write_column_density_png(file("column_density.png"), snap, overlays);
  }
  if (want.overlays) {
    write_overlays_fits(file("overlays.fits"), overlays, meta);
    write_overlays_csv(file("overlays.csv"), overlays);
  }
  if (want.line_profiles) {
    const TrailedSpectra lp =
        line_profiles(em, obs, cfg.phases, axis, cfg.emission.instrumental_fwhm_kms);
    write_line_profiles_fits(file("line_profiles.fits"), lp, meta);
    write_line_profiles_csv(file("line_profiles.csv"), lp);
    if (want.png) write_profiles_png(file("line_profiles.png"), lp, {"Line profiles, i = " + deg(obs.inclination_deg)});
  }
  if (want.trailed_spectra || want.doppler_map_fbp) {
    const TrailedSpectra ts = line_profiles(em, obs, orbit_phases(cfg.n_phases), axis,
                                            cfg.emission.instrumental_fwhm_kms);
    if (want.trailed_spectra) {
      write_trailed_spectra_fits(file("trailed_spectra.fits"), ts, meta);
      if (want.png)
        write_trailed_png(file("trailed_spectra.png"), ts, {"Trailed spectra, i = " + deg(obs.inclination_deg)});
    }
    if (want.doppler_map_fbp) {
      const DopplerMap fbp = filtered_back_projection(ts, grid, cfg.fbp_window, cfg.fbp_cutoff);
      write_doppler_map_fits(file("doppler_map_fbp.fits"), fbp, meta, "fbp",
                             "Filtered back-projection, window " + to_string(cfg.fbp_window) +
                                 ", cutoff " + std::to_string(cfg.fbp_cutoff) + " Nyquist");
      if (want.png)
        write_map_png(file("doppler_map_fbp.png"), fbp, overlays,
                      {"Doppler map, filtered back-projection (" + to_string(cfg.fbp_window) + " window)"});
    }
  }
  if (want.doppler_map) {
    const DopplerMap model = model_doppler_map(em, obs, grid);
    write_doppler_map_fits(file("doppler_map.fits"), model, meta, "model",
                           "Model map: emission-weighted particles binned at (Vx, Vy).");
    if (want.png) write_map_png(file("doppler_map.png"), model, overlays, {"Model Doppler map, i = " + deg(obs.inclination_deg)});
  }
  return res;
}

}  // namespace sphdisc::observe
