// The FITS products read back (fits_io.hpp has the layouts): trailed spectra
// (also observed files following that layout) and Doppler maps.
#include <fitsio.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "fits_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"

namespace sphdisc::observe {
namespace {

// Reader side: cfitsio failures become InputError "FILE: WHERE: what".
struct FitsReader {
  std::string path;
  FitsFile file;
  fitsfile* f = nullptr;
  int status = 0;
  explicit FitsReader(const std::string& p) : path(p) {
    if (!std::filesystem::exists(p)) throw InputError(p + ": file: does not exist");
    file = FitsFile::open(p);
    f = file.get();
    file.verify_checksums();
  }
  [[noreturn]] void fail(const std::string& where, const std::string& what) {
    throw InputError(path + ": " + where + ": " + what);
  }
  double num(const char* k, const std::string& hdu, bool required, double fallback) {
    double v = fallback;
    const FitsFile::Key got = file.read_key(k, v);
    if (got == FitsFile::Key::kMissing) {
      if (required) fail(hdu + " keyword " + k, "missing");
      return fallback;
    }
    if (got == FitsFile::Key::kBad) fail(hdu + " keyword " + k, "is not a number");
    if (!std::isfinite(v)) fail(hdu + " keyword " + k, "is not finite");
    return v;
  }
  std::string str(const char* k) {
    std::string v;
    file.read_key(k, v);
    return v;
  }
};

std::string upper_trim(std::string s) {
  while (!s.empty() && s.back() == ' ') s.pop_back();
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

TrailedSpectra read_trailed_spectra_fits(const std::string& path, FitsMetadata* meta) {
  FitsReader r(path);
  // The first HDU holding a non-empty image: the 2-D velocity x phase one.
  int unreadable = 0;
  int hdu = 0;
  for (const auto& [h, naxis] : r.file.image_hdus(&unreadable)) {
    if (naxis != 2)
      r.fail("HDU " + std::to_string(h), "image has " + std::to_string(naxis) +
                                              " axes, expected 2 (velocity x phase)");
    hdu = h;
    break;
  }
  if (!hdu && unreadable)
    r.fail("HDU " + std::to_string(unreadable), "cannot be read (truncated or corrupt file?)");
  if (!hdu) r.fail("file", "no 2-D image (velocity x phase) in any HDU");
  r.file.move_to(hdu);
  const std::string where = "HDU " + std::to_string(hdu);
  long naxes[2] = {0, 0};
  fits_get_img_size(r.f, 2, naxes, &r.status);
  if (naxes[0] < 2 || naxes[1] < 1) r.fail(where, "image must have >= 2 velocity bins and >= 1 phase");

  const std::string ct1 = upper_trim(r.str("CTYPE1"));
  if (ct1.rfind("VELO", 0) != 0 && ct1.rfind("VRAD", 0) != 0 && ct1.rfind("VOPT", 0) != 0)
    r.fail(where + " keyword CTYPE1", "is '" + ct1 + "', expected 'VELO' (radial velocity on axis 1)");
  const std::string cu1 = r.str("CUNIT1");
  double to_kms = 1.0;
  if (!cu1.empty()) {
    const std::string u = upper_trim(cu1);
    if (u == "M/S") to_kms = 1e-3;
    else if (u != "KM/S") r.fail(where + " keyword CUNIT1", "is '" + cu1 + "', expected 'km/s' or 'm/s'");
  }
  TrailedSpectra s;
  const double crpix1 = r.num("CRPIX1", where, false, 1.0);
  const double crval1 = r.num("CRVAL1", where, true, 0) * to_kms;
  const double cdelt1 = r.num("CDELT1", where, true, 0) * to_kms;
  if (!(cdelt1 > 0)) r.fail(where + " keyword CDELT1", "must be > 0 (increasing velocity)");
  s.velocity.n = static_cast<int>(naxes[0]);
  s.velocity.dv_kms = cdelt1;
  s.velocity.v_first_kms = crval1 + (1.0 - crpix1) * cdelt1;
  s.gamma_kms = r.num("GAMMA", where, false, 0.0);
  if (meta) {
    meta->gamma_kms = s.gamma_kms;
    meta->inclination_deg = r.num("INCLIN", where, false, meta->inclination_deg);
    meta->q = r.num("MASSRAT", where, false, meta->q);
    meta->k1_kms = r.num("K1", where, false, 0);
    meta->k2_kms = r.num("K2", where, false, 0);
    meta->scene = r.str("SCENE");
    meta->snapshot = r.str("SNAPSHOT");
  }
  const std::size_t nv = naxes[0], np = naxes[1];
  s.flux.resize(nv * np);
  int anynul = 0;
  double nulval = 0;
  fits_read_img(r.f, TDOUBLE, 1, static_cast<LONGLONG>(nv * np), &nulval, s.flux.data(), &anynul,
                &r.status);
  if (r.status) r.fail(where, "image data cannot be read (truncated or corrupt file?)");
  for (double v : s.flux)
    if (!std::isfinite(v)) r.fail(where, "image contains NaN or Inf");
  const std::string ct2 = upper_trim(r.str("CTYPE2"));

  // Phases: the PHASES table when present, else the axis-2 WCS.
  int s2 = 0;
  if (r.file.move_to_table("PHASES")) {
    int col = 0;
    long rows = 0;
    fits_get_colnum(r.f, CASEINSEN, const_cast<char*>("PHASE"), &col, &s2);
    if (s2) r.fail("HDU PHASES", "no column PHASE");
    fits_get_num_rows(r.f, &rows, &s2);
    if (s2 || static_cast<std::size_t>(rows) != np)
      r.fail("HDU PHASES", "has " + std::to_string(rows) + " rows, expected " +
                               std::to_string(np) + " (NAXIS2 of the image)");
    s.phases.resize(np);
    fits_read_col(r.f, TDOUBLE, col, 1, 1, rows, &nulval, s.phases.data(), &anynul, &s2);
    if (s2) r.fail("HDU PHASES", "column PHASE cannot be read (truncated or corrupt file?)");
    for (double p : s.phases)
      if (!std::isfinite(p)) r.fail("HDU PHASES", "column PHASE contains NaN or Inf");
  } else {
    if (ct2 != "PHASE")
      r.fail(where + " keyword CTYPE2", "is '" + ct2 + "', expected 'PHASE' (and no PHASES table)");
    const double crpix2 = r.num("CRPIX2", where, false, 1.0);
    const double crval2 = r.num("CRVAL2", where, true, 0);
    const double cdelt2 = r.num("CDELT2", where, true, 0);
    for (std::size_t k = 0; k < np; ++k) s.phases.push_back(crval2 + (k + 1.0 - crpix2) * cdelt2);
  }
  return s;
}

DopplerMap read_doppler_map_fits(const std::string& path) {
  FitsReader r(path);
  int naxis = 0;
  fits_get_img_dim(r.f, &naxis, &r.status);
  long naxes[2] = {0, 0};
  if (naxis == 2) fits_get_img_size(r.f, 2, naxes, &r.status);
  if (r.status || naxis != 2 || naxes[0] != naxes[1] || naxes[0] < 1)
    r.fail("HDU 1", "expected a square 2-D image (Vx x Vy)");
  const double crval = r.num("CRVAL1", "HDU 1", true, 0), cdelt = r.num("CDELT1", "HDU 1", true, 0);
  const double crpix = r.num("CRPIX1", "HDU 1", false, 1.0);
  MapGrid g{static_cast<int>(naxes[0]), 0};
  const double first = crval + (1.0 - crpix) * cdelt;
  g.v_max_kms = -(first - 0.5 * cdelt);
  DopplerMap m(g);
  int anynul = 0;
  double nulval = 0;
  fits_read_img(r.f, TDOUBLE, 1, static_cast<LONGLONG>(m.image.size()), &nulval, m.image.data(),
                &anynul, &r.status);
  if (r.status) r.fail("HDU 1", "image data cannot be read (truncated or corrupt file?)");
  return m;
}

}  // namespace sphdisc::observe
