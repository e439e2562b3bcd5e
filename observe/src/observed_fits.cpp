// Observed spectra from FITS: the first 2-D image (axis 1 a linear wavelength
// or velocity axis, axis 2 the spectra) with a PHASES table or a linear PHASE
// axis 2.
#include <fitsio.h>

#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include "fits_file.hpp"
#include "observed_raw.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/observed.hpp"

namespace sphdisc::observe {
using detail::RawSpectrum;

namespace {

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Linear WCS axis `n` (1-based) of length len: value of pixel j (0-based).
std::vector<double> linear_axis(const FitsFile& F, int n, long len, const std::string& hdu) {
  const std::string sn = std::to_string(n);
  double crval = 0, cdelt = 0, crpix = 1;
  const auto key = [&F](const std::string& k, double& v) {
    return F.read_key(k.c_str(), v) == FitsFile::Key::kOk;
  };
  if (!key("CRVAL" + sn, crval))
    throw InputError(F.path() + " " + hdu + ": CRVAL" + sn + " missing (expected a linear axis " + sn + ")");
  if (!key("CDELT" + sn, cdelt) && !key("CD" + sn + "_" + sn, cdelt))
    throw InputError(F.path() + " " + hdu + ": CDELT" + sn + " (or CD" + sn + "_" + sn +
                     ") missing (expected a linear axis " + sn + ")");
  key("CRPIX" + sn, crpix);
  if (cdelt == 0) throw InputError(F.path() + " " + hdu + ": CDELT" + sn + " is 0");
  std::vector<double> x(len);
  for (long j = 0; j < len; ++j) x[j] = crval + (j + 1 - crpix) * cdelt;
  return x;
}

}  // namespace

ObservedSpectra read_observed_fits(const std::string& path, const ObservedOptions& o) {
  const FitsFile F = FitsFile::open(path, FitsFile::Syntax::kExtended, "cannot open as FITS");
  auto fail = [&path](const std::string& what, int status) {
    throw InputError(path + ": " + what + " (" + fits_message(status) + ")");
  };
  int st = 0;
  // The first 2D image HDU holds the spectra.
  int image_hdu = 0, unreadable = 0;
  for (const auto& [h, naxis] : F.image_hdus(&unreadable, &st))
    if (naxis == 2) {
      image_hdu = h;
      break;
    }
  if (!image_hdu && unreadable) fail("cannot read HDU " + std::to_string(unreadable), st);
  st = 0;
  if (!image_hdu)
    throw InputError(path + ": no 2D image HDU (expected spectra as an image, axis 1 wavelength "
                     "or velocity, axis 2 phase)");
  long naxes[2] = {0, 0};
  F.move_to(image_hdu);
  fits_get_img_size(F.get(), 2, naxes, &st);
  const std::string hdu = "HDU " + std::to_string(image_hdu);
  std::string ctype1, cunit1, ctype2;
  F.read_key("CTYPE1", ctype1);
  F.read_key("CUNIT1", cunit1);
  F.read_key("CTYPE2", ctype2);
  ctype1 = upper(ctype1);
  const std::string head = ctype1.substr(0, 4);
  bool wavelength_axis;
  double xscale = 1;
  if (head == "WAVE" || head == "AWAV" || head == "LAMB") {
    wavelength_axis = true;
    const std::string u = upper(cunit1);
    if (u.empty() || u == "ANGSTROM" || u == "A") xscale = 1;
    else if (u == "NM") xscale = 10;
    else if (u == "UM") xscale = 1e4;
    else if (u == "M") xscale = 1e10;
    else throw InputError(path + " " + hdu + ": CUNIT1 '" + cunit1 + "' (expected Angstrom, nm, um or m)");
  } else if (head == "VELO" || head == "VRAD" || head == "VOPT") {
    wavelength_axis = false;
    const std::string u = upper(cunit1);
    if (u.empty() || u == "KM/S" || u == "KM S-1") xscale = 1;
    else if (u == "M/S" || u == "M S-1") xscale = 1e-3;
    else throw InputError(path + " " + hdu + ": CUNIT1 '" + cunit1 + "' (expected km/s or m/s)");
  } else {
    throw InputError(path + " " + hdu + ": CTYPE1 '" + ctype1 +
                     "' (expected a linear wavelength axis WAVE/AWAV or velocity axis VELO/VRAD)");
  }
  std::vector<double> x = linear_axis(F, 1, naxes[0], hdu);
  for (auto& v : x) v *= xscale;
  double lambda0 = o.rest_wavelength_A;
  double restwav = 0;
  if (!(lambda0 > 0) &&
      (F.read_key("RESTWAV", restwav) == FitsFile::Key::kOk ||
       F.read_key("RESTWAVE", restwav) == FitsFile::Key::kOk) &&
      restwav > 0)
    lambda0 = restwav < 1e-3 ? restwav * 1e10 : restwav;  // the WCS standard's unit is metres
  if (wavelength_axis && !(lambda0 > 0))
    throw InputError(path + ": no rest wavelength (no RESTWAV keyword in " + hdu +
                     "; give --rest-wavelength in Angstrom)");
  std::vector<double> flux(static_cast<std::size_t>(naxes[0]) * naxes[1]);
  long fpix[2] = {1, 1};
  int anynul = 0;
  double nulval = std::nan("");
  if (fits_read_pix(F.get(), TDOUBLE, fpix, flux.size(), &nulval, flux.data(), &anynul, &st))
    fail(hdu + ": cannot read the image", st);
  // Phases: the PHASES table, else a linear PHASE axis 2.
  std::vector<double> phase, width(naxes[1], 0.0);
  st = 0;
  if (F.move_to_table("PHASES")) {
    long nrows = 0;
    fits_get_num_rows(F.get(), &nrows, &st);
    if (nrows != naxes[1])
      throw InputError(path + " PHASES: " + std::to_string(nrows) + " rows for " +
                       std::to_string(naxes[1]) + " spectra (expected one phase per image row)");
    int col = 0;
    if (fits_get_colnum(F.get(), CASEINSEN, const_cast<char*>("PHASE"), &col, &st))
      fail("PHASES: column PHASE missing", st);
    phase.resize(nrows);
    if (fits_read_col(F.get(), TDOUBLE, col, 1, 1, nrows, &nulval, phase.data(), &anynul, &st))
      fail("PHASES: cannot read column PHASE", st);
    for (const char* wname : {"PHASE_WIDTH", "WIDTH", "EXPWIDTH"}) {
      int wc = 0, s2 = 0;
      if (!fits_get_colnum(F.get(), CASEINSEN, const_cast<char*>(wname), &wc, &s2)) {
        fits_read_col(F.get(), TDOUBLE, wc, 1, 1, nrows, &nulval, width.data(), &anynul, &s2);
        break;
      }
    }
  } else {
    F.move_to(image_hdu);
    if (upper(ctype2).substr(0, 5) != "PHASE")
      throw InputError(path + ": no PHASES binary table and CTYPE2 is '" + ctype2 +
                       "' (expected a PHASES table with column PHASE, or a linear PHASE axis 2)");
    phase = linear_axis(F, 2, naxes[1], hdu);
  }
  std::vector<RawSpectrum> raws(naxes[1]);
  for (long k = 0; k < naxes[1]; ++k) {
    auto& s = raws[k];
    s.name = "row " + std::to_string(k + 1);
    s.where = path + " " + hdu + " row " + std::to_string(k + 1);
    s.x = x;
    s.f.assign(flux.begin() + k * naxes[0], flux.begin() + (k + 1) * naxes[0]);
    for (long j = 0; j < naxes[0]; ++j)
      if (!std::isfinite(s.f[j]))
        throw InputError(s.where + " pixel " + std::to_string(j + 1) +
                         ": flux is NaN or infinite (NaN fluxes are not accepted; remove or "
                         "interpolate the bad pixels)");
    s.phase = phase[k];
    s.width = width[k];
  }
  return detail::normalise_raw_spectra(std::move(raws), wavelength_axis, lambda0, o, path);
}

}  // namespace sphdisc::observe
