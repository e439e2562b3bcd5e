// `sphdisc compare` on files (see compare_files.hpp).
#include "sphdisc/observe/compare_files.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fits_file.hpp"
#include "sphdisc/internal/json_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/quicklook.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace sphdisc::observe {
namespace fs = std::filesystem;

FileKind detect_file_kind(const std::string& path) {
  switch (sniff_file_kind(path)) {
    case sphdisc::FileKind::kHdf5:
      return FileKind::kSnapshot;
    case sphdisc::FileKind::kFits: {
      const FitsFile f = FitsFile::try_open(path, FitsFile::Syntax::kExtended);
      if (!f) throw InputError(path + ": starts like FITS but cannot be opened as FITS");
      std::string ctype1;
      return f.read_key("CTYPE1", ctype1) && ctype1.rfind("VX", 0) == 0 ? FileKind::kMap
                                                                         : FileKind::kSpectra;
    }
    case sphdisc::FileKind::kText:
      break;
  }
  return FileKind::kSpectra;  // an ASCII list set
}

namespace {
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
  Json j;
  j["model"] = model;
  j["observed"] = observed;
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
    j["kind"] = "maps";
    j["correlation"] = json_number(c.correlation);
    j["chi2"] = json_number(c.chi2);
    j["chi2_reduced"] = json_number(c.chi2_reduced);
    j["n"] = c.n;
    j["fitted"] = {{"scale", json_number(c.scale)}};
    j["sigma"] = json_number(c.sigma);
    j["sigma_note"] = o.map_sigma > 0 ? "given" : "rms of the normalised observed map (no per-pixel errors)";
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
    j["kind"] = "spectra";
    j["correlation"] = json_number(c.correlation);
    j["chi2"] = json_number(c.chi2);
    j["chi2_reduced"] = json_number(c.chi2_reduced);
    j["n"] = c.n;
    j["fitted"] = {{"scale", json_number(c.scale)},
                   {"shift_kms", json_number(c.shift_kms)},
                   {"gamma_kms", json_number(c.gamma_kms)}};
    j["instrumental_fwhm_kms"] = json_number(o.spectra.instrumental_fwhm_kms);
    j["gamma_fitted"] = o.spectra.fit_gamma;
    j["sigma_note"] = od.sigma_note;
    r.files = {res_fits, res_png, mfits, mpng};
  }
  const std::string json = (fs::path(out_dir) / "compare.json").string();
  j["files"] = r.files;
  r.json = write_json_file(json, j);
  r.files.push_back(json);
  return r;
}

}  // namespace sphdisc::observe
