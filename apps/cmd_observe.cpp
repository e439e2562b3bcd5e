// sphdisc observe SNAPSHOT.h5 --out DIR: line profiles, trailed spectra, model
// and back-projected Doppler maps, overlays and quick-look PNGs of a snapshot.
// The work is observe::run_products; this file only maps options onto it.
#include <cstdio>
#include <memory>
#include <sstream>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace {
namespace ob = sphdisc::observe;

struct Options {
  std::string snapshot, out, config, phases, products, emitter, window;
  double inclination = 0, gamma = 0, v_max = 0, map_v_max = 0, turbulence = 0, fwhm = 0;
  double density_exponent = 0, temperature_exponent = 0, t_min = 0, t_max = 0, cutoff = 1;
  int n_phases = 0, bins = 0, map_pixels = 0;
  bool overwrite = false;
  std::map<std::string, CLI::Option*> given;
  bool has(const std::string& k) const { return given.at(k)->count() > 0; }
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<double> parse_phases(const std::string& text) {
  if (!text.empty() && (std::isalpha(static_cast<unsigned char>(text[0]))))
    return ob::phase_preset(text);
  std::vector<double> p;
  for (const auto& item : split(text)) {
    try {
      std::size_t used = 0;
      p.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw sphdisc::InputError("--phases: '" + item + "' is not a number (expected e.g. 0,0.25,0.5 or 'paper')");
    }
  }
  if (p.empty()) throw sphdisc::InputError("--phases: expected at least one phase");
  return p;
}

int run(const Options& o) {
  ob::ObserveConfig c;
  if (!o.config.empty()) {
    toml::table t;
    try {
      t = toml::parse_file(o.config);
    } catch (const toml::parse_error& e) {
      throw sphdisc::InputError(o.config + ": line " + std::to_string(e.source().begin.line) +
                                ": " + std::string(e.description()));
    }
    c = ob::observe_config_from_toml(t, o.config);
  }
  if (o.has("--inclination")) c.observer.inclination_deg = o.inclination;
  if (o.has("--gamma")) c.observer.gamma_kms = o.gamma;
  if (o.has("--phases")) c.phases = parse_phases(o.phases);
  if (o.has("--n-phases")) c.n_phases = o.n_phases;
  if (o.has("--v-max")) c.velocity_max_kms = o.v_max;
  if (o.has("--bins")) c.velocity_bins = o.bins;
  if (o.has("--map-pixels")) c.map_pixels = o.map_pixels;
  if (o.has("--map-v-max")) c.map_velocity_max_kms = o.map_v_max;
  if (o.has("--emitter")) {
    c.emitter = o.emitter;
    c.emission.emitter_mass_amu = ob::emitter_mass_amu(o.emitter);
  }
  if (o.has("--turbulence")) c.emission.turbulence_kms = o.turbulence;
  if (o.has("--instrumental-fwhm")) c.emission.instrumental_fwhm_kms = o.fwhm;
  if (o.has("--density-exponent")) c.emission.density_exponent = o.density_exponent;
  if (o.has("--temperature-exponent")) c.emission.temperature_exponent = o.temperature_exponent;
  if (o.has("--t-min")) c.emission.temperature_min_K = o.t_min;
  if (o.has("--t-max")) c.emission.temperature_max_K = o.t_max;
  if (o.has("--window")) c.fbp_window = ob::parse_fbp_window(o.window);
  if (o.has("--cutoff")) c.fbp_cutoff = o.cutoff;
  if (o.has("--products")) {
    try {
      c.products = ob::parse_products(split(o.products));
    } catch (const sphdisc::InputError& e) {
      throw sphdisc::InputError(std::string("--products: ") + e.what());
    }
  }
  ob::validate(c, "option");
  auto claim = sphdisc::OutputClaim::folder(o.out, {"observe", o.snapshot, sphdisc::new_or_overwrite(o.overwrite)});
  // A snapshot that does not read leaves nothing: the claim removes the folder it made.
  const ob::Snapshot snap = ob::read_snapshot(o.snapshot);
  const ob::ObserveResult r = ob::run_products(snap, c, o.out);
  claim.finish();
  std::printf("K1 = %.3f km/s, K2 = %.3f km/s, velocity axis +-%.1f km/s\n", r.k1_kms, r.k2_kms,
              r.velocity_max_kms);
  for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"observe", "Synthetic observations of a snapshot: line profiles, trailed spectra, Doppler maps",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("snapshot", o->snapshot, "snapshot (HDF5, GADGET-4 layout)")->required();
       sub.add_option("--out", o->out, "output directory")->required();
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--config", o->config, "scene TOML whose [observe] section sets defaults");
       auto& g = o->given;
       g["--inclination"] = sub.add_option("--inclination", o->inclination, "inclination in degrees (default 90)");
       g["--gamma"] = sub.add_option("--gamma", o->gamma, "systemic velocity, km/s");
       g["--phases"] = sub.add_option("--phases", o->phases,
                                      "line-profile phases: 0,0.25,0.5 or a preset "
                                      "(paper, superior-conjunction, first-quadrature, second-quadrature)");
       g["--n-phases"] = sub.add_option("--n-phases", o->n_phases, "trailed-spectra phases over one orbit (default 50)");
       g["--v-max"] = sub.add_option("--v-max", o->v_max, "velocity axis half-width, km/s (default: from the particles)");
       g["--bins"] = sub.add_option("--bins", o->bins, "velocity bins (default 256)");
       g["--map-pixels"] = sub.add_option("--map-pixels", o->map_pixels, "Doppler map pixels per side (default: bins)");
       g["--map-v-max"] = sub.add_option("--map-v-max", o->map_v_max, "Doppler map half-width, km/s (default: v-max)");
       g["--emitter"] = sub.add_option("--emitter", o->emitter, "emitting species for the thermal width: H He C N O Ca Fe");
       g["--turbulence"] = sub.add_option("--turbulence", o->turbulence, "turbulent width, km/s");
       g["--instrumental-fwhm"] = sub.add_option("--instrumental-fwhm", o->fwhm, "instrumental FWHM, km/s");
       g["--density-exponent"] = sub.add_option("--density-exponent", o->density_exponent, "emissivity ~ m rho^a");
       g["--temperature-exponent"] = sub.add_option("--temperature-exponent", o->temperature_exponent, "emissivity ~ m T^b");
       g["--t-min"] = sub.add_option("--t-min", o->t_min, "emitting only above this temperature, K");
       g["--t-max"] = sub.add_option("--t-max", o->t_max, "emitting only below this temperature, K");
       g["--window"] = sub.add_option("--window", o->window, "FBP window: ram-lak shepp-logan cosine hamming hann");
       g["--cutoff"] = sub.add_option("--cutoff", o->cutoff, "FBP cut-off, fraction of Nyquist");
       g["--products"] = sub.add_option("--products", o->products,
                                        "comma list of line_profiles,trailed_spectra,doppler_map,"
                                        "doppler_map_fbp,overlays,png,disc (default all)");
       return [o] { return run(*o); };
     }}};
}  // namespace
