// `sphdisc compare` on files (see compare_files.hpp).
#include "sphdisc/observe/compare_files.hpp"

#include <fitsio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;

FileKind detect_file_kind(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": file not found or unreadable");
  char sig[8] = {0};
  in.read(sig, 8);
  if (in.gcount() == 8 && std::string(sig, 8) == std::string("\x89HDF\r\n\x1a\n", 8))
    return FileKind::kSnapshot;
  if (in.gcount() == 8 && std::string(sig, 8) == "SIMPLE  ") {
    fitsfile* f = nullptr;
    int st = 0;
    if (fits_open_file(&f, path.c_str(), READONLY, &st))
      throw InputError(path + ": starts like FITS but cannot be opened as FITS");
    char v[FLEN_VALUE] = {0};
    int s2 = 0;
    fits_read_key(f, TSTRING, "CTYPE1", v, nullptr, &s2);
    int s3 = 0;
    fits_close_file(f, &s3);
    return !s2 && std::string(v).rfind("VX", 0) == 0 ? FileKind::kMap : FileKind::kSpectra;
  }
  return FileKind::kSpectra;  // an ASCII list set
}

namespace {
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
std::string str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
  }
  return o + "\"";
}

// Model spectra of a snapshot at the observed phases, averaged over each exposure.
TrailedSpectra snapshot_spectra(const std::string& path, const TomogramData& obs,
                                const CompareFilesOptions& o) {
  if (!(o.inclination_deg > 0 && o.inclination_deg <= 90))
    throw InputError("compare: a snapshot model needs --inclination in (0, 90] degrees");
  const Snapshot snap = read_snapshot(path);
  const Emitters em = make_emitters(snap, EmissionModel{});
  Observer ob;
  ob.inclination_deg = o.inclination_deg;
  ob.gamma_kms = 0;  // the systemic velocity is fitted as the shift
  // Axis: the observed step, wide enough for every emitter plus the shift searched.
  const double vmax = max_radial_speed_kms(em, ob, 0.0) + o.spectra.gamma_search_kms +
                      std::abs(obs.spectra.gamma_kms);
  const double dv = obs.spectra.velocity.dv_kms;
  const int n = 2 * static_cast<int>(std::ceil(vmax / dv));
  const VelocityAxis axis = VelocityAxis::symmetric(0.5 * n * dv, n);
  const int sub = std::max(1, o.exposure_substeps);
  std::vector<double> phases;
  for (std::size_t k = 0; k < obs.spectra.phases.size(); ++k) {
    const double w = obs.phase_width.empty() ? 0 : obs.phase_width[k];
    for (int s = 0; s < sub; ++s) phases.push_back(obs.spectra.phases[k] + w * ((s + 0.5) / sub - 0.5));
  }
  const TrailedSpectra fine = line_profiles(em, ob, phases, axis, 0.0);
  TrailedSpectra out(axis, obs.spectra.phases, 0.0);
  for (std::size_t k = 0; k < obs.spectra.phases.size(); ++k)
    for (int s = 0; s < sub; ++s)
      for (int j = 0; j < axis.n; ++j) out.at(k, j) += fine.at(k * sub + s, j) / sub;
  return out;
}
}  // namespace

CompareFilesResult compare_files(const std::string& model, const std::string& observed,
                                 const CompareFilesOptions& o, const std::string& out_dir) {
  const FileKind mk = detect_file_kind(model), ok = detect_file_kind(observed);
  if (ok == FileKind::kSnapshot)
    throw InputError(observed + ": OBSERVED must be trailed spectra (FITS or ASCII list) or a "
                     "Doppler map, not a snapshot");
  if (mk == FileKind::kSpectra && ok == FileKind::kMap)
    throw InputError(model + ": model spectra against an observed map: reconstruct the model "
                     "spectra first (sphdisc tomogram), or compare against the observed spectra");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(out_dir + ": cannot create the output directory (" + ec.message() + ")");
  CompareFilesResult r;
  FitsMetadata meta;
  meta.scene = "compare " + fs::path(model).filename().string() + " vs " +
               fs::path(observed).filename().string();
  meta.snapshot = fs::path(model).filename().string();
  const std::string res_fits = (fs::path(out_dir) / "residual.fits").string();
  const std::string res_png = (fs::path(out_dir) / "residual.png").string();
  std::string j = "{\n  \"model\": " + str(model) + ",\n  \"observed\": " + str(observed) + ",\n";
  if (ok == FileKind::kMap) {
    r.kind = "maps";
    const DopplerMap om = read_doppler_map_fits(observed);
    DopplerMap mm;
    if (mk == FileKind::kMap) {
      mm = read_doppler_map_fits(model);
    } else {
      if (!(o.inclination_deg > 0 && o.inclination_deg <= 90))
        throw InputError("compare: a snapshot model needs --inclination in (0, 90] degrees");
      Observer ob;
      ob.inclination_deg = o.inclination_deg;
      mm = model_doppler_map(make_emitters(read_snapshot(model), EmissionModel{}), ob, om.grid);
    }
    r.maps = compare_maps(mm, om, o.map_sigma);
    const auto& c = r.maps;
    write_doppler_map_fits(res_fits, c.residual, meta, "residual",
                           "observed - scale * model, both normalised to unit flux");
    write_map_png(res_png, c.residual, {}, {"Residual map, observed - scale x model", FluxUnit::kLineFraction, true});
    j += "  \"kind\": \"maps\",\n  \"correlation\": " + num(c.correlation) +
         ",\n  \"chi2\": " + num(c.chi2) + ",\n  \"chi2_reduced\": " + num(c.chi2_reduced) +
         ",\n  \"n\": " + std::to_string(c.n) + ",\n  \"fitted\": {\"scale\": " + num(c.scale) +
         "},\n  \"sigma\": " + num(c.sigma) + ",\n  \"sigma_note\": " +
         str(o.map_sigma > 0 ? "given" : "rms of the normalised observed map (no per-pixel errors)") +
         ",\n";
    r.files = {res_fits, res_png};
  } else {
    r.kind = "spectra";
    const TomogramData od = load_tomogram_data(observed, o.observed);
    TrailedSpectra ms;
    if (mk == FileKind::kSpectra) {
      ms = load_tomogram_data(model, o.observed).spectra;
    } else if (mk == FileKind::kMap) {
      const DopplerMap mm = read_doppler_map_fits(model);
      const double dv = od.spectra.velocity.dv_kms;
      const int n = 2 * static_cast<int>(std::ceil((1.5 * mm.grid.v_max_kms + o.spectra.gamma_search_kms) / dv));
      ms = forward_project(mm, VelocityAxis::symmetric(0.5 * n * dv, n), od.spectra.phases, 0.0);
    } else {
      ms = snapshot_spectra(model, od, o);
    }
    r.spectra = compare_spectra(ms, od.spectra, od.sigma, o.spectra);
    const auto& c = r.spectra;
    write_trailed_spectra_fits(res_fits, c.residual, meta);
    write_trailed_png(res_png, c.residual, {"Residual spectra, observed - model", od.observed ? FluxUnit::kContinuum : FluxUnit::kLineFraction, true});
    const std::string mfits = (fs::path(out_dir) / "model_at_data.fits").string();
    const std::string mpng = (fs::path(out_dir) / "model_at_data.png").string();
    write_trailed_spectra_fits(mfits, c.model_at_data, meta);
    write_trailed_png(mpng, c.model_at_data, {"Model spectra at the data's phases", od.observed ? FluxUnit::kContinuum : FluxUnit::kLineFraction});
    j += "  \"kind\": \"spectra\",\n  \"correlation\": " + num(c.correlation) +
         ",\n  \"chi2\": " + num(c.chi2) + ",\n  \"chi2_reduced\": " + num(c.chi2_reduced) +
         ",\n  \"n\": " + std::to_string(c.n) + ",\n  \"fitted\": {\"scale\": " + num(c.scale) +
         ", \"shift_kms\": " + num(c.shift_kms) + ", \"gamma_kms\": " + num(c.gamma_kms) +
         "},\n  \"instrumental_fwhm_kms\": " + num(o.spectra.instrumental_fwhm_kms) +
         ",\n  \"gamma_fitted\": " + (o.spectra.fit_gamma ? "true" : "false") +
         ",\n  \"sigma_note\": " + str(od.sigma_note) + ",\n";
    r.files = {res_fits, res_png, mfits, mpng};
  }
  const std::string json = (fs::path(out_dir) / "compare.json").string();
  j += "  \"files\": [";
  for (std::size_t i = 0; i < r.files.size(); ++i) j += (i ? ", " : "") + str(r.files[i]);
  j += "]\n}\n";
  write_text_atomically(json, j);
  r.files.push_back(json);
  r.json = j;
  return r;
}

}  // namespace sphdisc::observe
