// Angular-momentum transport (effective alpha_ss) and the m = 1, 2 Fourier
// amplitudes of the disc by radius. Definitions: structure.hpp and
// docs/structure.md.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <vector>

#include "sphdisc/observe/structure.hpp"
#include "sphdisc/roche.hpp"

namespace sphdisc::observe {
namespace {

// A /Parameters number, or `fallback` where the snapshot has none.
double parameter(const Snapshot& s, const std::string& key, double fallback) {
  const auto it = s.parameters.find(key);
  if (it == s.parameters.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  return end != it->second.c_str() && std::isfinite(v) ? v : fallback;
}

bool parameter_false(const Snapshot& s, const std::string& key) {
  const auto it = s.parameters.find(key);
  return it != s.parameters.end() && (it->second == "false" || it->second == "0");
}

// One bulk bin's m = 2 phase (deg, modulo 180) at ln r, with the variance of that
// phase from particle noise: N_eff independent unit phasors add a noise of variance
// N_eff / 2 to each component of sum e^{-2 i phi} (equal masses), against its
// length A2 N_eff / 2, so var(2 phase2) = 2 / (N_eff A2^2) and var(phase2) =
// 1 / (2 N_eff A2^2) in radians^2.
struct PhasePoint {
  double ln_r, phase_deg, var_deg2;
};

// Weighted least-squares line of the unwrapped m = 2 phase against ln r. A
// logarithmic spiral phi = phi0 - cot(i) ln r has tan i = 1 / |d phi / d ln r|
// (radians) whatever its number of arms: the m = 2 phase, taken as an arm's
// azimuth (arg / 2), follows that arm.
PitchFit fit_pitch(const std::vector<PhasePoint>& pts) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double deg = 180 / std::numbers::pi;
  PitchFit f;
  f.bins = pts.size();
  f.phase2_slope_deg = f.pitch_angle_deg = f.pitch_angle_err_deg = nan;
  if (pts.size() < 3) return f;
  double sw = 0, mx = 0, my = 0;
  for (const auto& p : pts) {
    const double w = 1 / p.var_deg2;
    sw += w;
    mx += w * p.ln_r;
    my += w * p.phase_deg;
  }
  mx /= sw;
  my /= sw;
  double sxx = 0, sxy = 0;
  for (const auto& p : pts) {
    const double w = 1 / p.var_deg2;
    sxx += w * (p.ln_r - mx) * (p.ln_r - mx);
    sxy += w * (p.ln_r - mx) * (p.phase_deg - my);
  }
  if (!(sxx > 0)) return f;
  const double slope = sxy / sxx;
  double chi2 = 0;
  for (const auto& p : pts) {
    const double d = p.phase_deg - (my + slope * (p.ln_r - mx));
    chi2 += d * d / p.var_deg2;
  }
  // The noise-only slope error, scaled by the Birge ratio where the phases scatter more
  // than their noise (arms that are not one logarithmic spiral).
  const double birge = std::max(1.0, std::sqrt(chi2 / static_cast<double>(pts.size() - 2)));
  const double slope_err = birge / std::sqrt(sxx);
  const double s_rad = slope / deg;
  f.phase2_slope_deg = slope;
  f.pitch_angle_deg = std::atan(1 / std::abs(s_rad)) * deg;
  // d i / d|s| = -1 / (1 + s^2) (s in radians per unit ln r).
  f.pitch_angle_err_deg = slope_err / (1 + s_rad * s_rad);
  return f;
}

// The m = 2 phase point of a bin, or nothing where A2 is within the noise of random
// azimuths: A2 > 4 / sqrt(N_eff) (exp(-4), ~2%, of random bins pass).
void phase_point(double a2, double phase_deg, double n_eff, double r_c, std::vector<PhasePoint>& pts) {
  if (!(n_eff > 0) || !(a2 > 4 / std::sqrt(n_eff))) return;
  // Unwrap: the m = 2 phase is defined modulo 180 deg; take the branch nearest the
  // previous significant bin's.
  double ph = phase_deg;
  if (!pts.empty()) ph += 180 * std::round((pts.back().phase_deg - ph) / 180);
  const double deg = 180 / std::numbers::pi;
  pts.push_back({std::log(r_c), ph, deg * deg / (2 * n_eff * a2 * a2)});
}

// The azimuth of an m = 2 maximum in [0, 180) deg: Sigma ~ 1 + A cos(2 (phi - phi_2))
// gives sum m e^{-2 i phi} ~ e^{-2 i phi_2}.
double phase2_deg(std::complex<double> c2) {
  double ph = -std::arg(c2) / 2 * 180 / std::numbers::pi;
  if (ph < 0) ph += 180;
  return ph;
}

}  // namespace

void measure_transport(const Snapshot& s, const ParticleMeasures& pm, const StructureOptions& o,
                       StructureResult& r, const AccretionSummary* accretion) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double pi = std::numbers::pi;
  const double m1 = Binary{s.q}.m1();
  // The paper's alpha of Eq. 12 (0 where artificial viscosity is off), h and r_in.
  const double h = std::isnan(o.smoothing_h) ? parameter(s, "sph.h", 0.0) : o.smoothing_h;
  r.smoothing_h = h;
  const bool av_off = parameter_false(s, "physics.artificial_viscosity");
  r.av_alpha = !std::isnan(o.av_alpha) ? o.av_alpha : av_off ? 0.0 : parameter(s, "sph.alpha", 0.0);
  r.av_beta = !std::isnan(o.av_beta) ? o.av_beta : av_off ? 0.0 : parameter(s, "sph.beta", 0.0);
  r.accretion_radius = !std::isnan(o.accretion_radius) ? o.accretion_radius
                                                       : parameter(s, "boundaries.accretion_radius_h", 0.0) * h;

  const auto nb = static_cast<std::size_t>(std::ceil(o.profile_rmax / o.profile_dr - 1e-9));
  auto& bins = r.transport;
  bins.assign(nb, TransportBin{});
  for (std::size_t k = 0; k < nb; ++k) {
    bins[k].r_lo = k * o.profile_dr;
    bins[k].r_hi = std::min((k + 1) * o.profile_dr, o.profile_rmax);
    bins[k].r_c = 0.5 * (bins[k].r_lo + bins[k].r_hi);
  }
  auto bin_of = [&](double rxy) -> std::ptrdiff_t {
    if (rxy > o.profile_rmax) return -1;
    return static_cast<std::ptrdiff_t>(std::min(static_cast<std::size_t>(rxy / o.profile_dr), nb - 1));
  };
  // First pass: mass, mass flux, <c_s^2>, mean v_r and the mean departure from
  // Keplerian rotation, Fourier sums. Serial, like measure_structure.
  std::vector<double> mass(nb, 0.0), vr_mean(nb, 0.0), dvphi_mean(nb, 0.0);
  std::vector<std::complex<double>> c1(nb), c2(nb), c2s(nb);
  std::vector<double> mass_s(nb, 0.0), mass2(nb, 0.0), mass2_s(nb, 0.0);  // sum m^2: N_eff = (sum m)^2 / sum m^2
  // Each bin's mass-weighted smoothing length where the snapshot has them (adaptive h),
  // else the scene's h.
  const bool have_h = s.smoothing_length.size() == s.size();
  std::vector<double> h_bin(nb, 0.0);
  std::vector<double> disc_r, disc_m;
  double m_all = 0;
  for (std::size_t i = 0; i < s.size(); ++i) m_all += s.mass[i];
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (pm.cls[i] != ParticleClass::kDisc) continue;
    disc_r.push_back(pm.r_xy[i]);
    disc_m.push_back(s.mass[i]);
    const auto k = bin_of(pm.r_xy[i]);
    if (k < 0 || !(pm.r_xy[i] > 0)) continue;
    auto& b = bins[k];
    const double m = s.mass[i];
    ++b.count;
    mass[k] += m;
    mass2[k] += m * m;
    b.mass_flux -= m * pm.v_r[i];
    b.sound_speed2 += m * pm.sound_speed[i] * pm.sound_speed[i];
    vr_mean[k] += m * pm.v_r[i];
    dvphi_mean[k] += m * (pm.v_phi[i] - std::sqrt(m1 / pm.r_xy[i]));
    if (have_h) h_bin[k] += m * s.smoothing_length[i];
    c1[k] += m * std::polar(1.0, -pm.phi[i]);
    c2[k] += m * std::polar(1.0, -2.0 * pm.phi[i]);
    if (std::abs(pm.mach_r[i]) > 1) {
      ++b.count_supersonic;
      mass_s[k] += m;
      mass2_s[k] += m * m;
      c2s[k] += m * std::polar(1.0, -2.0 * pm.phi[i]);
    }
  }
  for (std::size_t k = 0; k < nb; ++k) {
    bins[k].mass_flux /= (bins[k].r_hi - bins[k].r_lo);
    if (mass[k] > 0) {
      vr_mean[k] /= mass[k];
      dvphi_mean[k] /= mass[k];
    }
  }
  // Second pass: the Reynolds stress about the bin means.
  std::vector<double> stress(nb, 0.0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (pm.cls[i] != ParticleClass::kDisc || !(pm.r_xy[i] > 0)) continue;
    const auto k = bin_of(pm.r_xy[i]);
    if (k < 0) continue;
    const double dvr = pm.v_r[i] - vr_mean[k];
    const double dvphi = pm.v_phi[i] - std::sqrt(m1 / pm.r_xy[i]) - dvphi_mean[k];
    stress[k] += s.mass[i] * dvr * dvphi;
  }

  // Torque balance: int_0^r Mdot j' dr' with j = sqrt(M1 r), the flux taken
  // constant over each bin: j' integrates to j(r_hi) - j(r_lo).
  const double mdot_acc = accretion && accretion->present ? accretion->mean_rate * (s.size() ? m_all / s.size() : 0.0)
                                                          : nan;
  const double r_in = r.accretion_radius;
  double torque_integral = 0;  // at the current bin's lower edge
  for (std::size_t k = 0; k < nb; ++k) {
    auto& b = bins[k];
    const double j_lo = std::sqrt(m1 * b.r_lo), j_c = std::sqrt(m1 * b.r_c), j_hi = std::sqrt(m1 * b.r_hi);
    const double integral_c = torque_integral + b.mass_flux * (j_c - j_lo);
    torque_integral += b.mass_flux * (j_hi - j_lo);
    b.surface_density = mass[k] / (pi * (b.r_hi * b.r_hi - b.r_lo * b.r_lo));
    if (b.count == 0) {
      b.nu_sigma = b.nu_eff = b.sound_speed2 = b.aspect_ratio = nan;
      b.alpha_eff = b.alpha_steady = b.alpha_reynolds = nan;
      b.alpha_av_estimate = b.alpha_av_linear = b.alpha_av_beta = nan;
      b.fourier_a1 = b.fourier_a2 = b.fourier_phase2_deg = nan;
      b.fourier_a2_supersonic = b.fourier_phase2_supersonic_deg = nan;
      continue;
    }
    b.sound_speed2 /= mass[k];
    const double omega = std::sqrt(m1 / (b.r_c * b.r_c * b.r_c));
    const double vk = omega * b.r_c;
    b.nu_sigma = integral_c / (3 * pi * j_c);
    b.nu_eff = b.nu_sigma / b.surface_density;
    b.alpha_eff = b.nu_eff * omega / b.sound_speed2;
    const double steady_nu_sigma =
        b.r_c > r_in ? mdot_acc * (1 - std::sqrt(r_in / b.r_c)) / (3 * pi) : nan;
    b.alpha_steady = steady_nu_sigma / b.surface_density * omega / b.sound_speed2;
    b.alpha_reynolds = stress[k] / mass[k] / b.sound_speed2;
    b.aspect_ratio = std::sqrt(b.sound_speed2) / vk;
    // The shear stress of pair forces on approaching pairs only, in a uniform medium
    // sheared at |S| = 1.5 Omega_K (docs/paper.md, "The artificial viscosity's alpha"):
    // nu = (1/20) alpha_AV c_s h + (2 / (35 pi)) beta_AV h^2 |S|; with nu = alpha_ss c_s H,
    // H = c_s / Omega_K = r c_s / v_K: alpha_ss = (1/20) alpha_AV h / H
    // + (3 / (35 pi)) beta_AV (h / H)^2. h: the kernel's smoothing length (support 2h).
    const double hk = have_h && h_bin[k] > 0 ? h_bin[k] / mass[k] : h;
    const double h_over_H = hk / (b.aspect_ratio * b.r_c);
    b.alpha_av_linear = (1.0 / 20) * (2 * r.av_alpha / s.gamma) * h_over_H;
    b.alpha_av_beta = 3 / (35 * pi) * (2 * r.av_beta / s.gamma) * h_over_H * h_over_H;
    b.alpha_av_estimate = b.alpha_av_linear + b.alpha_av_beta;
    b.fourier_a1 = 2 * std::abs(c1[k]) / mass[k];
    b.fourier_a2 = 2 * std::abs(c2[k]) / mass[k];
    b.fourier_phase2_deg = phase2_deg(c2[k]);
    b.fourier_a2_supersonic = mass_s[k] > 0 ? 2 * std::abs(c2s[k]) / mass_s[k] : nan;
    b.fourier_phase2_supersonic_deg = mass_s[k] > 0 ? phase2_deg(c2s[k]) : nan;
  }

  // The bulk: bins wholly between the radii enclosing 10% and 90% of the disc mass.
  auto& t = r.transport_summary;
  t = TransportSummary{};
  if (disc_r.empty()) {
    t.bulk_r_lo = t.bulk_r_hi = t.alpha_eff = t.alpha_steady = t.alpha_reynolds = nan;
    t.alpha_av_estimate = t.alpha_av_linear = t.alpha_av_beta = nan;
    t.aspect_ratio = t.fourier_a2 = t.fourier_a2_supersonic = nan;
    t.pitch = t.pitch_supersonic = fit_pitch({});
    return;
  }
  std::vector<std::pair<double, double>> rm(disc_r.size());
  for (std::size_t i = 0; i < disc_r.size(); ++i) rm[i] = {disc_r[i], disc_m[i]};
  t.bulk_r_lo = weighted_quantile(rm, 0.1);
  t.bulk_r_hi = weighted_quantile(rm, 0.9);
  double wsum = 0, wsum_s = 0;
  std::vector<PhasePoint> pts, pts_s;
  for (std::size_t k = 0; k < nb; ++k) {
    const auto& b = bins[k];
    if (b.count == 0 || b.r_lo < t.bulk_r_lo || b.r_hi > t.bulk_r_hi) continue;
    ++t.bulk_bins;
    const double w = mass[k];
    wsum += w;
    t.alpha_eff += w * b.alpha_eff;
    t.alpha_steady += w * b.alpha_steady;
    t.alpha_reynolds += w * b.alpha_reynolds;
    t.alpha_av_estimate += w * b.alpha_av_estimate;
    t.alpha_av_linear += w * b.alpha_av_linear;
    t.alpha_av_beta += w * b.alpha_av_beta;
    t.aspect_ratio += w * b.aspect_ratio;
    t.fourier_a2 += w * b.fourier_a2;
    if (b.count_supersonic > 0) {
      t.fourier_a2_supersonic += mass_s[k] * b.fourier_a2_supersonic;
      wsum_s += mass_s[k];
    }
    phase_point(b.fourier_a2, b.fourier_phase2_deg, mass[k] * mass[k] / mass2[k], b.r_c, pts);
    if (b.count_supersonic > 0)
      phase_point(b.fourier_a2_supersonic, b.fourier_phase2_supersonic_deg, mass_s[k] * mass_s[k] / mass2_s[k],
                  b.r_c, pts_s);
  }
  for (double* v : {&t.alpha_eff, &t.alpha_steady, &t.alpha_reynolds, &t.alpha_av_estimate, &t.alpha_av_linear,
                    &t.alpha_av_beta, &t.aspect_ratio, &t.fourier_a2})
    *v = wsum > 0 ? *v / wsum : nan;
  t.fourier_a2_supersonic = wsum_s > 0 ? t.fourier_a2_supersonic / wsum_s : nan;
  t.pitch = fit_pitch(pts);
  t.pitch_supersonic = fit_pitch(pts_s);
}

}  // namespace sphdisc::observe
