// sphdisc fit: synthetic trailed spectra made from a known model plus Gaussian noise are fitted
// back. The fitted values must lie within their stated errors as often as Gaussian statistics
// say (coverage over many noise draws), the curvature errors must agree with the bootstrap and
// must not depend on the assumed sigma once scaled by chi^2/dof, and bad input is refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "observe_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fit.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/roche.hpp"

namespace {
namespace ob = sphdisc::observe;
namespace fs = std::filesystem;
using Params = std::array<double, ob::kFitParameterCount>;

// The known model: a small constructed disc (Keplerian ring 0.15-0.3 a about the primary,
// 665-940 km/s) seen at 16 phases on 20 km/s bins, with these parameters.
Params truth() {
  Params p{};
  p[ob::kFitGamma] = 35;
  p[ob::kFitPhaseZero] = 0.03;
  p[ob::kFitScale] = 2.0;
  p[ob::kFitInclination] = 65;
  p[ob::kFitDensityExponent] = 1.0;
  p[ob::kFitTemperatureExponent] = 0;
  p[ob::kFitFwhm] = 80;
  return p;
}

struct Synthetic {
  ob::FitProblem pr;
  ob::FitOptions o;
  std::vector<double> clean;  // noiseless data
  double sigma = 0;
};

Synthetic synthetic(int particles = 150, int phases = 16) {
  Synthetic s;
  s.pr.snapshots = {sphdisc::obstest::constructed_disc(1.0, particles, 2e4, 7, 0.15, 0.3)};
  std::vector<double> ph;
  for (int k = 0; k < phases; ++k) ph.push_back((k + 0.3) / phases);
  s.pr.observed = ob::TrailedSpectra(ob::VelocityAxis::symmetric(1400, 140), ph, 0);
  s.pr.sigma.assign(phases, 1.0);
  s.o.start = truth();
  s.clean = ob::predict_fit_spectra(s.pr, s.o, truth()).flux;
  double peak = 0;
  for (double v : s.clean) peak = std::max(peak, v);
  s.sigma = 0.05 * peak;  // S/N 20 at the line peaks
  s.pr.sigma.assign(phases, s.sigma);
  // Starts away from the truth (gamma is found by the scan over its bounds).
  s.o.start[ob::kFitGamma] = 0;
  s.o.start[ob::kFitPhaseZero] = 0;
  s.o.start[ob::kFitInclination] = 60;
  s.o.start[ob::kFitDensityExponent] = 0.5;
  s.o.start[ob::kFitFwhm] = 50;
  s.o.start[ob::kFitScale] = 1;
  s.o.sigma_estimated = false;
  return s;
}

void add_noise(Synthetic& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, s.sigma);
  s.pr.observed.flux = s.clean;
  for (auto& v : s.pr.observed.flux) v += g(rng);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const sphdisc::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Fit, PredictionAveragesSnapshotsAndScales) {
  Synthetic s = synthetic();
  ob::FitProblem two = s.pr, other = s.pr;
  other.snapshots = {sphdisc::obstest::constructed_disc(1.0, 150, 2e4, 11, 0.1, 0.25)};
  two.snapshots.push_back(other.snapshots.front());
  const auto a = ob::predict_fit_spectra(s.pr, s.o, truth());
  const auto b = ob::predict_fit_spectra(other, s.o, truth());
  const auto ab = ob::predict_fit_spectra(two, s.o, truth());
  for (std::size_t i = 0; i < a.flux.size(); i += 7)
    ASSERT_NEAR(ab.flux[i], 0.5 * (a.flux[i] + b.flux[i]), 1e-12 * (1 + std::abs(a.flux[i])));
  // Each snapshot's profiles are fractions of its line flux per km/s: the spectra integrate to
  // the scale (2) wherever the whole line lies on the axis.
  double area = 0;
  for (int j = 0; j < a.velocity.n; ++j) area += a.at(0, j) * a.velocity.dv_kms;
  EXPECT_NEAR(area, 2.0, 1e-6);
}

TEST(Fit, RecoversKnownParametersWithinErrorsAndBootstrapAgrees) {
  Synthetic s = synthetic();
  add_noise(s, 42);
  s.o.free = ob::parse_free_parameters(
      "gamma=-200:200,phase0=-0.1:0.1,scale,inclination=40:85,density_exponent=-2:3,fwhm=0:200");
  s.o.bootstrap = 20;
  const auto r = ob::fit_spectra(s.pr, s.o);
  const Params t = truth();
  for (const auto& f : s.o.free) {
    const int k = f.id;
    SCOPED_TRACE(ob::fit_parameter_names()[k]);
    ASSERT_TRUE(std::isfinite(r.error[k]) && r.error[k] > 0);
    // A 3-sigma window: six parameters, so a miss by chance has probability 1.6%.
    EXPECT_LT(std::abs(r.value[k] - t[k]), 3 * r.error[k]) << r.value[k] << " +- " << r.error[k];
    // The bootstrap over 16 spectra estimates the same spread: with 20 resamplings its own
    // relative error is ~1/sqrt(2 x 19) = 16%, and resampling few spectra adds some more.
    const double ratio = r.bootstrap_error[k] / r.error[k];
    std::printf("%-17s %10.5g +- %-9.3g (bootstrap %.3g), truth %g\n",
                ob::fit_parameter_names()[k].c_str(), r.value[k], r.error[k], r.bootstrap_error[k], t[k]);
    EXPECT_GT(ratio, 0.5);
    EXPECT_LT(ratio, 2.0);
  }
  // Known sigma: chi^2/dof = 1 within 4 standard deviations sqrt(2/dof), both sides.
  const double cd = r.chi2 / r.dof;
  EXPECT_NEAR(cd, 1.0, 4 * std::sqrt(2.0 / r.dof));
  EXPECT_EQ(r.dof, r.n - 6);
}

// The coverage of the stated 1-sigma errors over 50 noise draws: the fraction within 1 sigma is
// 0.683 with a binomial spread sqrt(0.683 x 0.317 / 50) = 0.066 (3 spreads allowed, both sides:
// errors a factor 2 too small give 0.38, too large 0.95), and the mean squared pull is 1 with a
// spread sqrt(2/50) = 0.2 (3 spreads allowed).
TEST(Fit, StatedErrorsCoverTheTruthAsOftenAsGaussianStatisticsSay) {
  Synthetic s = synthetic(120, 12);
  s.o.free = ob::parse_free_parameters("gamma=-200:200,phase0=-0.1:0.1,scale,inclination=40:85");
  s.o.start[ob::kFitFwhm] = truth()[ob::kFitFwhm];
  s.o.start[ob::kFitDensityExponent] = truth()[ob::kFitDensityExponent];
  const int draws = 50;
  const Params t = truth();
  Params inside{}, pull2{};
  for (int d = 0; d < draws; ++d) {
    add_noise(s, 1000 + d);
    const auto r = ob::fit_spectra(s.pr, s.o);
    for (const auto& f : s.o.free) {
      const double z = (r.value[f.id] - t[f.id]) / r.error[f.id];
      inside[f.id] += std::abs(z) <= 1;
      pull2[f.id] += z * z;
    }
  }
  for (const auto& f : s.o.free) {
    SCOPED_TRACE(ob::fit_parameter_names()[f.id]);
    const double frac = inside[f.id] / draws, spread = std::sqrt(0.6827 * 0.3173 / draws);
    std::printf("%-12s within 1 sigma in %2.0f of %d draws; mean squared pull %.2f\n",
                ob::fit_parameter_names()[f.id].c_str(), inside[f.id], draws, pull2[f.id] / draws);
    EXPECT_NEAR(frac, 0.6827, 3 * spread);
    EXPECT_NEAR(pull2[f.id] / draws, 1.0, 3 * std::sqrt(2.0 / draws));
  }
}

// With sigma estimated, the errors are scaled by chi^2/dof: an assumed sigma twice the true one
// gives the same errors (to sqrt(chi^2/dof) = 1 +- 1.5% for ~2200 dof) and the same fit.
TEST(Fit, EstimatedSigmaIsRescaledByChi2PerDof) {
  Synthetic s = synthetic();
  add_noise(s, 7);
  s.o.free = ob::parse_free_parameters("gamma=-200:200,scale,inclination=40:85");
  for (int k : {ob::kFitPhaseZero, ob::kFitDensityExponent, ob::kFitFwhm}) s.o.start[k] = truth()[k];
  const auto known = ob::fit_spectra(s.pr, s.o);
  Synthetic w = s;
  w.pr.sigma.assign(w.pr.sigma.size(), 2 * s.sigma);
  w.o.sigma_estimated = true;
  const auto est = ob::fit_spectra(w.pr, w.o);
  for (const auto& f : s.o.free) {
    SCOPED_TRACE(ob::fit_parameter_names()[f.id]);
    EXPECT_NEAR(est.error[f.id] / known.error[f.id], 1.0, 0.05);
    EXPECT_NEAR(est.value[f.id], known.value[f.id], 0.05 * known.error[f.id]);
  }
  EXPECT_NEAR(4 * est.chi2, known.chi2, 1e-3 * known.chi2);
}

TEST(Fit, RefusesBadInputWithOneClearLine) {
  EXPECT_NE(message_of([] { ob::parse_free_parameters("gamma=0:100,foo=1:2"); }).find("unknown parameter 'foo'"),
            std::string::npos);
  EXPECT_NE(message_of([] { ob::parse_free_parameters("gamma=100:0"); }).find("LO < HI"), std::string::npos);
  EXPECT_NE(message_of([] { ob::parse_free_parameters("gamma=0:x"); }).find("not a number"), std::string::npos);
  EXPECT_NE(message_of([] { ob::parse_free_parameters("gamma,gamma=0:1"); }).find("twice"), std::string::npos);
  Synthetic s = synthetic();
  add_noise(s, 3);
  s.o.free = ob::parse_free_parameters("inclination=70:85");
  const std::string m = message_of([&] { ob::fit_spectra(s.pr, s.o); });
  EXPECT_NE(m.find("--inclination"), std::string::npos) << m;
  EXPECT_NE(m.find("outside the bounds"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  // Two phases.
  Synthetic few = synthetic(50, 2);
  few.o.free = ob::parse_free_parameters("gamma=-100:100");
  EXPECT_NE(message_of([&] { ob::fit_spectra(few.pr, few.o); }).find("at least 3 phases"),
            std::string::npos);
}

// The secondary's irradiated face (Roche geometry, co-rotating): lit only on the side facing the
// primary, so at i = 90 deg it is hidden at phase 0 (secondary in front) and seen at phase 0.5;
// at quadrature (phase 0.25) its emission moves with the secondary, receding, at a mean speed
// between those of L1 and of the star's centre about the centre of mass.
TEST(Fit, SecondaryFaceIsLitTowardsThePrimaryAndMovesWithTheSecondary) {
  const double q = 0.35, v0 = 445.5;
  const sphdisc::Binary b{q};
  const auto face = ob::irradiated_secondary(q);
  ASSERT_GT(face.r.size(), 100u);
  for (const auto& r : face.r) {
    ASSERT_GT(r.x(), b.l1() - 1e-9);
    ASSERT_LT(r.x(), 1.0);
    // On the critical equipotential.
    const double phi_crit = b.effective_potential(sphdisc::Vec3(b.l1(), 0, 0));
    ASSERT_NEAR(b.effective_potential(r), phi_crit, 1e-6 * std::abs(phi_crit));
  }
  ob::Observer obs;
  obs.inclination_deg = 90;
  const auto axis = ob::VelocityAxis::symmetric(600, 240);
  const auto sp = ob::secondary_profiles(face, q, v0, 10, obs, {0.0, 0.25, 0.5}, axis, 0);
  double f[3] = {0, 0, 0}, m1 = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < axis.n; ++j) f[k] += sp.at(k, j) * axis.dv_kms;
  for (int j = 0; j < axis.n; ++j) m1 += sp.at(1, j) * axis.dv_kms * axis.centre(j);
  EXPECT_GT(f[2], 0.3);            // most of the lit face is seen at phase 0.5
  EXPECT_LT(f[0], 0.02 * f[2]);    // and almost none at phase 0
  const double vmean = m1 / f[1], x_cm = q / (1 + q);
  EXPECT_GT(vmean, (b.l1() - x_cm) * v0);
  EXPECT_LT(vmean, (1 - x_cm) * v0);
}

// Data with a lit secondary (0.2 of the disc's line flux) fitted with the strength free.
TEST(Fit, RecoversTheSecondarysStrength) {
  Synthetic s = synthetic();
  Params t = truth();
  t[ob::kFitSecondary] = 0.2;
  s.clean = ob::predict_fit_spectra(s.pr, s.o, t).flux;
  add_noise(s, 11);
  for (int k : {ob::kFitPhaseZero, ob::kFitDensityExponent, ob::kFitFwhm}) s.o.start[k] = t[k];
  s.o.free = ob::parse_free_parameters("gamma=-200:200,scale,inclination=40:85,secondary=0:2");
  const auto r = ob::fit_spectra(s.pr, s.o);
  for (const auto& f : s.o.free) {
    SCOPED_TRACE(ob::fit_parameter_names()[f.id]);
    ASSERT_TRUE(std::isfinite(r.error[f.id]) && r.error[f.id] > 0);
    EXPECT_LT(std::abs(r.value[f.id] - t[f.id]), 3 * r.error[f.id]) << r.value[f.id] << " +- " << r.error[f.id];
  }
  std::printf("secondary %.4f +- %.4f (truth 0.2)\n", r.value[ob::kFitSecondary], r.error[ob::kFitSecondary]);
  EXPECT_NEAR(r.chi2 / r.dof, 1.0, 4 * std::sqrt(2.0 / r.dof));
}

// Through the binary: snapshot and observed FITS files in, fit.json and products out; an unknown
// parameter is one line on stderr and a non-zero exit, with nothing written.
TEST(Fit, CommandWritesFitJsonAndRefusesUnknownParameter) {
  const fs::path dir = fs::temp_directory_path() / ("sphdisc_test_fit_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Synthetic s = synthetic();
  add_noise(s, 5);
  sphdisc::obstest::write_snapshot_h5((dir / "snap.h5").string(), s.pr.snapshots.front());
  ob::FitsMetadata meta;
  ob::write_trailed_spectra_fits((dir / "obs.fits").string(), s.pr.observed, meta);
  auto run = [&](const std::string& args, std::string* err) {
    const std::string cmd = std::string(SPHDISC_BINARY) + " fit " + (dir / "snap.h5").string() + " " +
                            (dir / "obs.fits").string() + " " + args + " > " + (dir / "out.txt").string() +
                            " 2> " + (dir / "err.txt").string();
    const int st = std::system(cmd.c_str());
    std::ifstream in(dir / "err.txt");
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  std::string err;
  std::ostringstream a;
  a << "--out " << (dir / "bad").string() << " --free gamma=0:100,tilt=1:2 --inclination 65";
  EXPECT_NE(run(a.str(), &err), 0);
  EXPECT_NE(err.find("unknown parameter 'tilt'"), std::string::npos) << err;
  EXPECT_LE(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "fit.json"));

  std::ostringstream g;
  g << "--out " << (dir / "good").string()
    << " --free gamma=-200:200,scale,inclination=40:85 --inclination 60 --phase0 0.03"
    << " --instrumental-fwhm 80 --density-exponent 1 --sigma " << s.sigma << " --bootstrap 3 --map-pixels 40";
  ASSERT_EQ(run(g.str(), &err), 0) << err;
  std::ifstream in(dir / "good" / "fit.json");
  const auto j = nlohmann::json::parse(in);
  const auto& gp = j["parameters"]["gamma"];
  EXPECT_TRUE(gp["free"].get<bool>());
  EXPECT_FALSE(gp["at_bound"].get<bool>());
  EXPECT_NEAR(gp["value"].get<double>(), 35, 3 * gp["error"].get<double>());
  EXPECT_FALSE(j["parameters"]["fwhm"]["free"].get<bool>());
  EXPECT_EQ(j["dof"].get<int>(), j["n"].get<int>() - 3);
  EXPECT_FALSE(j["errors_scaled_by_chi2_over_dof"].get<bool>());
  // The FBP maps of the best-fit model and of the data are alike.
  EXPECT_GT(j["map_correlation_fit"].get<double>(), 0.8);
  for (const char* f : {"model.fits", "residual.fits", "data.fits", "model.png", "residual.png",
                        "map_model.fits", "map_data.fits", "map_model.png", "map_data.png"})
    EXPECT_TRUE(fs::exists(dir / "good" / f)) << f;
  fs::remove_all(dir);
}

}  // namespace
