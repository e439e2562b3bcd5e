// Observed trailed spectra in (observed.hpp): the ASCII list form and FITS on a wavelength or
// velocity axis, continuum normalisation, phase binning, and one clear InputError per defect.
// The synthetic sets have an exactly quadratic continuum, so a 2nd-order fit recovers it to
// rounding and the normalised line is known analytically.
#include <fitsio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/scratch.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/observed.hpp"
#include "sphdisc/observe/observed_tomogram.hpp"

namespace fs = std::filesystem;
using namespace sphdisc::observe;

namespace {
constexpr double kLambda0 = 6562.8;
constexpr double kTwoPi = 6.283185307179586;

fs::path tmp(const std::string& name) { return test::scratch_path(name); }

double continuum(double lambda) {
  const double x = lambda - kLambda0;
  return 100.0 + 0.05 * x - 2e-4 * x * x;
}
// Line: a Gaussian S-wave of 300 km/s semi-amplitude, 80 km/s wide, peak 2 x continuum.
double line_velocity(double phase) { return 300.0 * std::sin(kTwoPi * phase); }
double flux(double lambda, double phase) {
  const double v = doppler_velocity_kms(lambda, kLambda0) - line_velocity(phase);
  return continuum(lambda) * (1.0 + 2.0 * std::exp(-0.5 * v * v / (80.0 * 80.0)));
}

std::vector<double> wavelengths() {
  std::vector<double> w;
  for (double l = 6480.0; l <= 6650.0; l += 0.15) w.push_back(l);
  return w;
}

const std::vector<double> kPhases = {0.05, 0.21, 0.38, 0.55, 0.71, 0.88};

// Writes an ASCII set; `edit` may change one line of the list or of a spectrum.
fs::path write_ascii_set(const std::string& dir, double noise = 0.0) {
  const fs::path d = tmp(dir);
  fs::create_directories(d);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::ofstream list(d / "set.lst");
  list << "# name phase width\n";
  for (std::size_t k = 0; k < kPhases.size(); ++k) {
    const std::string name = "spec" + std::to_string(k);
    std::ofstream s(d / name);
    for (double l : wavelengths()) s << l << " " << flux(l, kPhases[k]) + noise * n(rng) << "\n";
    list << name << " " << kPhases[k] << " 0.02\n";
  }
  return d / "set.lst";
}

// A FITS image on a linear wavelength axis with RESTWAV (metres, as the WCS standard has it);
// phases in a PHASES table when `table`, else on a linear PHASE axis.
void write_fits(const fs::path& path, bool table, bool restwav, double nan_at = -1) {
  fs::remove(path);
  fitsfile* f = nullptr;
  int st = 0;
  fits_create_file(&f, path.c_str(), &st);
  const auto w = wavelengths();
  const std::vector<double> phases = table ? kPhases : std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8};
  long naxes[2] = {static_cast<long>(w.size()), static_cast<long>(phases.size())};
  fits_create_img(f, DOUBLE_IMG, 2, naxes, &st);
  char ct1[] = "AWAV", cu1[] = "Angstrom", ct2[] = "PHASE";
  double crval = w[0], cdelt = 0.15, crpix = 1, rest = kLambda0 * 1e-10, p0 = 0, dp = 0.2;
  fits_update_key(f, TSTRING, "CTYPE1", ct1, nullptr, &st);
  fits_update_key(f, TSTRING, "CUNIT1", cu1, nullptr, &st);
  fits_update_key(f, TDOUBLE, "CRVAL1", &crval, nullptr, &st);
  fits_update_key(f, TDOUBLE, "CDELT1", &cdelt, nullptr, &st);
  fits_update_key(f, TDOUBLE, "CRPIX1", &crpix, nullptr, &st);
  if (restwav) fits_update_key(f, TDOUBLE, "RESTWAV", &rest, nullptr, &st);
  if (!table) {
    fits_update_key(f, TSTRING, "CTYPE2", ct2, nullptr, &st);
    fits_update_key(f, TDOUBLE, "CRVAL2", &p0, nullptr, &st);
    fits_update_key(f, TDOUBLE, "CDELT2", &dp, nullptr, &st);
    fits_update_key(f, TDOUBLE, "CRPIX2", &crpix, nullptr, &st);
  }
  std::vector<double> img;
  for (double p : phases)
    for (double l : w) img.push_back(flux(l, p));
  if (nan_at >= 0) img[static_cast<std::size_t>(nan_at)] = std::nan("");
  fits_write_img(f, TDOUBLE, 1, img.size(), img.data(), &st);
  if (table) {
    char name[] = "PHASE", form[] = "D", width[] = "PHASE_WIDTH";
    char* ttype[] = {name, width};
    char* tform[] = {form, form};
    fits_create_tbl(f, BINARY_TBL, phases.size(), 2, ttype, tform, nullptr, "PHASES", &st);
    std::vector<double> wd(phases.size(), 0.02);
    fits_write_col(f, TDOUBLE, 1, 1, 1, phases.size(), const_cast<double*>(phases.data()), &st);
    fits_write_col(f, TDOUBLE, 2, 1, 1, phases.size(), wd.data(), &st);
  }
  fits_close_file(f, &st);
  ASSERT_EQ(st, 0);
}

ObservedOptions options() {
  ObservedOptions o;
  o.rest_wavelength_A = kLambda0;
  o.v_max_kms = 1200;
  return o;
}

// Expects one InputError whose message contains each of `parts`.
template <class F>
void expect_input_error(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const sphdisc::InputError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Doppler, RelativisticFormulaRoundTrips) {
  EXPECT_DOUBLE_EQ(doppler_velocity_kms(kLambda0, kLambda0), 0.0);
  for (double v : {-3000.0, -100.0, 50.0, 2500.0})
    EXPECT_NEAR(doppler_velocity_kms(doppler_wavelength(v, kLambda0), kLambda0), v, 1e-9);
  // First order: c dlambda / lambda0 (to 0.2% at 1000 km/s).
  EXPECT_NEAR(doppler_velocity_kms(kLambda0 + 1.0, kLambda0), kSpeedOfLightKms / kLambda0, 0.05);
}

// Rebinning integrates the piecewise-linear interpolant: integrals over any bins are exact for
// piecewise-linear data, so a linear ramp keeps its bin means exactly (to rounding).
TEST(Rebin, PreservesIntegralsOfLinearData) {
  std::vector<double> x, y;
  for (int i = 0; i <= 100; ++i) x.push_back(0.37 * i), y.push_back(2.0 + 0.5 * x.back());
  const std::vector<double> edges = {1.0, 2.5, 3.1, 10.0, 30.0};
  const auto r = rebin_linear(x, y, edges);
  for (std::size_t j = 0; j + 1 < edges.size(); ++j)
    EXPECT_NEAR(r[j], 2.0 + 0.25 * (edges[j] + edges[j + 1]), 1e-12);
  EXPECT_TRUE(std::isnan(rebin_linear(x, y, {-1.0, 1.0})[0]));
}

// The ASCII set: the continuum divided out leaves the Gaussian, peak 2 at the S-wave velocity.
// Tolerances: the peak within half a bin (6.9 km/s); its height within 1% (rebinning onto
// 6.9 km/s bins smooths an 80 km/s Gaussian by (dv/sigma)^2/24 ~ 3e-4).
TEST(ObservedAscii, NormalisesAndPutsTheLineOnTheVelocityGrid) {
  const auto s = read_observed(write_ascii_set("clean").string(), options());
  ASSERT_EQ(s.n_phases(), kPhases.size());
  EXPECT_NEAR(s.dv_kms(), kSpeedOfLightKms * 0.15 / kLambda0, 0.05);
  EXPECT_NEAR(s.velocity_kms[s.n_velocities() / 2], 0.0, 1e-9);
  EXPECT_LE(s.velocity_kms.back(), 1200 + s.dv_kms());
  for (std::size_t k = 0; k < s.n_phases(); ++k) {
    EXPECT_DOUBLE_EQ(s.phase[k], kPhases[k]);
    EXPECT_DOUBLE_EQ(s.phase_width[k], 0.02);
    std::size_t jm = 0;
    for (std::size_t j = 0; j < s.n_velocities(); ++j)
      if (s.at(k, j) > s.at(k, jm)) jm = j;
    EXPECT_NEAR(s.velocity_kms[jm], line_velocity(kPhases[k]), 0.5 * s.dv_kms() + 1e-9);
    EXPECT_NEAR(s.at(k, jm), 2.0, 0.02);
    // Far wing: the continuum divided out. 1e-4: the continuum is quadratic in wavelength and
    // the fit quadratic in velocity, which differ by a cubic term of ~1e-5 over the bands.
    EXPECT_NEAR(s.at(k, 0), 0.0, 1e-4);
    EXPECT_LT(s.sigma[k], 1e-4);  // noise-free, to that same mismatch
  }
}

// With white noise of 1 count on a continuum of ~100, the normalised noise is ~0.01 per native
// pixel; the estimate from the continuum bands is within 15% (about 500 band pixels: the
// standard error of an rms is 1/sqrt(2 n) ~ 3%, the continuum's 2% slope across the bands adds).
TEST(ObservedAscii, EstimatesTheNoiseFromTheContinuum) {
  const auto s = read_observed(write_ascii_set("noisy", 1.0).string(), options());
  for (std::size_t k = 0; k < s.n_phases(); ++k) EXPECT_NEAR(s.sigma[k], 0.01, 0.0015);
}

// The same spectra as FITS (wavelength axis, RESTWAV in metres, PHASES table with widths) give
// the same normalised spectra as the ASCII set, to rounding of the ASCII text (6 digits).
TEST(ObservedFits, WavelengthAxisMatchesTheAsciiSet) {
  const fs::path f = tmp("set.fits");
  write_fits(f, true, true);
  ObservedOptions o = options();
  o.rest_wavelength_A = 0;  // from RESTWAV
  const auto a = read_observed(f.string(), o);
  const auto b = read_observed(write_ascii_set("clean2").string(), options());
  ASSERT_EQ(a.flux.size(), b.flux.size());
  EXPECT_NEAR(a.rest_wavelength_A, kLambda0, 1e-6);
  for (std::size_t i = 0; i < a.flux.size(); ++i) EXPECT_NEAR(a.flux[i], b.flux[i], 1e-4);
  EXPECT_DOUBLE_EQ(a.phase_width[2], 0.02);
}

TEST(ObservedFits, LinearPhaseAxis) {
  const fs::path f = tmp("axis.fits");
  write_fits(f, false, true);
  const auto s = read_observed(f.string(), options());
  ASSERT_EQ(s.n_phases(), 5u);
  EXPECT_NEAR(s.phase[3], 0.6, 1e-12);
}

// Three bins of phase: each holds two of the six spectra, and its spectrum is their mean.
TEST(Observed, PhaseBinning) {
  const auto s = read_observed(write_ascii_set("bins").string(), options());
  const auto b = bin_phases(s, 3);
  ASSERT_EQ(b.n_phases(), 3u);
  EXPECT_NEAR(b.phase[0], 1.0 / 6, 1e-12);
  EXPECT_NEAR(b.phase_width[1], 1.0 / 3, 1e-12);
  const std::size_t j = s.n_velocities() / 2 + 20;
  EXPECT_NEAR(b.at(1, j), 0.5 * (s.at(2, j) + s.at(3, j)), 1e-12);  // 0.38 and 0.55
}

// Phases of U Gem's list wrap from 0.95 to 0.007: a wrap into the next cycle is not "unsorted".
TEST(Observed, PhaseWrapIsAcceptedAndDisorderIsNot) {
  const std::vector<std::string> w = {"a", "b", "c", "d"};
  EXPECT_NO_THROW(check_phase_sequence({0.7, 0.95, 0.007, 0.3}, w));
  EXPECT_NO_THROW(check_phase_sequence({1.7, 1.95, 2.007, 2.3}, w));
  EXPECT_THROW(check_phase_sequence({0.1, 0.3, 0.2, 0.4}, w), sphdisc::InputError);
  EXPECT_THROW(check_phase_sequence({0.1, 0.3, 0.3, 0.4}, w), sphdisc::InputError);
  EXPECT_THROW(check_phase_sequence({0.1, 0.6, 0.9, 1.1}, w), sphdisc::InputError);  // 1.1 = 0.1
}

// The bad-input table: each defect is one InputError naming where and what was expected.
TEST(ObservedBadInput, MissingListedFile) {
  const fs::path l = write_ascii_set("missing");
  std::ofstream(l, std::ios::app) << "spec_absent 0.95 0.02\n";
  expect_input_error([&] { read_observed(l.string(), options()); },
                     {"set.lst:8", "spec_absent", "not found"});
}

TEST(ObservedBadInput, WavelengthRangeMissesTheLine) {
  ObservedOptions o = options();
  o.rest_wavelength_A = 4861.3;  // H-beta for H-alpha spectra
  expect_input_error([&] { read_observed(write_ascii_set("range").string(), o); },
                     {"set.lst:2", "do not cover the line", "4861.3"});
}

TEST(ObservedBadInput, DuplicatedPhase) {
  const fs::path l = write_ascii_set("dup");
  std::ofstream(l, std::ios::app) << "spec0 0.05 0.02\n";
  expect_input_error([&] { read_observed(l.string(), options()); },
                     {"set.lst:8", "duplicated phase", "set.lst:2"});
}

TEST(ObservedBadInput, UnsortedPhases) {
  const fs::path d = tmp("unsorted");
  write_ascii_set("unsorted");
  std::ofstream(d / "set.lst") << "spec0 0.05\nspec2 0.38\nspec1 0.21\n";
  expect_input_error([&] { read_observed((d / "set.lst").string(), options()); },
                     {"set.lst:3", "unsorted phases", "0.21"});
}

TEST(ObservedBadInput, NanFluxAscii) {
  const fs::path l = write_ascii_set("nan");
  std::ofstream(l.parent_path() / "spec3", std::ios::app) << "6650.5 nan\n";
  expect_input_error([&] { read_observed(l.string(), options()); }, {"spec3:", "NaN"});
}

TEST(ObservedBadInput, NanFluxFits) {
  const fs::path f = tmp("nan.fits");
  write_fits(f, true, true, 1200.0 * 2 + 17);  // row 3, pixel 18
  expect_input_error([&] { read_observed(f.string(), options()); }, {"nan.fits", "row 3", "NaN"});
}

TEST(ObservedBadInput, NoRestWavelength) {
  ObservedOptions o = options();
  o.rest_wavelength_A = 0;
  expect_input_error([&] { read_observed(write_ascii_set("norest").string(), o); },
                     {"set.lst", "no rest wavelength", "--rest-wavelength"});
  const fs::path f = tmp("norest.fits");
  write_fits(f, true, false);
  expect_input_error([&] { read_observed(f.string(), o); }, {"norest.fits", "no rest wavelength", "RESTWAV"});
}

TEST(ObservedBadInput, MalformedLines) {
  const fs::path l = write_ascii_set("malformed");
  std::ofstream(l, std::ios::app) << "spec5\n";
  expect_input_error([&] { read_observed(l.string(), options()); },
                     {"set.lst:8", "expected 'spectrum-file phase"});
  const fs::path l2 = write_ascii_set("malformed2");
  std::ofstream(l2.parent_path() / "spec1", std::ios::app) << "6651.0 12,5\n";
  expect_input_error([&] { read_observed(l2.string(), options()); }, {"spec1:", "expected two numbers"});
  expect_input_error([&] { read_observed(tmp("absent.lst").string(), options()); }, {"absent.lst", "not found"});
}

// A velocity-axis FITS of observed (not line-only) spectra: with continuum division asked for it
// goes through the observed path, so the continuum of 5 is divided out (wings 0, peak 2 / 5 + ...).
TEST(ObservedFits, VelocityAxisWithContinuumIsNormalisedOnRequest) {
  VelocityAxis ax{-2000.0, 10.0, 401};
  TrailedSpectra t(ax, {0.1, 0.4, 0.7}, 0.0);
  for (std::size_t k = 0; k < 3; ++k)
    for (int j = 0; j < ax.n; ++j) {
      const double v = ax.centre(j) - line_velocity(t.phases[k]);
      t.at(k, j) = 5.0 * (1.0 + 2.0 * std::exp(-0.5 * v * v / (80.0 * 80.0)));
    }
  const fs::path f = tmp("velocity_continuum.fits");
  write_trailed_spectra_fits(f.string(), t, FitsMetadata{});
  ObservedTomogramOptions o;
  o.observed.v_max_kms = 700;
  const auto raw = load_tomogram_data(f.string(), o);
  EXPECT_FALSE(raw.observed);
  EXPECT_NEAR(raw.spectra.flux[0], 5.0, 1e-9);  // unchanged: line-only reading
  o.observed.continuum = ContinuumMode::kDivide;
  const auto d = load_tomogram_data(f.string(), o);
  EXPECT_TRUE(d.observed);
  const auto& s = d.spectra;
  double peak = 0;
  for (int j = 0; j < s.velocity.n; ++j) peak = std::max(peak, s.at(1, j));
  EXPECT_NEAR(peak, 2.0, 0.02);
  EXPECT_NEAR(s.at(1, 0), 0.0, 1e-6);  // the continuum (exactly flat here) divided out
}
