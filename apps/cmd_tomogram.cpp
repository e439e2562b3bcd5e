// sphdisc tomogram TRAILED.fits --method fbp --out MAP.fits: a Doppler map from
// trailed spectra in the docs/conventions.md FITS layout (ours or observed).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "output_options.hpp"
#include "mem_options.hpp"  // MEM and observed (ASCII / wavelength) input
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace {
namespace ob = sphdisc::observe;

struct Options {
  std::string input, out, method = "fbp", window = "hann";
  double cutoff = 1.0, v_max = 0;
  int pixels = 0;
  bool overwrite = false;
  sphdisc::app::ObservedCli observed;
};

int run(const Options& o) {
  // Before any reconstruction: can we write there, and is it ours to write.
  auto claim = sphdisc::OutputClaim::file(o.out, {"tomogram", o.input, sphdisc::new_or_overwrite(o.overwrite)});
  if (sphdisc::app::wants_observed_path(o.input, o.method, o.observed)) {
    const int rc = sphdisc::app::run_observed_tomogram_cli(o.input, o.out, o.method, o.pixels, o.v_max,
                                                           o.window, o.cutoff, o.observed);
    claim.finish();
    return rc;
  }
  if (o.method != "fbp")
    throw sphdisc::InputError("--method: '" + o.method + "' is not available here (expected fbp)");
  const ob::FbpWindow window = ob::parse_fbp_window(o.window);
  if (!(o.cutoff > 0 && o.cutoff <= 1)) throw sphdisc::InputError("--cutoff: expected (0, 1]");
  if (o.pixels < 0 || (o.pixels > 0 && o.pixels < 8)) throw sphdisc::InputError("--pixels: expected >= 8");
  if (o.v_max < 0) throw sphdisc::InputError("--v-max: expected > 0");
  ob::FitsMetadata meta;
  const ob::TrailedSpectra s = ob::read_trailed_spectra_fits(o.input, &meta);
  // Default grid: pixel = velocity bin, covering the axis' largest |v - gamma|.
  const double span = std::max(std::abs(s.velocity.lower_edge(0) - s.gamma_kms),
                               std::abs(s.velocity.lower_edge(s.velocity.n) - s.gamma_kms));
  const ob::MapGrid grid{o.pixels ? o.pixels : s.velocity.n, o.v_max > 0 ? o.v_max : span};
  const ob::DopplerMap map = ob::filtered_back_projection(s, grid, window, o.cutoff);
  if (meta.snapshot.empty()) meta.snapshot = std::filesystem::path(o.input).filename().string();
  if (meta.scene.empty()) meta.scene = meta.snapshot;
  ob::write_doppler_map_fits(o.out, map, meta, "fbp",
                             "Filtered back-projection of " +
                                 std::filesystem::path(o.input).filename().string() + ", window " +
                                 ob::to_string(window));
  claim.finish();
  std::printf("wrote %s (%d x %d pixels, +-%.1f km/s, %zu spectra)\n", o.out.c_str(), grid.n,
              grid.n, grid.v_max_kms, s.phases.size());
  return 0;
}

const sphdisc::app::Register reg{
    {"tomogram", "Doppler tomogram from trailed spectra (FITS or ASCII list) by FBP or maximum entropy",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("trailed", o->input, "trailed spectra FITS (velocity x phase, PHASES table)")
           ->required();
       sub.add_option("--out", o->out, "output map FITS")->required();
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       sub.add_option("--method", o->method, "reconstruction method: fbp or mem");
       sphdisc::app::add_observed_options(sub, o->observed);
       sub.add_option("--window", o->window, "FBP window: ram-lak shepp-logan cosine hamming hann");
       sub.add_option("--cutoff", o->cutoff, "FBP cut-off, fraction of Nyquist");
       sub.add_option("--pixels", o->pixels, "map pixels per side (default: velocity bins)");
       sub.add_option("--v-max", o->v_max, "map half-width, km/s (default: the velocity axis)");
       return [o] { return run(*o); };
     }}};
}  // namespace
