// Model against observation (compare.hpp, compare_files.hpp, `sphdisc compare`): identical inputs
// give correlation 1 and chi^2 0; a shifted copy gives back the shift; instrumental broadening
// and a snapshot model work; the files written pass fitsverify and astropy.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "common/fits_check.hpp"
#include "common/process.hpp"
#include "observe_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/compare.hpp"
#include "sphdisc/observe/compare_files.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace fs = std::filesystem;
using namespace sphdisc::observe;

namespace {
constexpr double kTwoPi = 6.283185307179586;

using test::Result;
fs::path tmp(const std::string& name) { return test::scratch_path(name); }

std::vector<double> phases(int n) {
  std::vector<double> p;
  for (int k = 0; k < n; ++k) p.push_back((k + 0.25) / n);
  return p;
}

// Analytic trailed spectra: two Gaussian S-waves (a "disc" component of 150 km/s width about the
// primary and a narrow spot), shifted by `shift`, broadened by a Gaussian instrument of FWHM `fwhm`.
TrailedSpectra swaves(const VelocityAxis& ax, const std::vector<double>& ph, double shift,
                      double scale = 1.0, double fwhm = 0.0) {
  TrailedSpectra t(ax, ph, shift);
  const double si = fwhm / 2.354820045;
  struct C { double vx, vy, sigma, flux; };
  const C comps[] = {{0, -100, 150, 1.0}, {-350, 250, 40, 0.4}};
  for (std::size_t k = 0; k < ph.size(); ++k)
    for (const auto& c : comps) {
      const double vr = doppler_radial_velocity(c.vx, c.vy, ph[k], shift);
      const double s = std::sqrt(c.sigma * c.sigma + si * si);
      for (int j = 0; j < ax.n; ++j) {
        const double x = (ax.centre(j) - vr) / s;
        t.at(k, j) += scale * c.flux * std::exp(-0.5 * x * x) / (std::sqrt(kTwoPi) * s);
      }
    }
  return t;
}

double peak(const TrailedSpectra& t) {
  double m = 0;
  for (double f : t.flux) m = std::max(m, f);
  return m;
}

Result shell(const std::string& cmd) { return test::shell(cmd, test::Streams::kMerged); }
void expect_valid_fits(const std::vector<std::string>& files) {
  for (const auto& f : files) {
    if (f.size() >= 5 && f.substr(f.size() - 5) == ".fits") test::expect_valid_fits(f);
  }
}

const VelocityAxis kAxis{-1195.0, 10.0, 240};
}  // namespace

// Identical maps: r = 1 and chi^2 = 0 to rounding; a map resampled on another grid still
// correlates at r > 0.99 (bilinear interpolation of a map smooth on 4-pixel scales).
TEST(CompareMaps, AgainstItselfAndRegridded) {
  MapGrid g{64, 800};
  DopplerMap a(g);
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix) {
      const double r = std::hypot(g.centre(ix), g.centre(iy) + 100);
      a.at(ix, iy) = std::exp(-0.5 * std::pow((r - 450) / 60, 2));
    }
  const auto c = compare_maps(a, a);
  EXPECT_NEAR(c.correlation, 1.0, 1e-12);
  EXPECT_NEAR(c.chi2, 0.0, 1e-20);
  EXPECT_NEAR(c.scale, 1.0, 1e-12);
  MapGrid g2{50, 700};
  DopplerMap b(g2);
  for (int iy = 0; iy < g2.n; ++iy)
    for (int ix = 0; ix < g2.n; ++ix) {
      const double r = std::hypot(g2.centre(ix), g2.centre(iy) + 100);
      b.at(ix, iy) = 3.0 * std::exp(-0.5 * std::pow((r - 450) / 60, 2));
    }
  const auto d = compare_maps(a, b);
  EXPECT_GT(d.correlation, 0.99);
  EXPECT_NEAR(d.scale, 1.0, 0.02);  // the factor 3 is removed by the normalisation
}

// Spectra against themselves: r = 1, chi^2 ~ 0, shift 0, scale 1.
TEST(CompareSpectra, AgainstItself) {
  const auto s = swaves(kAxis, phases(20), 0.0);
  const auto c = compare_spectra(s, s, std::vector<double>(20, 0.01 * peak(s)));
  EXPECT_NEAR(c.correlation, 1.0, 1e-9);
  EXPECT_LT(c.chi2_reduced, 1e-12);
  EXPECT_NEAR(c.shift_kms, 0.0, 1e-3);
  EXPECT_NEAR(c.scale, 1.0, 1e-9);
}

// A copy shifted by +37.3 km/s, scaled by 2.5, with 2% noise (made analytically, not by
// shifting the model): the fit gives the shift within 1 km/s (a tenth of a bin; the statistical
// error of the shift at this S/N is ~0.3 km/s) and the scale within 1%, and chi^2/N ~ 1.
TEST(CompareSpectra, ShiftedCopyRecoversTheSystemicShift) {
  const auto ph = phases(20);
  const auto model = swaves(kAxis, ph, 0.0);
  auto obs = swaves(kAxis, ph, 37.3, 2.5);
  const double noise = 0.02 * peak(obs);
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, noise);
  for (auto& f : obs.flux) f += n(rng);
  const auto c = compare_spectra(model, obs, std::vector<double>(20, noise));
  EXPECT_NEAR(c.shift_kms, 37.3, 1.0);
  EXPECT_NEAR(c.gamma_kms, 37.3, 1.0);
  EXPECT_NEAR(c.scale, 2.5, 0.025);
  EXPECT_NEAR(c.chi2_reduced, 1.0, 0.1);  // 4800 points: 1 +- 0.02 expected
  EXPECT_GT(c.correlation, 0.99);
}

// Observed through an instrument of 120 km/s FWHM: applying it to the model brings chi^2/N from
// far above to ~1 (the model's narrow spot is the component the instrument changes).
TEST(CompareSpectra, InstrumentalBroadeningApplied) {
  const auto ph = phases(16);
  const auto model = swaves(kAxis, ph, 0.0);
  auto obs = swaves(kAxis, ph, 0.0, 1.0, 120.0);
  const double noise = 0.01 * peak(obs);
  std::mt19937 rng(10);
  std::normal_distribution<double> n(0, noise);
  for (auto& f : obs.flux) f += n(rng);
  SpectraCompareOptions o;
  const auto bare = compare_spectra(model, obs, std::vector<double>(16, noise), o);
  o.instrumental_fwhm_kms = 120.0;
  const auto broad = compare_spectra(model, obs, std::vector<double>(16, noise), o);
  EXPECT_GT(bare.chi2_reduced, 5.0);
  EXPECT_NEAR(broad.chi2_reduced, 1.0, 0.15);  // bins of 10 km/s: discretised kernel, < 1% error
  EXPECT_NEAR(broad.shift_kms, 0.0, 1.0);
}

// Model phases differ from the observed ones: linear interpolation in phase between 200 model
// spectra reproduces spectra at 13 other phases to 3% of the peak. The spot's S-wave (430 km/s
// amplitude) moves by up to 2 pi 430 / 200 = 13.5 km/s between model phases; mixing two copies
// of a 40 km/s Gaussian that far apart errs by ~ (13.5/40)^2 / 8 = 1.4% of its peak.
TEST(CompareSpectra, InterpolatesModelPhases) {
  std::vector<double> mp;
  for (int k = 0; k < 200; ++k) mp.push_back(k / 200.0);
  const auto model = swaves(kAxis, mp, 0.0);
  const auto obs = swaves(kAxis, phases(13), 0.0);
  const auto m = model_at_observed(model, obs, 0.0, 0.0);
  double worst = 0;
  for (std::size_t i = 0; i < obs.flux.size(); ++i) worst = std::max(worst, std::abs(m.flux[i] - obs.flux[i]));
  EXPECT_LT(worst, 0.03 * peak(obs));
  const auto c = compare_spectra(model, obs, std::vector<double>(13, 0.01 * peak(obs)));
  EXPECT_GT(c.correlation, 0.995);
  EXPECT_NEAR(c.shift_kms, 0.0, 2.0);
}

// `sphdisc compare` end to end: map against itself, spectra against a shifted copy, a snapshot
// model (a Keplerian ring) against its own line profiles observed at gamma = 40 km/s.
TEST(CompareApp, MapsSpectraAndSnapshot) {
  FitsMetadata meta;
  MapGrid g{48, 800};
  DopplerMap a(g);
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix)
      a.at(ix, iy) = std::exp(-0.5 * std::pow((std::hypot(g.centre(ix), g.centre(iy)) - 400) / 50, 2));
  const std::string map = tmp("map.fits").string();
  write_doppler_map_fits(map, a, meta, "model");
  Result r = shell(std::string(SPHDISC_BINARY) + " compare " + map + " " + map + " --out " +
                   tmp("cmp_maps").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("\"correlation\": 1"), std::string::npos) << r.out;
  const auto pchi = r.out.find("\"chi2\": ");
  ASSERT_NE(pchi, std::string::npos);
  EXPECT_LT(std::stod(r.out.substr(pchi + 8)), 1e-20) << r.out;  // rounding only
  expect_valid_fits({tmp("cmp_maps/residual.fits").string()});
  EXPECT_TRUE(fs::exists(tmp("cmp_maps/residual.png")));
  EXPECT_TRUE(fs::exists(tmp("cmp_maps/compare.json")));

  const auto ph = phases(12);
  const std::string ms = tmp("model_spectra.fits").string(), os = tmp("obs_spectra.fits").string();
  write_trailed_spectra_fits(ms, swaves(kAxis, ph, 0.0), meta);
  write_trailed_spectra_fits(os, swaves(kAxis, ph, -55.0, 0.7), meta);
  const std::string out = tmp("cmp_spectra").string();
  r = shell(std::string(SPHDISC_BINARY) + " compare " + ms + " " + os + " --sigma 1e-5 --out " + out);
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto sa = read_trailed_spectra_fits(ms), so = read_trailed_spectra_fits(os);
  const auto c = compare_spectra(sa, so, std::vector<double>(12, 1e-5));
  EXPECT_NEAR(c.shift_kms, -55.0, 0.5);
  EXPECT_NE(r.out.find("\"shift_kms\": -5"), std::string::npos) << r.out;
  expect_valid_fits({out + "/residual.fits", out + "/model_at_data.fits"});

  // Snapshot model: a Keplerian ring at R = 0.2 d12 seen at i = 60 deg, observed (its own line
  // profiles, H thermal width at 1e4 K) at gamma = 40 km/s: the fit gives gamma within 1 km/s
  // and r > 0.999 (same physics on both sides; the residual is the exposure averaging, 0 here).
  const auto snap = sphdisc::obstest::keplerian_ring(0.5, 0.2, 720, 1e4);
  const std::string h5 = tmp("ring.h5").string();
  sphdisc::obstest::write_snapshot_h5(h5, snap);
  Observer obs;
  obs.inclination_deg = 60;
  obs.gamma_kms = 40;
  const auto lp = line_profiles(make_emitters(snap, EmissionModel{}), obs, ph, kAxis);
  const std::string ring_obs = tmp("ring_obs.fits").string();
  write_trailed_spectra_fits(ring_obs, lp, meta);
  const std::string out2 = tmp("cmp_snapshot").string();
  r = shell(std::string(SPHDISC_BINARY) + " compare " + h5 + " " + ring_obs +
            " --inclination 60 --sigma 1e-6 --out " + out2);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("\"gamma_kms\": 4"), std::string::npos) << r.out;  // 39.x or 40.x
  std::ifstream j(out2 + "/compare.json");
  std::stringstream ss;
  ss << j.rdbuf();
  const std::string js = ss.str();
  const auto pos = js.find("\"gamma_kms\": ");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_NEAR(std::stod(js.substr(pos + 13)), 40.0, 1.0);
  const auto pc = js.find("\"correlation\": ");
  EXPECT_GT(std::stod(js.substr(pc + 15)), 0.999);
  // No inclination for a snapshot model: one clear error, exit code 2.
  r = shell(std::string(SPHDISC_BINARY) + " compare " + h5 + " " + ring_obs + " --out " + tmp("cmp_no_incl").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--inclination"), std::string::npos) << r.out;
}
