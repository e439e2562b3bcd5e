// Line profiles (paper Sect. 4.2, Fig. 7): one particle's Gaussian, the
// double-horned profile of a Keplerian ring, the stars' radial velocities
// (docs/conventions.md), the emissivity law and presets.
#include <gtest/gtest.h>

#include <cmath>

#include "observe_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/line_profiles.hpp"

using namespace sphdisc;
using namespace sphdisc::observe;

namespace {
struct Moments {
  double area, mean, var;
};
Moments moments(const TrailedSpectra& s, std::size_t k) {
  double a = 0, m = 0, v = 0;
  for (int j = 0; j < s.velocity.n; ++j) {
    a += s.at(k, j) * s.velocity.dv_kms;
    m += s.at(k, j) * s.velocity.dv_kms * s.velocity.centre(j);
  }
  m /= a;
  for (int j = 0; j < s.velocity.n; ++j)
    v += s.at(k, j) * s.velocity.dv_kms * std::pow(s.velocity.centre(j) - m, 2);
  return {a, m, v / a};
}
constexpr double kAmu = 1.66053906660e-24;
}  // namespace

TEST(LineProfiles, OneParticleGaussianAreaCentreWidth) {
  auto s = obstest::empty_snapshot(0.5);
  const double v0 = s.velocity_unit_kms();
  // Inertial velocity (120, -80, 30) km/s at some place in the disc.
  obstest::add_particle(s, 0.1, 0.2, 0.01, 120 / v0, -80 / v0, 30 / v0, 1.0, 1e4);
  EmissionModel m;
  m.turbulence_kms = 3.0;
  m.instrumental_fwhm_kms = 20.0;
  const Emitters em = make_emitters(s, m);
  const double th2 = cgs::k_B * 1e4 / (1.00794 * kAmu) * 1e-10;  // (km/s)^2
  const double sigma2 = th2 + 9.0 + std::pow(20.0 / (2 * std::sqrt(2 * std::log(2.0))), 2);
  const Observer obs{60.0, 25.0};
  const auto axis = VelocityAxis::symmetric(400, 800);  // 1 km/s bins
  const std::vector<double> phases{0.0, 0.13, 0.5, 0.8};
  const auto lp = line_profiles(em, obs, phases, axis, m.instrumental_fwhm_kms);
  const double si = std::sin(M_PI / 3), ci = std::cos(M_PI / 3);
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const double a = 2 * M_PI * phases[k];
    const double vr = 25.0 - (120 * si * std::cos(a) + 80 * si * std::sin(a) + 30 * ci);
    const Moments mo = moments(lp, k);
    // Area: bins integrate the Gaussian exactly; only the tails beyond 6 sigma
    // (2e-9) are dropped.
    EXPECT_NEAR(mo.area, 1.0, 1e-8);
    // Centre: the bin-centre mean of a bin-integrated Gaussian with
    // sigma >> bin is exact to ~exp(-2 pi^2 sigma^2/dv^2), i.e. to rounding.
    EXPECT_NEAR(mo.mean, vr, 1e-6);
    // Width: variance = sigma^2 + dv^2/12 (Sheppard's correction for binning).
    EXPECT_NEAR(mo.var, sigma2 + 1.0 / 12.0, 1e-6 * sigma2);
  }
}

TEST(LineProfiles, ThermalWidthOfHydrogenAt1e4K) {
  auto s = obstest::empty_snapshot();
  obstest::add_particle(s, 0.2, 0, 0, 0, 0, 0, 1.0, 1e4);
  const Emitters em = make_emitters(s, {});
  // sqrt(k 1e4 K / m_H) = 9.08238 km/s (k_B = 1.380649e-16, m_H = 1.00794 u).
  EXPECT_NEAR(em.sigma_kms[0], 9.08238, 1e-5);
  EmissionModel fe;
  fe.emitter_mass_amu = emitter_mass_amu("Fe");
  EXPECT_NEAR(make_emitters(s, fe).sigma_kms[0], 9.08238 / std::sqrt(55.845 / 1.00794), 1e-5);
}

// A Keplerian ring at radius R about the primary, seen at inclination i:
// emission spread as u cos(theta) with u = v_K(R) sin i about the primary's
// radial velocity -K1 sin(2 pi phase): horns at +-u, variance u^2/2 + sigma^2.
TEST(LineProfiles, KeplerianRingHornsAndVariance) {
  const double q = 0.5, R = 0.2, T = 100.0, inc = 60.0, gamma = -15.0;
  const auto s = obstest::keplerian_ring(q, R, 36000, T);
  const Emitters em = make_emitters(s, {});
  const double v0 = s.velocity_unit_kms(), si = std::sin(inc * M_PI / 180);
  const double u = std::sqrt(1.0 / (1 + q) / R) * v0 * si;
  const double K1 = k1_kms(q, v0, inc);
  EXPECT_NEAR(K1, q / (1 + q) * v0 * si, 1e-9);
  const double sigma = em.sigma_kms[0];
  const auto axis = VelocityAxis::symmetric(1200, 1200);  // 2 km/s bins
  const std::vector<double> phases{0.0, 0.25, 0.4, 0.75};
  const auto lp = line_profiles(em, Observer{inc, gamma}, phases, axis);
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const double centre = gamma - K1 * std::sin(2 * M_PI * phases[k]);
    const Moments mo = moments(lp, k);
    EXPECT_NEAR(mo.area, 1.0, 1e-8);
    // Equally spaced azimuths: the mean of cos is zero. But sigma (0.9 km/s) <
    // dv (2 km/s), so bin-centre moments of each binned Gaussian alias by up to
    // dv exp(-2 pi^2 sigma^2 / dv^2) / pi ~ 0.01 km/s (Poisson summation);
    // measured 1.1e-4 km/s after averaging over the ring, hence 1e-3.
    EXPECT_NEAR(mo.mean, centre, 1e-3);
    // Discrete ring (n > 2 equal azimuths): <cos^2> = 1/2 exactly; binning adds
    // dv^2/12. Relative 1e-6 covers rounding of 36000 sums.
    EXPECT_NEAR(mo.var, u * u / 2 + sigma * sigma + 4.0 / 12.0, 1e-6 * u * u);
    // Horns: the 1/sqrt(u^2 - v^2) edges sit in the bins containing centre +- u;
    // sigma = 0.9 km/s < dv, so the peak bin is within one bin (2 km/s) of it.
    int jl = 0, jr = 0;
    double fl = -1, fr = -1;
    for (int j = 0; j < axis.n; ++j) {
      const double v = axis.centre(j);
      if (v < centre && lp.at(k, j) > fl) { fl = lp.at(k, j); jl = j; }
      if (v > centre && lp.at(k, j) > fr) { fr = lp.at(k, j); jr = j; }
    }
    EXPECT_NEAR(axis.centre(jl), centre - u, axis.dv_kms + sigma);
    EXPECT_NEAR(axis.centre(jr), centre + u, axis.dv_kms + sigma);
  }
}

TEST(LineProfiles, StarsMoveWithK1AndK2) {
  // Gas at rest at the primary and at the secondary: S-waves -K1 sin, +K2 sin.
  const double q = 0.3, inc = 75.0;
  auto s = obstest::empty_snapshot(q);
  const double x_cm = q / (1 + q);
  obstest::add_particle(s, 0, 0, 0, 0, -x_cm, 0, 1.0, 1e4);
  const Emitters em = make_emitters(s, {});
  const double v0 = s.velocity_unit_kms();
  const auto axis = VelocityAxis::symmetric(600, 1200);
  for (double ph : {0.1, 0.25, 0.6, 0.9}) {
    const auto lp = line_profiles(em, Observer{inc, 0}, {ph}, axis);
    EXPECT_NEAR(moments(lp, 0).mean, -k1_kms(q, v0, inc) * std::sin(2 * M_PI * ph), 1e-6);
  }
  auto s2 = obstest::empty_snapshot(q);
  obstest::add_particle(s2, 1, 0, 0, 0, 1 - x_cm, 0, 1.0, 1e4);
  const auto lp2 = line_profiles(make_emitters(s2, {}), Observer{inc, 0}, {0.25}, axis);
  EXPECT_NEAR(moments(lp2, 0).mean, k2_kms(q, v0, inc), 1e-6);
}

TEST(LineProfiles, EmissivityLawAndWindow) {
  auto s = obstest::empty_snapshot();
  obstest::add_particle(s, 0.1, 0, 0, 0, 0, 0, 1.0, 5e3, 2.0);
  obstest::add_particle(s, 0.2, 0, 0, 0, 0, 0, 3.0, 2e4, 0.5);
  EmissionModel m;  // per unit mass
  auto e = make_emitters(s, m);
  EXPECT_NEAR(e.weight[0], 0.25, 1e-15);
  m.density_exponent = 2;
  m.temperature_exponent = -1;  // w = m rho^2 / (T / 1e4)
  e = make_emitters(s, m);
  const double w0 = 1 * 4 / 0.5, w1 = 3 * 0.25 / 2;
  EXPECT_NEAR(e.weight[0], w0 / (w0 + w1), 1e-14);
  m = {};
  m.temperature_min_K = 1e4;
  e = make_emitters(s, m);
  EXPECT_EQ(e.weight[0], 0.0);
  EXPECT_EQ(e.weight[1], 1.0);
  m.temperature_min_K = 1e5;
  m.temperature_max_K = 1e6;
  EXPECT_THROW(make_emitters(s, m), InputError);
  // Radial power law about the primary (particles at R = 0.1 and 0.2 d12).
  m = {};
  m.radius_exponent = -1.5;
  e = make_emitters(s, m);
  const double r0 = 1 * std::pow(0.1, -1.5), r1 = 3 * std::pow(0.2, -1.5);
  EXPECT_NEAR(e.weight[0], r0 / (r0 + r1), 1e-14);
  // Dissipation-weighted: w = m Q, and a particle that dissipates nothing (or has Q < 0 from the
  // pairwise SPH estimate) does not emit.
  m = {};
  m.dissipation_exponent = 1;
  s.heating = {2.0, 0.5};
  e = make_emitters(s, m);
  EXPECT_NEAR(e.weight[0], 2.0 / (2.0 + 3 * 0.5), 1e-14);
  s.heating = {2.0, -0.5};
  e = make_emitters(s, m);
  EXPECT_EQ(e.weight[1], 0.0);
  s.heating.clear();
  EXPECT_THROW(make_emitters(s, m), InputError);
  s.density.clear();
  m = {};
  m.density_exponent = 1;
  EXPECT_THROW(make_emitters(s, m), InputError);
}

TEST(LineProfiles, PaperPhasePresets) {
  EXPECT_EQ(phase_preset("paper"), (std::vector<double>{0.5, 0.25, 0.75}));
  EXPECT_EQ(phase_preset("superior-conjunction"), std::vector<double>{0.5});
  EXPECT_THROW(phase_preset("sideways"), InputError);
}

// Each bin is an erf difference over the particles that reach it, so a 16x
// wider axis of the same bin width gives the same numbers in the common bins:
// nothing depends on the axis length (the wider axis also holds the wings that
// the narrow one cuts off). Its cost is
// measured by bench/bench_observe.cpp, not asserted here.
TEST(LineProfiles, WiderAxisOfSameBinsGivesTheSameProfile) {
  const auto s = obstest::constructed_disc(1.0, 20000, 1e4);
  const Emitters em = make_emitters(s, {});
  const std::vector<double> phases = {0.5, 0.25, 0.75};
  const auto narrow = line_profiles(em, Observer{60, 0}, phases, VelocityAxis::symmetric(1500, 256));
  const auto wide = line_profiles(em, Observer{60, 0}, phases, VelocityAxis::symmetric(24000, 4096));
  ASSERT_DOUBLE_EQ(narrow.velocity.dv_kms, wide.velocity.dv_kms);
  const int offset = static_cast<int>(std::lround((narrow.velocity.v_first_kms - wide.velocity.v_first_kms) /
                                                  wide.velocity.dv_kms));
  ASSERT_EQ(offset, 1920);
  double peak = 0;
  for (double f : narrow.flux) peak = std::max(peak, f);
  for (std::size_t k = 0; k < phases.size(); ++k)
    for (int j = 0; j < wide.velocity.n; ++j) {
      const double w = wide.flux[k * wide.velocity.n + j];
      const int jn = j - offset;
      if (jn >= 0 && jn < narrow.velocity.n) {
        // Common bins: each bin is its own erf difference, so the two agree to
        // summation round-off.
        ASSERT_NEAR(w, narrow.flux[k * narrow.velocity.n + jn], 1e-12 * peak) << "phase " << phases[k] << " bin " << j;
      }
    }
}
