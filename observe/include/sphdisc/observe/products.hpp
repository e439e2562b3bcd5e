#pragma once
// Snapshot -> synthetic observations on disk: the one entry point that the
// `observe` and `pipeline` commands call. Configuration comes from options or
// from a scene's [observe] section (docs/observe.md lists every key).
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/overlays.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

// Which products to make; a product nobody asked for is not computed.
struct ObserveProducts {
  bool line_profiles = true;    // line_profiles.fits, line_profiles.csv
  bool trailed_spectra = true;  // trailed_spectra.fits
  bool doppler_map = true;      // doppler_map.fits (model map)
  bool doppler_map_fbp = true;  // doppler_map_fbp.fits (needs trailed spectra, computed if absent)
  bool overlays = true;         // overlays.fits, overlays.csv
  bool png = true;              // a PNG beside each product above
  bool disc = true;             // disc.png (XY and XZ particles), column_density.png
};
// Names used in TOML and on the command line.
inline const std::vector<std::string> kProductNames = {
    "line_profiles", "trailed_spectra", "doppler_map", "doppler_map_fbp", "overlays", "png", "disc"};
// The products named (each one of kProductNames; repeats allowed), the others
// off. An unknown name throws InputError "'NAME' is not one of ...", for the
// caller to prefix with the key or option.
ObserveProducts parse_products(const std::vector<std::string>& names);

struct ObserveConfig {
  Observer observer;                  // inclination (deg), gamma (km/s)
  std::vector<double> phases = {0.5, 0.25, 0.75};  // line profiles: the paper's three
  int n_phases = 50;                  // trailed spectra at phases k / n_phases, k < n_phases
  double velocity_max_kms = 0;        // axis [-v, v]; 0: 99.5% of the emitters' reach
  int velocity_bins = 256;
  int map_pixels = 0;                 // 0: velocity_bins
  double map_velocity_max_kms = 0;    // 0: the velocity axis' v_max
  EmissionModel emission;
  std::string emitter = "H";          // for headers
  FbpWindow fbp_window = FbpWindow::Hann;
  double fbp_cutoff = 1.0;            // fraction of Nyquist
  // Overlay stream's speed at L1, km/s; < 0: the snapshot's
  // /Parameters "injection.velocity_kms" when present (the simulated stream), else 0.
  double stream_v_start_kms = -1.0;
  ObserveProducts products;
  std::string scene;                  // recorded in headers; default: the snapshot's
                                      // /Parameters "scene_file", else its file name
};

// Reads the [observe] section of a parsed scene (absent section: defaults).
// `file` names the scene in errors: "FILE: [observe] KEY: what was expected".
// Unknown keys are errors.
ObserveConfig observe_config_from_toml(const toml::table& scene, const std::string& file);

// Checks ranges (inclination in (0, 90], bins >= 2, ...); throws InputError
// naming `where` (a file or "option") and the key.
void validate(const ObserveConfig& cfg, const std::string& where);

struct ObserveResult {
  std::vector<std::string> files;  // paths written, in order
  double k1_kms = 0, k2_kms = 0;
  double velocity_max_kms = 0;     // the axis actually used
};

// Makes the configured products from a snapshot in out_dir (created if
// needed). Every file is written atomically.
ObserveResult run_products(const Snapshot& snap, const ObserveConfig& cfg,
                           const std::string& out_dir);

// Evenly spaced phases k / n, k = 0 .. n-1.
std::vector<double> orbit_phases(int n);

}  // namespace sphdisc::observe
