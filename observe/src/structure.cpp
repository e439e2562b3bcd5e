// Disc-structure measurements. Definitions: structure.hpp and
// docs/structure.md.
#include "sphdisc/observe/structure.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sphdisc/error.hpp"
#include "sphdisc/roche.hpp"

namespace sphdisc::observe {

const char* to_string(ParticleClass c) {
  switch (c) {
    case ParticleClass::kDisc: return "disc";
    case ParticleClass::kStream: return "stream";
    case ParticleClass::kHalo: return "halo";
  }
  return "?";
}

ParticleMeasures measure_particles(const Snapshot& s, const StructureOptions& o) {
  const std::size_t n = s.size();
  const Binary b{s.q};
  const double m1 = b.m1();
  const double omega = s.frame_omega;
  ParticleMeasures pm;
  pm.cls.resize(n);
  pm.inside_lobe.resize(n);
  for (auto* v : {&pm.r_xy, &pm.phi, &pm.latitude, &pm.v_r, &pm.v_phi, &pm.sound_speed, &pm.mach_r,
                  &pm.mach_t, &pm.j, &pm.energy, &pm.eccentricity, &pm.temperature_K})
    v->resize(n);

  // Independent per particle; the lobe test (a root find for L1 each call) is the
  // costly part, hence the parallel loop.
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < static_cast<std::ptrdiff_t>(n); ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const Vec3 r(s.x[i], s.y[i], s.z[i]);
    // Inertial velocity about the primary: the primary sits at the origin of the
    // rotating frame, so v' = v_rot + Omega e_z x r (docs/conventions.md "Frame").
    const Vec3 v = inertial_velocity(r, Vec3(s.vx[i], s.vy[i], s.vz[i]), omega, 0.0);
    const double rxy = std::hypot(s.x[i], s.y[i]);
    const double rr = r.norm();
    pm.r_xy[i] = rxy;
    double phi = std::atan2(s.y[i], s.x[i]);
    if (phi < 0) phi += 2 * std::numbers::pi;
    pm.phi[i] = phi;
    pm.latitude[i] = std::atan2(std::abs(s.z[i]), rxy);
    if (rxy > 0) {
      pm.v_r[i] = (s.x[i] * v.x() + s.y[i] * v.y()) / rxy;
      pm.v_phi[i] = (s.x[i] * v.y() - s.y[i] * v.x()) / rxy;
    } else {
      pm.v_r[i] = pm.v_phi[i] = 0;  // on the axis: no cylindrical direction
    }
    // Adiabatic sound speed (docs/conventions.md "Units"; Eq. 4 with p = (gamma-1) rho u).
    const double cs = std::sqrt(s.gamma * (s.gamma - 1.0) * s.internal_energy[i]);
    pm.sound_speed[i] = cs;
    pm.mach_r[i] = pm.v_r[i] / cs;
    pm.mach_t[i] = pm.v_phi[i] / cs;
    pm.j[i] = s.x[i] * v.y() - s.y[i] * v.x();  // = r_xy v'_phi
    const double v2 = v.squaredNorm();
    pm.energy[i] = 0.5 * v2 - (rr > 0 ? m1 / rr : std::numeric_limits<double>::infinity());
    // Osculating eccentricity vector e = ((v^2 - M1/r) r - (r.v) v) / M1.
    double ecc = std::numeric_limits<double>::infinity();
    if (rr > 0) {
      const Vec3 e = ((v2 - m1 / rr) * r - r.dot(v) * v) / m1;
      ecc = e.norm();
    }
    pm.eccentricity[i] = ecc;
    pm.temperature_K[i] = s.temperature_K(i);
    const bool inside = b.inside_primary_lobe(r);
    pm.inside_lobe[i] = inside ? 1 : 0;
    ParticleClass c;
    if (inside && pm.energy[i] < 0 && ecc < o.max_eccentricity)
      c = ParticleClass::kDisc;
    else if (inside && r.dot(v) <= 0)
      c = ParticleClass::kStream;  // falling in on an eccentric or unbound orbit
    else
      c = ParticleClass::kHalo;
    pm.cls[i] = c;
  }
  return pm;
}

double eq23_printed(double q, double alpha_ss) {
  return 0.1 * alpha_ss + 0.0062 * q * q * q - 0.0227 * q * q - 0.0769 * q + 0.2933;
}

double eq23_cubic(double q) { return -0.00622 * q * q * q + 0.05822 * q * q - 0.17644 * q + 0.32444; }

double weighted_quantile(std::vector<std::pair<double, double>> vm, double f) {
  if (vm.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(vm.begin(), vm.end());
  double total = 0;
  for (const auto& p : vm) total += p.second;
  const double target = f * total;
  double cum = 0;
  for (const auto& p : vm) {
    cum += p.second;
    // A relative slack so that f = k/N of N equal masses picks sample k, not k+1,
    // despite rounding in the running sum.
    if (cum >= target * (1 - 1e-12)) return p.first;
  }
  return vm.back().first;
}

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y) {
  PowerLawFit fit;
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] > 0 && y[i] > 0) {
      lx.push_back(std::log10(x[i]));
      ly.push_back(std::log10(y[i]));
    }
  fit.n = lx.size();
  if (fit.n < 2) return fit;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < fit.n; ++i) {
    mx += lx[i];
    my += ly[i];
  }
  mx /= fit.n;
  my /= fit.n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < fit.n; ++i) {
    sxx += (lx[i] - mx) * (lx[i] - mx);
    sxy += (lx[i] - mx) * (ly[i] - my);
  }
  if (!(sxx > 0)) return fit;  // all at one radius: no slope
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  if (fit.n > 2) {
    double ssr = 0;
    for (std::size_t i = 0; i < fit.n; ++i) {
      const double d = ly[i] - fit.intercept - fit.slope * lx[i];
      ssr += d * d;
    }
    fit.slope_stderr = std::sqrt(ssr / (fit.n - 2) / sxx);
  }
  return fit;
}

std::vector<MachSelection> radial_mach_selections() {
  // Fig. 2: the supersonic radial flux; Fig. 3: four subsonic bands of |M_r|.
  return {{"supersonic", 1.0, std::numeric_limits<double>::infinity()},
          {"0.00-0.25", 0.0, 0.25},
          {"0.25-0.50", 0.25, 0.5},
          {"0.50-0.75", 0.5, 0.75},
          {"0.75-1.00", 0.75, 1.0}};
}

std::size_t radial_mach_selection_index(double m) {
  if (m > 1.0) return 0;
  if (m < 0.25) return 1;
  if (m < 0.5) return 2;
  if (m < 0.75) return 3;
  return 4;  // 0.75 <= |M_r| <= 1
}

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
}

StructureResult measure_structure(const Snapshot& s, const ParticleMeasures& pm,
                                  const StructureOptions& o) {
  if (!(o.profile_dr > 0) || !(o.profile_rmax > 0))
    throw InputError("structure options: profile bin width and outer radius must be > 0");
  if (o.azimuth_bins < 1 || o.shells < 1 || !(o.shell_dr > 0))
    throw InputError("structure options: azimuth bins, shells and shell width must be > 0");
  if (!(o.enclosed_fraction > 0 && o.enclosed_fraction <= 1) ||
      !(o.spread_fraction > 0 && o.spread_fraction <= 1))
    throw InputError("structure options: fractions must lie in (0, 1]");

  StructureResult r;
  r.source = s.source;
  r.time = s.time;
  r.q = s.q;
  r.gamma = s.gamma;
  r.alpha_ss = o.alpha_ss;
  r.unit_mass_g = s.unit_mass_g;
  r.unit_length_cm = s.unit_length_cm;
  r.enclosed_fraction = o.enclosed_fraction;
  r.spread_fraction = o.spread_fraction;
  r.n_total = s.size();
  r.selections = radial_mach_selections();

  // The loops below are cheap O(N) sums; they are serial so that the summation
  // order, and so every CSV, is the same from run to run whatever the thread count.
  std::vector<std::size_t> disc;
  for (std::size_t i = 0; i < s.size(); ++i) {
    r.mass_total += s.mass[i];
    switch (pm.cls[i]) {
      case ParticleClass::kDisc:
        ++r.n_disc;
        r.mass_disc += s.mass[i];
        disc.push_back(i);
        break;
      case ParticleClass::kStream:
        ++r.n_stream;
        r.mass_stream += s.mass[i];
        break;
      case ParticleClass::kHalo:
        ++r.n_halo;
        r.mass_halo += s.mass[i];
        break;
    }
    auto& sel = r.selections[radial_mach_selection_index(std::abs(pm.mach_r[i]))];
    ++sel.count_all;
    if (pm.cls[i] == ParticleClass::kDisc) ++sel.count_disc;
  }

  r.r_eq23_printed = eq23_printed(s.q, o.alpha_ss);
  r.r_eq23_cubic = eq23_cubic(s.q);
  r.r_eq23_cubic_alpha = eq23_cubic(s.q) + 0.1 * o.alpha_ss;

  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (disc.empty()) {
    r.r_mean = r.r_median = r.r_enclosing = nan;
    r.latitude_quantile_deg = r.opening_angle_deg = r.latitude_rms_deg = r.scale_height_ratio = nan;
    r.mach_t_mean = r.mach_r_rms = r.temperature_mean_K = nan;
  } else {
    // Disc radius: mass-weighted mean r_xy, and the radii enclosing 50% and
    // enclosed_fraction of the disc mass.
    std::vector<std::pair<double, double>> rm, lm;
    double sum_mr = 0, sum_mlat2 = 0, sum_mzr2 = 0, sum_mt = 0, sum_mr2 = 0, sum_T = 0;
    for (auto i : disc) {
      const double m = s.mass[i];
      rm.emplace_back(pm.r_xy[i], m);
      lm.emplace_back(pm.latitude[i], m);
      sum_mr += m * pm.r_xy[i];
      sum_mlat2 += m * pm.latitude[i] * pm.latitude[i];
      const double zr = pm.r_xy[i] > 0 ? s.z[i] / pm.r_xy[i] : 0.0;
      sum_mzr2 += m * zr * zr;
      sum_mt += m * pm.mach_t[i];
      sum_mr2 += m * pm.mach_r[i] * pm.mach_r[i];
      sum_T += m * pm.temperature_K[i];
    }
    const double md = r.mass_disc;
    r.r_mean = sum_mr / md;
    r.r_median = weighted_quantile(rm, 0.5);
    r.r_enclosing = weighted_quantile(rm, o.enclosed_fraction);
    // Fig. 4: latitude seen from the primary in the r_xy-Z plane.
    r.latitude_quantile_deg = weighted_quantile(lm, o.spread_fraction) * kDeg;
    r.opening_angle_deg = 2 * r.latitude_quantile_deg;
    r.latitude_rms_deg = std::sqrt(sum_mlat2 / md) * kDeg;
    r.scale_height_ratio = std::sqrt(sum_mzr2 / md);
    r.mach_t_mean = sum_mt / md;
    r.mach_r_rms = std::sqrt(sum_mr2 / md);
    r.temperature_mean_K = sum_T / md;
  }

  // Radial profiles of J and T (Fig. 5), disc particles, bins in r_xy.
  const auto nb = static_cast<std::size_t>(std::ceil(o.profile_rmax / o.profile_dr - 1e-9));
  r.profile.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    auto& pb = r.profile[k];
    pb.r_lo = k * o.profile_dr;
    pb.r_hi = std::min((k + 1) * o.profile_dr, o.profile_rmax);
    pb.temperature_min = std::numeric_limits<double>::infinity();
    pb.temperature_max = -std::numeric_limits<double>::infinity();
  }
  auto bin_of = [&](double rxy) -> std::ptrdiff_t {
    if (rxy > o.profile_rmax) return -1;
    auto k = static_cast<std::size_t>(rxy / o.profile_dr);
    return static_cast<std::ptrdiff_t>(std::min(k, nb - 1));
  };
  for (auto i : disc) {
    const auto k = bin_of(pm.r_xy[i]);
    if (k < 0) continue;
    auto& pb = r.profile[k];
    const double m = s.mass[i];
    ++pb.count;
    pb.mass += m;
    pb.r_mean += m * pm.r_xy[i];
    pb.j_mean += m * pm.j[i];
    pb.temperature_mean += m * pm.temperature_K[i];
    pb.mach_t_mean += m * pm.mach_t[i];
    pb.temperature_min = std::min(pb.temperature_min, pm.temperature_K[i]);
    pb.temperature_max = std::max(pb.temperature_max, pm.temperature_K[i]);
  }
  for (auto& pb : r.profile) {
    pb.surface_density = pb.mass / (std::numbers::pi * (pb.r_hi * pb.r_hi - pb.r_lo * pb.r_lo));
    if (pb.count == 0) {
      pb.r_mean = pb.j_mean = pb.temperature_mean = pb.mach_t_mean = nan;
      pb.j_std = pb.temperature_std = pb.temperature_min = pb.temperature_max = nan;
      continue;
    }
    pb.r_mean /= pb.mass;
    pb.j_mean /= pb.mass;
    pb.temperature_mean /= pb.mass;
    pb.mach_t_mean /= pb.mass;
  }
  for (auto i : disc) {  // second pass: spreads about the bin means
    const auto k = bin_of(pm.r_xy[i]);
    if (k < 0) continue;
    auto& pb = r.profile[k];
    const double dj = pm.j[i] - pb.j_mean, dt = pm.temperature_K[i] - pb.temperature_mean;
    pb.j_std += s.mass[i] * dj * dj;
    pb.temperature_std += s.mass[i] * dt * dt;
  }
  for (auto& pb : r.profile)
    if (pb.count > 0) {
      pb.j_std = std::sqrt(pb.j_std / pb.mass);
      pb.temperature_std = std::sqrt(pb.temperature_std / pb.mass);
    }

  // Slopes of log J and log T against log r_xy: a least-squares line through the
  // disc particles themselves (not bin means, whose averaging would bias a power law).
  {
    std::vector<double> x, yj, xt, yt;
    for (auto i : disc) {
      if (pm.r_xy[i] < o.fit_rmin || pm.r_xy[i] > o.fit_rmax) continue;
      x.push_back(pm.r_xy[i]);
      yj.push_back(pm.j[i]);  // J <= 0 (retrograde) is skipped by the log fit
      xt.push_back(pm.r_xy[i]);
      yt.push_back(pm.temperature_K[i]);
    }
    r.j_fit = fit_power_law(x, yj);
    r.temperature_fit = fit_power_law(xt, yt);
  }

  // Fig. 9: M_t binned in azimuth in six radial shells.
  const int na = o.azimuth_bins;
  r.shells.resize(o.shells);
  r.azimuth.resize(static_cast<std::size_t>(o.shells) * na);
  for (int sh = 0; sh < o.shells; ++sh) {
    r.shells[sh].r_lo = sh * o.shell_dr;
    r.shells[sh].r_hi = (sh + 1) * o.shell_dr;
    r.shells[sh].mach_t_min = nan;
    r.shells[sh].mach_t_max = nan;
    for (int a = 0; a < na; ++a) {
      auto& ab = r.azimuth[sh * na + a];
      ab.shell = sh;
      ab.r_lo = r.shells[sh].r_lo;
      ab.r_hi = r.shells[sh].r_hi;
      ab.phi_lo_deg = 360.0 * a / na;
      ab.phi_hi_deg = 360.0 * (a + 1) / na;
      ab.mach_t_min = std::numeric_limits<double>::infinity();
      ab.mach_t_max = -std::numeric_limits<double>::infinity();
    }
  }
  std::vector<double> shell_mass(o.shells, 0.0);
  auto shell_of = [&](double rxy) -> int {
    // [lo, hi) except that the outermost shell includes its outer radius (Fig. 9:
    // "0.25 <= r <= 0.30").
    const double rmax = o.shells * o.shell_dr;
    if (rxy > rmax) return -1;
    return std::min(static_cast<int>(rxy / o.shell_dr), o.shells - 1);
  };
  auto az_of = [&](double phi) {
    return std::min(static_cast<int>(phi / (2 * std::numbers::pi) * na), na - 1);
  };
  for (auto i : disc) {
    const int sh = shell_of(pm.r_xy[i]);
    if (sh < 0) continue;
    auto& ab = r.azimuth[sh * na + az_of(pm.phi[i])];
    const double mt = pm.mach_t[i];
    ++ab.count;
    ab.mach_t_mean += mt;
    ab.mach_t_min = std::min(ab.mach_t_min, mt);
    ab.mach_t_max = std::max(ab.mach_t_max, mt);
    auto& ss = r.shells[sh];
    ++ss.count;
    ss.mach_t_mean += s.mass[i] * mt;
    shell_mass[sh] += s.mass[i];
    ss.mach_t_min = ss.count == 1 ? mt : std::min(ss.mach_t_min, mt);
    ss.mach_t_max = ss.count == 1 ? mt : std::max(ss.mach_t_max, mt);
  }
  // Per-bin means are particle means (Fig. 9 plots particles, all of one mass in
  // the paper); the shell means are mass-weighted like the other disc averages.
  for (auto& ab : r.azimuth) {
    if (ab.count == 0) {
      ab.mach_t_mean = ab.mach_t_std = ab.mach_t_min = ab.mach_t_max = nan;
      continue;
    }
    ab.mach_t_mean /= ab.count;
  }
  for (auto i : disc) {
    const int sh = shell_of(pm.r_xy[i]);
    if (sh < 0) continue;
    auto& ab = r.azimuth[sh * na + az_of(pm.phi[i])];
    const double d = pm.mach_t[i] - ab.mach_t_mean;
    ab.mach_t_std += d * d;
  }
  for (auto& ab : r.azimuth)
    if (ab.count > 0) ab.mach_t_std = std::sqrt(ab.mach_t_std / ab.count);
  for (int sh = 0; sh < o.shells; ++sh)
    r.shells[sh].mach_t_mean = r.shells[sh].count ? r.shells[sh].mach_t_mean / shell_mass[sh] : nan;
  measure_transport(s, pm, o, r);  // effective alpha and spiral arms (structure_transport.cpp)
  return r;
}

}  // namespace sphdisc::observe
