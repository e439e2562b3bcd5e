// Effective alpha_ss and spiral-arm measurements of sphdisc structure on
// constructed discs whose viscosity, stress and arms are known:
//  * a steady Keplerian disc fed at Mdot with nu = alpha c_s^2 / Omega
//    (Sigma = Mdot (1 - sqrt(r_in / r)) / (3 pi nu), v_r = -Mdot / (2 pi r Sigma)),
//    with velocity fluctuations of known correlation on top;
//  * the Lynden-Bell & Pringle (1974) spreading ring, constant nu: a disc that is
//    not steady (Mdot changes sign across the ring);
//  * a logarithmic m = 2 spiral of known amplitude and pitch angle, on rings and
//    as random particles (the pitch angle's particle noise);
//  * the artificial viscosity's continuum estimate at chosen h / H.
// Particles sit on rings (spacing a tenth of a profile bin) at evenly spaced
// azimuths, each ring carrying the mass 2 pi r Sigma(r) dr. The measurements'
// only errors are then the bins' midpoint sums, (dr^2 / 24) f''/f: below 0.6%
// at r >= 0.05 for these profiles, so the bounds below are 2% either side.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "sphdisc/observe/structure.hpp"
#include "structure_builders.hpp"

using namespace sphdisc;
using sphdisc::test::SnapshotBuilder;

namespace {
constexpr double kPi = std::numbers::pi;

// Rings from r0 to r1 with spacing dr / 10 and n_phi particles each: Sigma(r),
// radial velocity v_r(r), and per particle (r, phi) an extra velocity
// (dv_r, dv_phi) and a mass factor.
struct RingDisc {
  std::function<double(double)> sigma, v_r;
  std::function<std::pair<double, double>(double, double)> dv = [](double, double) { return std::pair{0.0, 0.0}; };
  std::function<double(double, double)> mass_factor = [](double, double) { return 1.0; };
  double r0 = 0.02, r1 = 0.3, ring_dr = 0.001, u = 0;
  int n_phi = 64;
  void fill(SnapshotBuilder& b) const {
    const double m1 = b.m1();
    for (double r = r0 + 0.5 * ring_dr; r < r1; r += ring_dr) {
      const double ring_mass = 2 * kPi * r * sigma(r) * ring_dr;
      const double vk = std::sqrt(m1 / r);
      for (int k = 0; k < n_phi; ++k) {
        const double phi = 2 * kPi * (k + 0.5) / n_phi;
        const auto [dvr, dvphi] = dv(r, phi);
        const double vr = v_r(r) + dvr, vphi = vk + dvphi;
        b.add(Vec3(r * std::cos(phi), r * std::sin(phi), 0),
              Vec3(vr * std::cos(phi) - vphi * std::sin(phi), vr * std::sin(phi) + vphi * std::cos(phi), 0), u,
              ring_mass / n_phi * mass_factor(r, phi));
      }
    }
  }
};

observe::StructureResult measure(const observe::Snapshot& s, observe::StructureOptions o = {}) {
  o.max_eccentricity = 1.0;  // the constructed orbits are all near-circular anyway
  const auto pm = observe::measure_particles(s, o);
  return observe::measure_structure(s, pm, o);
}
}  // namespace

TEST(StructureTransport, SteadyDiscOfKnownAlpha) {
  SnapshotBuilder b(1.0, 1.01);
  const double m1 = b.m1(), alpha = 0.1, mdot = 1e-3, r_in = 0.02;
  const double u = b.u_of_temperature(1e4) * 100;  // c_s ~ 0.1: H/r ~ 0.07 at r = 0.1
  const double c2 = 1.01 * 0.01 * u;                // c_s^2 = gamma (gamma - 1) u
  auto nu = [&](double r) { return alpha * c2 / std::sqrt(m1 / (r * r * r)); };
  RingDisc d;
  d.u = u;
  d.r0 = r_in;
  d.sigma = [&](double r) { return mdot * (1 - std::sqrt(r_in / r)) / (3 * kPi * nu(r)); };
  d.v_r = [&](double r) { return -mdot / (2 * kPi * r * d.sigma(r)); };
  // Fluctuations dv_r = a c cos phi, dv_phi = b c cos phi: <dv_r dv_phi> = a b c^2 / 2,
  // and no net mass flux (cos phi averages to 0 on each ring).
  const double fa = 0.3, fb = 0.2, c = std::sqrt(c2);
  d.dv = [&](double, double phi) { return std::pair{fa * c * std::cos(phi), fb * c * std::cos(phi)}; };
  d.fill(b);
  b.s.parameters["sph.alpha"] = "1";
  b.s.parameters["sph.h"] = "0.005";
  b.s.parameters["physics.artificial_viscosity"] = "true";
  b.s.parameters["boundaries.accretion_radius_h"] = "4";

  const auto r = measure(b.s);
  // The steady estimate from the accretion rate: Mdot in particles per unit time
  // times the mean particle mass.
  observe::StructureOptions o;
  o.max_eccentricity = 1.0;
  const auto pm = observe::measure_particles(b.s, o);
  auto r2 = observe::measure_structure(b.s, pm, o);
  observe::AccretionSummary acc;
  acc.present = true;
  double m_all = 0;
  for (double m : b.s.mass) m_all += m;
  acc.mean_rate = mdot / (m_all / b.s.size());
  observe::measure_transport(b.s, pm, o, r2, &acc);

  EXPECT_DOUBLE_EQ(r.accretion_radius, 0.02);
  EXPECT_DOUBLE_EQ(r.av_alpha, 1.0);
  int checked = 0;
  for (std::size_t k = 0; k < r.transport.size(); ++k) {
    const auto& t = r.transport[k];
    if (t.r_lo < 0.05 || t.r_hi > 0.29) continue;
    ++checked;
    EXPECT_NEAR(t.mass_flux, mdot, 1e-9 * mdot) << t.r_c;  // each ring carries exactly Mdot
    EXPECT_GT(t.alpha_eff, 0.98 * alpha) << t.r_c;
    EXPECT_LT(t.alpha_eff, 1.02 * alpha) << t.r_c;
    EXPECT_GT(r2.transport[k].alpha_steady, 0.98 * alpha) << t.r_c;
    EXPECT_LT(r2.transport[k].alpha_steady, 1.02 * alpha) << t.r_c;
    EXPECT_NEAR(t.alpha_reynolds, fa * fb / 2, 1e-3 * fa * fb) << t.r_c;
    EXPECT_NEAR(t.aspect_ratio, c / std::sqrt(m1 / t.r_c), 1e-9) << t.r_c;
    // No sph.beta in this snapshot: beta = 0, and the estimate is the linear term alone,
    // (1/20) (2 alpha / gamma) h / H with H = r c_s / v_K.
    EXPECT_NEAR(t.alpha_av_estimate, 0.05 * 2 / 1.01 * 0.005 / (t.r_c * c / std::sqrt(m1 / t.r_c)), 1e-9);
    EXPECT_DOUBLE_EQ(t.alpha_av_beta, 0.0);
    EXPECT_LT(t.fourier_a2, 1e-9);  // axisymmetric
  }
  double worst = 0;
  for (const auto& t : r.transport)
    if (t.r_lo >= 0.05 && t.r_hi <= 0.29) worst = std::max(worst, std::abs(t.alpha_eff / alpha - 1));
  std::printf("steady disc: alpha_eff worst relative error %.2e over r = 0.05-0.29\n", worst);
  EXPECT_EQ(checked, 24);
  // With smoothing lengths in the snapshot (adaptive h) the estimate takes the bin's mean:
  // twice the scene's h, twice the estimate.
  b.s.smoothing_length.assign(b.s.size(), 0.01);
  const auto rh = measure(b.s);
  for (std::size_t k = 0; k < rh.transport.size(); ++k)
    if (rh.transport[k].count > 0)
      EXPECT_NEAR(rh.transport[k].alpha_av_estimate, 2 * r.transport[k].alpha_av_estimate,
                  1e-9 * r.transport[k].alpha_av_estimate);
  EXPECT_GT(r.transport_summary.alpha_eff, 0.98 * alpha);
  EXPECT_LT(r.transport_summary.alpha_eff, 1.02 * alpha);
  EXPECT_TRUE(std::isnan(r.transport_summary.pitch.pitch_angle_deg));  // no significant arms
  EXPECT_TRUE(std::isnan(r.transport_summary.pitch_supersonic.pitch_angle_deg));  // nothing supersonic
}

TEST(StructureTransport, SpreadingRingIsNotSteadyButNuIsRecovered) {
  // Lynden-Bell & Pringle (1974), constant nu: x = r / R0, tau = 12 nu t / R0^2,
  // Sigma = (M / (pi R0^2)) tau^-1 x^-1/4 exp(-(1 + x^2) / tau) I_1/4(2 x / tau),
  // v_r = -(3 nu / (Sigma sqrt r)) d(Sigma sqrt r)/dr (Pringle 1981, Eq. 2.10).
  SnapshotBuilder b(1.0, 1.01);
  const double R0 = 0.15, tau = 0.1, nu = 2e-5, M = 1e-3;
  auto sigma = [&](double r) {
    const double x = r / R0;
    return M / (kPi * R0 * R0) / tau * std::pow(x, -0.25) * std::exp(-(1 + x * x) / tau) *
           std::cyl_bessel_i(0.25, 2 * x / tau);
  };
  auto f = [&](double r) { return sigma(r) * std::sqrt(r); };
  RingDisc d;
  d.u = b.u_of_temperature(1e4);
  d.r0 = 0.03;
  d.sigma = sigma;
  d.v_r = [&](double r) {
    const double e = 1e-6 * r;
    return -3 * nu * (f(r + e) - f(r - e)) / (2 * e) / (sigma(r) * std::sqrt(r));
  };
  d.ring_dr = 0.0005;
  d.fill(b);
  observe::StructureOptions o;
  o.profile_dr = 0.005;
  const auto r = measure(b.s, o);
  double peak = 0;
  for (const auto& t : r.transport) peak = std::max(peak, t.surface_density);
  int checked = 0, outward = 0;
  for (const auto& t : r.transport) {
    if (t.surface_density < 0.3 * peak) continue;
    ++checked;
    if (t.mass_flux < 0) ++outward;
    EXPECT_GT(t.nu_eff, 0.98 * nu) << t.r_c;
    EXPECT_LT(t.nu_eff, 1.02 * nu) << t.r_c;
  }
  double worst = 0;
  for (const auto& t : r.transport)
    if (t.surface_density >= 0.3 * peak) worst = std::max(worst, std::abs(t.nu_eff / nu - 1));
  std::printf("LBP ring: %d bins, nu_eff worst relative error %.2e, %d with outward flux\n", checked, worst, outward);
  EXPECT_GE(checked, 8);
  EXPECT_GE(outward, 2);  // the outer part of the ring moves out: not a steady disc
}

TEST(StructureTransport, LogarithmicTwoArmedSpiral) {
  // Sigma ~ 1 + A cos(2 (phi - phi0(r))), phi0 = 1 - cot(i) ln(r / 0.1): a trailing
  // spiral of pitch angle i in this counter-clockwise disc.
  SnapshotBuilder b(1.0, 1.01);
  const double A = 0.3, pitch = 25.0 * kPi / 180;
  RingDisc d;
  d.u = b.u_of_temperature(1e4);
  d.r0 = 0.05;
  d.r1 = 0.25;
  d.n_phi = 256;
  d.sigma = [](double) { return 1e-3; };
  d.v_r = [](double) { return 0.0; };
  auto wave = [&](double r, double phi) { return std::cos(2 * (phi - (1 - std::log(r / 0.1) / std::tan(pitch)))); };
  d.mass_factor = [&](double r, double phi) { return 1 + A * wave(r, phi); };
  // The arms' half of each ring moves out at twice the sound speed: the supersonic
  // radial flux is the half-wave cos > 0, whose m = 2 amplitude is
  // 2 int cos (1 + A cos) / int (1 + A cos) over it = 2 (2/pi + A/2) / (1 + 2A/pi).
  const double c = std::sqrt(1.01 * 0.01 * d.u);
  d.dv = [&](double r, double phi) { return std::pair{wave(r, phi) > 0 ? 2 * c : 0.0, 0.0}; };
  d.fill(b);
  const double a2_supersonic = 2 * (2 / kPi + A / 2) / (1 + 2 * A / kPi);
  const auto r = measure(b.s);
  for (const auto& t : r.transport) {
    if (t.r_lo < 0.08 || t.r_hi > 0.25 || t.count == 0) continue;
    // A bin spans 2 cot(i) dr / r of phase: amplitude x sinc, >= 0.98 from r = 0.08.
    EXPECT_GT(t.fourier_a2, 0.98 * A) << t.r_c;
    EXPECT_LT(t.fourier_a2, 1.0 * A + 1e-9) << t.r_c;
    EXPECT_LT(t.fourier_a1, 1e-6) << t.r_c;
    EXPECT_NEAR(t.fourier_a2_supersonic, a2_supersonic, 0.02 * a2_supersonic) << t.r_c;
    EXPECT_NEAR(static_cast<double>(t.count_supersonic) / t.count, 0.5, 0.02) << t.r_c;
  }
  const auto& s = r.transport_summary;
  std::printf("spiral: pitch %.3f deg from %zu bins, bulk A2 %.4f; supersonic flux: pitch %.3f deg from %zu bins\n",
              s.pitch.pitch_angle_deg, s.pitch.bins, s.fourier_a2, s.pitch_supersonic.pitch_angle_deg,
              s.pitch_supersonic.bins);
  for (const auto* f : {&s.pitch, &s.pitch_supersonic}) {
    EXPECT_GE(f->bins, 10u);
    EXPECT_LT(f->phase2_slope_deg, 0);  // trailing
    EXPECT_NEAR(f->pitch_angle_deg, 25.0, 0.5);
    EXPECT_NEAR(f->phase2_slope_deg, -180 / kPi / std::tan(pitch), 0.02 * 180 / kPi / std::tan(pitch));
  }
}

TEST(StructureTransport, PitchAngleOfRandomParticlesInALogSpiral) {
  // N particles at random, uniform in area on r = 0.05-0.25, azimuths drawn from
  // 1 + A cos(2 (phi - phi0(r))) with phi0 = 1 - cot(i) ln(r / 0.1) (i = 25 deg,
  // trailing), the arms' half (cos > 0) moving out at twice the sound speed.
  // Expected error of the fit, from particle noise alone: a bin's m = 2 phase has
  // sigma = 1 / (A2 sqrt(2 N_bin)) rad. The bulk (10%-90% of the mass, r = 0.092-0.238)
  // holds the 13 bins 0.10-0.23 with N_bin = 2,100-4,500 (A = 0.3, A2 = 0.30) and, in
  // the supersonic half, 1,050-2,250 (A2 = 2 (2/pi + A/2) / (1 + 2A/pi) = 1.32): sigma =
  // 0.011-0.017 rad over ln r = -2.25 to -1.49, a slope error ~0.028 rad per unit ln r,
  // and, with di = ds / (1 + cot^2 i) = ds / 5.6, ~0.15 deg for the supersonic flux,
  // ~0.5 deg for the density (the same estimator in numpy over 200 seeds: standard
  // deviations 0.145 and 0.52 deg, means 25.005 and 25.03). The bins' width biases the
  // phase's radius by (dr / r)^2 / 24 in ln r, below 4e-4: < 0.01 deg. Bounds: 4 sigma
  // either side. A slope taken of the m = 2 phase (2 phi) rather than an arm's azimuth
  // gives 13 deg, atan instead of acot 65 deg.
  SnapshotBuilder b(1.0, 1.01);
  const double A = 0.3, pitch = 25.0 * kPi / 180, r0 = 0.05, r1 = 0.25;
  const double u = b.u_of_temperature(1e4), c = std::sqrt(1.01 * 0.01 * u), m1 = b.m1();
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int n = 60000;
  for (int k = 0; k < n; ++k) {
    const double r = std::sqrt(r0 * r0 + uni(rng) * (r1 * r1 - r0 * r0));
    const double phi0 = 1 - std::log(r / 0.1) / std::tan(pitch);
    double phi = 0;
    do phi = 2 * kPi * uni(rng);
    while (uni(rng) * (1 + A) > 1 + A * std::cos(2 * (phi - phi0)));
    const double vr = std::cos(2 * (phi - phi0)) > 0 ? 2 * c : 0.0, vk = std::sqrt(m1 / r);
    b.add(Vec3(r * std::cos(phi), r * std::sin(phi), 0),
          Vec3(vr * std::cos(phi) - vk * std::sin(phi), vr * std::sin(phi) + vk * std::cos(phi), 0), u, 1e-6);
  }
  const auto r = measure(b.s);
  const auto& s = r.transport_summary;
  std::printf("random spiral: pitch %.3f +- %.3f deg (density, %zu bins), %.3f +- %.3f deg (supersonic, %zu bins)\n",
              s.pitch.pitch_angle_deg, s.pitch.pitch_angle_err_deg, s.pitch.bins, s.pitch_supersonic.pitch_angle_deg,
              s.pitch_supersonic.pitch_angle_err_deg, s.pitch_supersonic.bins);
  EXPECT_EQ(s.pitch_supersonic.bins, 13u);
  EXPECT_LT(s.pitch_supersonic.phase2_slope_deg, 0);
  EXPECT_NEAR(s.pitch_supersonic.pitch_angle_deg, 25.0, 4 * 0.15);
  // The reported error is the noise's: within a factor 2 of the expected 0.15 deg.
  EXPECT_GT(s.pitch_supersonic.pitch_angle_err_deg, 0.075);
  EXPECT_LT(s.pitch_supersonic.pitch_angle_err_deg, 0.3);
  EXPECT_EQ(s.pitch.bins, 13u);
  EXPECT_LT(s.pitch.phase2_slope_deg, 0);
  EXPECT_NEAR(s.pitch.pitch_angle_deg, 25.0, 4 * 0.52);
  EXPECT_GT(s.pitch.pitch_angle_err_deg, 0.26);
  EXPECT_LT(s.pitch.pitch_angle_err_deg, 1.04);
}

TEST(StructureTransport, ArtificialViscosityEstimateAtChosenHOverH) {
  // Each particle's smoothing length is x H of its bin, H = c_s / Omega_K(r_c), so
  // every bin has h / H = x. The estimate (1/20)(2 alpha / gamma) x + (3 / (35 pi))
  // (2 beta / gamma) x^2 for alpha = 1, beta = 2, gamma = 1.01, by hand:
  //   x = 0.5: 0.1 / 1.01 x 0.5 = 0.0495050, 12 / (35 pi 1.01) x 0.25 = 0.0270136,
  //            sum 0.0765185;
  //   x = 2:   0.1 / 1.01 x 2 = 0.1980198, 12 / (35 pi 1.01) x 4 = 0.4322171,
  //            sum 0.6302369.
  // With beta = 0 the estimate is the linear term alone.
  struct Case {
    double x;
    const char* beta;
    double linear, quad;
  };
  for (const Case& k : {Case{0.5, "2", 0.0495050, 0.0270136}, Case{2.0, "2", 0.1980198, 0.4322171},
                        Case{0.5, "0", 0.0495050, 0.0}}) {
    SnapshotBuilder b(1.0, 1.01);
    RingDisc d;
    d.u = b.u_of_temperature(1e4) * 100;
    d.sigma = [](double) { return 1e-3; };
    d.v_r = [](double) { return 0.0; };
    d.fill(b);
    const double c = std::sqrt(1.01 * 0.01 * d.u), m1 = b.m1();
    for (std::size_t i = 0; i < b.s.size(); ++i) {
      const double rc = (std::floor(std::hypot(b.s.x[i], b.s.y[i]) / 0.01) + 0.5) * 0.01;
      b.s.smoothing_length.push_back(k.x * c / std::sqrt(m1 / (rc * rc * rc)));
    }
    b.s.parameters["sph.alpha"] = "1";
    b.s.parameters["sph.beta"] = k.beta;
    b.s.parameters["sph.h"] = "0.005";
    const auto r = measure(b.s);
    int checked = 0;
    for (const auto& t : r.transport) {
      if (t.count == 0) continue;
      ++checked;
      EXPECT_NEAR(t.alpha_av_linear, k.linear, 1e-7) << t.r_c;
      EXPECT_NEAR(t.alpha_av_beta, k.quad, 1e-7) << t.r_c;
      EXPECT_NEAR(t.alpha_av_estimate, k.linear + k.quad, 2e-7) << t.r_c;
    }
    EXPECT_EQ(checked, 28);
    EXPECT_NEAR(r.transport_summary.alpha_av_estimate, k.linear + k.quad, 2e-7);
    // The artificial viscosity switched off: no estimate.
    b.s.parameters["physics.artificial_viscosity"] = "false";
    EXPECT_DOUBLE_EQ(measure(b.s).transport_summary.alpha_av_estimate, 0.0);
  }
}
