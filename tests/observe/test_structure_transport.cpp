// Effective alpha_ss and spiral-arm measurements of sphdisc structure on
// constructed discs whose viscosity, stress and arms are known:
//  * a steady Keplerian disc fed at Mdot with nu = alpha c_s^2 / Omega
//    (Sigma = Mdot (1 - sqrt(r_in / r)) / (3 pi nu), v_r = -Mdot / (2 pi r Sigma)),
//    with velocity fluctuations of known correlation on top;
//  * the Lynden-Bell & Pringle (1974) spreading ring, constant nu: a disc that is
//    not steady (Mdot changes sign across the ring);
//  * a logarithmic m = 2 spiral of known amplitude and pitch angle.
// Particles sit on rings (spacing a tenth of a profile bin) at evenly spaced
// azimuths, each ring carrying the mass 2 pi r Sigma(r) dr. The measurements'
// only errors are then the bins' midpoint sums, (dr^2 / 24) f''/f: below 0.6%
// at r >= 0.05 for these profiles, so the bounds below are 2% either side.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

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
    // (1/10) (2 alpha / gamma) h / H with H = r c_s / v_K.
    EXPECT_NEAR(t.alpha_av_estimate, 0.1 * 2 / 1.01 * 0.005 / (t.r_c * c / std::sqrt(m1 / t.r_c)), 1e-9);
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
  EXPECT_TRUE(std::isnan(r.transport_summary.pitch_angle_deg));  // no significant arms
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
  std::printf("spiral: pitch %.3f deg from %zu bins, bulk A2 %.4f\n", s.pitch_angle_deg, s.pitch_bins, s.fourier_a2);
  EXPECT_GE(s.pitch_bins, 10u);
  EXPECT_LT(s.phase2_slope_deg, 0);  // trailing
  EXPECT_NEAR(s.pitch_angle_deg, 25.0, 0.5);
  EXPECT_NEAR(s.phase2_slope_deg, -180 / kPi / std::tan(pitch), 0.02 * 180 / kPi / std::tan(pitch));
}
