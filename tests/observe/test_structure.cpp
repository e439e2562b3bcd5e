// Disc-structure measurements on constructed snapshots whose answers are known
// (a Keplerian ring, a thin disc of known thickness, a uniform-temperature
// disc), plus a disc with a stream and a halo for the classification.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "common/scratch.hpp"
#include "observe/snapshot_fixture.hpp"
#include "observe/structure_builders.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/structure.hpp"

using namespace sphdisc;
using namespace sphdisc::observe;
using sphdisc::test::SnapshotBuilder;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180.0 / kPi;

// Keplerian annulus: K radii r_k = r_in + (r_out - r_in)(k + 1/2)/K, each with A
// particles at the centres of A equal azimuth sectors, z = 0, all of one mass.
SnapshotBuilder kepler_annulus(double r_in, double r_out, int K, int A, double T_K) {
  SnapshotBuilder b;
  const double u = b.u_of_temperature(T_K);
  for (int k = 0; k < K; ++k)
    for (int a = 0; a < A; ++a)
      b.add_kepler(r_in + (r_out - r_in) * (k + 0.5) / K, 2 * kPi * (a + 0.5) / A, 0.0, u);
  return b;
}
}  // namespace

TEST(Structure, Eq23AsPrintedAndTheCubic) {
  // Eq. 23 as printed reproduces the paper's points for q = 0.5, 1, 5 to its
  // 2-decimal rounding but gives 0.056 at q = 2.5 (docs/conventions.md).
  EXPECT_NEAR(eq23_printed(0.5, 0), 0.25, 0.005);
  EXPECT_NEAR(eq23_printed(1.0, 0), 0.20, 0.005);
  EXPECT_NEAR(eq23_printed(5.0, 0), 0.12, 0.005);
  EXPECT_NEAR(eq23_printed(2.5, 0), 0.056, 0.001);
  EXPECT_DOUBLE_EQ(eq23_printed(1.0, 1.0) - eq23_printed(1.0, 0.0), 0.1);
  // The cubic passes through all four points; its coefficients are rounded to
  // 1e-5, so the error is at most 0.5e-5 (1 + q + q^2 + q^3).
  const double pts[4][2] = {{0.5, 0.25}, {1.0, 0.20}, {2.5, 0.15}, {5.0, 0.12}};
  for (const auto& p : pts) {
    const double q = p[0];
    EXPECT_NEAR(eq23_cubic(q), p[1], 0.5e-5 * (1 + q + q * q + q * q * q) + 1e-9) << "q = " << q;
  }
}

TEST(Structure, WeightedQuantileAndPowerLawFit) {
  std::vector<std::pair<double, double>> v;
  for (int i = 0; i < 10; ++i) v.emplace_back(9 - i, 1.0);  // 0..9, unsorted
  EXPECT_EQ(weighted_quantile(v, 0.9), 8.0);   // 9 of 10 masses lie at or below 8
  EXPECT_EQ(weighted_quantile(v, 0.5), 4.0);
  EXPECT_EQ(weighted_quantile(v, 1.0), 9.0);
  v.emplace_back(100.0, 10.0);  // a heavy outlier carries half the mass
  EXPECT_EQ(weighted_quantile(v, 0.51), 100.0);
  std::vector<double> x, y;
  for (int i = 1; i <= 20; ++i) {
    x.push_back(0.01 * i);
    y.push_back(3.0 * std::pow(0.01 * i, 1.75));
  }
  const auto f = fit_power_law(x, y);
  EXPECT_EQ(f.n, 20u);
  EXPECT_NEAR(f.slope, 1.75, 1e-12);
  EXPECT_NEAR(f.intercept, std::log10(3.0), 1e-12);
  EXPECT_NEAR(f.slope_stderr, 0.0, 1e-10);
}

TEST(Structure, RadialMachSelectionBoundaries) {
  // Fig. 3 bands [lo, hi), the last one closed at 1; Fig. 2: |M_r| > 1.
  EXPECT_EQ(radial_mach_selection_index(0.0), 1u);
  EXPECT_EQ(radial_mach_selection_index(0.2499), 1u);
  EXPECT_EQ(radial_mach_selection_index(0.25), 2u);
  EXPECT_EQ(radial_mach_selection_index(0.5), 3u);
  EXPECT_EQ(radial_mach_selection_index(0.75), 4u);
  EXPECT_EQ(radial_mach_selection_index(1.0), 4u);
  EXPECT_EQ(radial_mach_selection_index(1.0000001), 0u);
  EXPECT_EQ(radial_mach_selections()[0].name, "supersonic");
}

TEST(Structure, KeplerianRing) {
  // Annulus 0.10-0.30 (inside the q = 1 lobe everywhere: its nearest edge is L1
  // at 0.5 and the back of the lobe is beyond 0.35), T = 1e5 K.
  const int K = 200, A = 36;
  auto b = kepler_annulus(0.10, 0.30, K, A, 1e5);
  const auto& s = b.s;
  const auto pm = measure_particles(s);
  const auto r = measure_structure(s, pm);
  ASSERT_EQ(r.n_total, static_cast<std::size_t>(K * A));
  EXPECT_EQ(r.n_disc, r.n_total);
  EXPECT_EQ(r.n_stream + r.n_halo, 0u);

  // Exact circular orbits: e = 0, M_r = 0, M_t = v_K / c_s, J = sqrt(M1 r), all to
  // round-off (values O(1-100), relative 1e-12 leaves ~1e4 ulp of slack).
  const double cs = std::sqrt(1.01 * 0.01 * b.u_of_temperature(1e5));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double rxy = pm.r_xy[i], vk = std::sqrt(b.m1() / rxy);
    EXPECT_NEAR(pm.eccentricity[i], 0.0, 1e-12);
    EXPECT_NEAR(pm.mach_r[i], 0.0, 1e-12);
    EXPECT_NEAR(pm.mach_t[i], vk / cs, 1e-12 * vk / cs);
    EXPECT_NEAR(pm.j[i], std::sqrt(b.m1() * rxy), 1e-12);
    EXPECT_NEAR(pm.temperature_K[i], 1e5, 1e-7);
  }
  // J proportional to r^(1/2): the least-squares slope is 1/2 to round-off in log10.
  EXPECT_EQ(r.j_fit.n, s.size());
  EXPECT_NEAR(r.j_fit.slope, 0.5, 1e-10);
  EXPECT_NEAR(r.j_fit.intercept, 0.5 * std::log10(b.m1()), 1e-10);

  // Radii: equal masses on radii symmetric about 0.2, so the mean is 0.2; the
  // 50% and 90% radii are the radii k = K/2 - 1 and ceil(0.9 K) - 1 (the smallest
  // radius with at least that fraction of the mass at or inside it).
  EXPECT_NEAR(r.r_mean, 0.20, 1e-12);
  EXPECT_NEAR(r.r_median, 0.10 + 0.20 * (K / 2 - 1 + 0.5) / K, 1e-12);
  EXPECT_NEAR(r.r_enclosing, 0.10 + 0.20 * (179 + 0.5) / K, 1e-12);
  EXPECT_NEAR(r.r_eq23_printed, 0.1999, 1e-12);  // q = 1, alpha_ss = 0
  EXPECT_NEAR(r.r_eq23_cubic, 0.2, 1e-12);

  // A flat ring has no latitudinal spread.
  EXPECT_EQ(r.opening_angle_deg, 0.0);
  EXPECT_EQ(r.scale_height_ratio, 0.0);

  // Every particle is radially at rest: all in the 0-0.25 band, none supersonic.
  EXPECT_EQ(r.selections[0].count_all, 0u);
  EXPECT_EQ(r.selections[1].count_all, s.size());
  EXPECT_EQ(r.selections[1].count_disc, s.size());

  // Fig. 9 shells: 0-0.05 and 0.05-0.10 are empty; in the others every azimuth bin
  // (36, one particle column at each sector centre) holds that shell's radii, and
  // its mean M_t is the mean of v_K(r_k) / c_s over them.
  ASSERT_EQ(r.shells.size(), 6u);
  EXPECT_EQ(r.shells[0].count + r.shells[1].count, 0u);
  std::size_t in_shells = 0;
  for (int sh = 2; sh < 6; ++sh) {
    double sum = 0;
    int n = 0;
    for (int k = 0; k < K; ++k) {
      const double rk = 0.10 + 0.20 * (k + 0.5) / K;
      if (rk >= 0.05 * sh && (rk < 0.05 * (sh + 1) || (sh == 5 && rk <= 0.30))) {
        sum += std::sqrt(b.m1() / rk) / cs;
        ++n;
      }
    }
    EXPECT_EQ(r.shells[sh].count, static_cast<std::size_t>(n * A));
    in_shells += r.shells[sh].count;
    for (int a = 0; a < 36; ++a) {
      const auto& ab = r.azimuth[sh * 36 + a];
      EXPECT_EQ(ab.count, static_cast<std::size_t>(n));
      EXPECT_NEAR(ab.mach_t_mean, sum / n, 1e-12 * sum / n);
    }
  }
  EXPECT_EQ(in_shells, s.size());

  // Profile bins of 0.01: each holds 10 radii; its J is the mean of sqrt(M1 r_k).
  for (const auto& pb : r.profile) {
    if (pb.r_hi <= 0.10 + 1e-12 || pb.r_lo >= 0.30 - 1e-12) {
      EXPECT_EQ(pb.count, 0u) << pb.r_lo;
      continue;
    }
    double sj = 0;
    int n = 0;
    for (int k = 0; k < K; ++k) {
      const double rk = 0.10 + 0.20 * (k + 0.5) / K;
      if (rk >= pb.r_lo && rk < pb.r_hi) {
        sj += std::sqrt(b.m1() * rk);
        ++n;
      }
    }
    EXPECT_EQ(pb.count, static_cast<std::size_t>(n * A)) << pb.r_lo;
    EXPECT_NEAR(pb.j_mean, sj / n, 1e-12);
  }
  EXPECT_NEAR(r.disc_mass_g(), K * A * 1e-6 * b.units.gas_mass_g(), 1e-9 * r.disc_mass_g());
}

TEST(Structure, AzimuthalMachInOneShell) {
  // A ring at r = 0.225 (Fig. 9 shell 0.20-0.25) whose sound speed varies with
  // azimuth so that M_t(phi) = 10 + 5 cos(phi): each 10-degree bin's mean is the
  // value at its centre, to round-off.
  SnapshotBuilder b;
  const double r0 = 0.225, vk = std::sqrt(b.m1() / r0);
  for (int a = 0; a < 36; ++a)
    for (int rep = 0; rep < 3; ++rep) {
      const double phi = 2 * kPi * (a + 0.5) / 36;
      const double mt = 10 + 5 * std::cos(phi), cs = vk / mt;
      b.add_kepler(r0, phi, 0.0, cs * cs / (1.01 * 0.01));
    }
  const auto pm = measure_particles(b.s);
  const auto r = measure_structure(b.s, pm);
  for (int a = 0; a < 36; ++a) {
    const auto& ab = r.azimuth[4 * 36 + a];
    EXPECT_EQ(ab.count, 3u);
    EXPECT_NEAR(ab.mach_t_mean, 10 + 5 * std::cos(2 * kPi * (a + 0.5) / 36), 1e-10);
    EXPECT_NEAR(ab.mach_t_std, 0.0, 1e-10);
    EXPECT_NEAR(ab.phi_lo_deg, 10.0 * a, 1e-12);
  }
  // Shell mean of 10 + 5 cos over equally spaced centres is exactly 10.
  EXPECT_NEAR(r.shells[4].mach_t_mean, 10.0, 1e-10);
  EXPECT_NEAR(r.shells[4].mach_t_min, 10 + 5 * std::cos(2 * kPi * 17.5 / 36), 1e-10);
  EXPECT_NEAR(r.shells[4].mach_t_max, 10 + 5 * std::cos(2 * kPi * 0.5 / 36), 1e-10);
}

TEST(Structure, ThinDiscOfKnownThickness) {
  // Gaussian vertical structure z = (H/r) r_xy g, g ~ N(0, 1), H/r = 0.05 at every
  // radius, sampled at the quantiles g_j = Phi^-1((j + 1/2)/N). Latitude
  // atan(|z|/r_xy) = atan(0.05 |g|), so theta_90 = atan(0.05 Phi^-1(0.95)) = 4.7016 deg.
  const double hr = 0.05;
  const int N = 2000;
  SnapshotBuilder b;
  const double u = b.u_of_temperature(1e5);
  std::vector<double> g(N);
  for (int j = 0; j < N; ++j) g[j] = sphdisc::test::normal_quantile((j + 0.5) / N);
  for (int k = 0; k < 5; ++k) {
    const double rxy = 0.1 + 0.03 * k;
    for (int j = 0; j < N; ++j) b.add_kepler(rxy, 2 * kPi * ((j * 37) % N + 0.5) / N, hr * rxy * g[j], u);
  }
  const auto pm = measure_particles(b.s);
  const auto r = measure_structure(b.s, pm);
  EXPECT_EQ(r.n_disc, r.n_total);  // e = (1 - cos theta)/cos theta < 0.02 here
  const double exact = std::atan(hr * sphdisc::test::normal_quantile(0.95)) * kDeg;
  // Sampling at quantiles: the empirical 90% point of |g| is Phi^-1(0.95 - 0.5/N),
  // lower by 0.5/(N phi(1.645)) in g, i.e. 0.0069 deg here. Allow 1.5 times that.
  const double phi95 = std::exp(-0.5 * 1.6448536 * 1.6448536) / std::sqrt(2 * kPi);
  const double tol = 1.5 * hr * (0.5 / N) / phi95 * kDeg;
  EXPECT_NEAR(r.latitude_quantile_deg, exact, tol);
  EXPECT_NEAR(r.opening_angle_deg, 2 * exact, 2 * tol);
  // rms z / r_xy = H/r times the rms of the quantile sample (0.99967 for N = 2000).
  EXPECT_NEAR(r.scale_height_ratio, hr, 1e-3 * hr);
  EXPECT_NEAR(r.latitude_rms_deg, std::atan(hr) * kDeg, 0.01 * std::atan(hr) * kDeg);
  // Radii are unaffected by the thickness.
  EXPECT_NEAR(r.r_mean, 0.16, 1e-12);
}

TEST(Structure, UniformTemperatureDisc) {
  // A thick, radially extended disc at one temperature: the profile is flat, every
  // bin's mean is T and its spread 0, the log T slope 0. T in K from u follows
  // docs/conventions.md's T0 = 3.216e5 K for gamma = 1.01.
  const double T = 2.5e4;
  SnapshotBuilder b;
  const double u = b.u_of_temperature(T);
  EXPECT_NEAR(u * 3.216e5, T, 1e-3 * T);
  for (int k = 0; k < 60; ++k)
    for (int a = 0; a < 24; ++a) {
      const double rxy = 0.03 + 0.005 * k;
      b.add_kepler(rxy, 2 * kPi * a / 24 + 0.1 * k, 0.08 * rxy * std::sin(1.7 * a + k), u, 1e-6 * (1 + k % 3));
    }
  const auto pm = measure_particles(b.s);
  const auto r = measure_structure(b.s, pm);
  EXPECT_EQ(r.n_disc, r.n_total);
  std::size_t filled = 0;
  for (const auto& pb : r.profile) {
    if (pb.count == 0) continue;
    ++filled;
    EXPECT_NEAR(pb.temperature_mean, T, 1e-10 * T);
    EXPECT_NEAR(pb.temperature_std, 0.0, 1e-7 * T);
    EXPECT_NEAR(pb.temperature_min, T, 1e-10 * T);
    EXPECT_NEAR(pb.temperature_max, T, 1e-10 * T);
  }
  EXPECT_GE(filled, 29u);
  EXPECT_NEAR(r.temperature_fit.slope, 0.0, 1e-10);
  EXPECT_NEAR(r.temperature_mean_K, T, 1e-10 * T);
  // Velocities are sqrt(M1 / r_xy) about the z axis whatever the height, so
  // J = sqrt(M1 r_xy) and the J slope stays 1/2 despite the thickness.
  EXPECT_NEAR(r.j_fit.slope, 0.5, 1e-10);
}

TEST(Structure, DiscStreamAndHaloClassification) {
  SnapshotBuilder b;
  const double u = b.u_of_temperature(1e4);
  const double xl1 = Binary{1.0}.l1();
  // 720 disc particles on a Keplerian annulus.
  for (int k = 0; k < 20; ++k)
    for (int a = 0; a < 36; ++a) b.add_kepler(0.1 + 0.01 * k, 2 * kPi * a / 36, 0.0, u);
  // 30 particles of an unbound stream falling from L1 at 2 v0 (E > 0).
  for (int k = 0; k < 30; ++k) b.add_rot(Vec3(0.30 + 0.005 * k, 0.002 * (k % 3 - 1), 0), Vec3(-2.0, 0, 0), u);
  // 20 particles of the paper's stream, bound to the primary but on an eccentric
  // orbit: v_inj = 130 km/s = 0.2523 v0 away from L1 (e = 0.8-0.95 here).
  for (int k = 0; k < 20; ++k) b.add_rot(Vec3(0.30 + 0.0075 * k, 0, 0), Vec3(-0.2523, 0, 0), u);
  // Halo: 10 beyond the back of the lobe, 5 past L1, 6 outflowing unbound inside the lobe.
  for (int k = 0; k < 10; ++k) b.add_kepler(0.5 + 0.005 * k, kPi, 0.0, u);
  for (int k = 0; k < 5; ++k) b.add_rot(Vec3(xl1 + 0.05 + 0.01 * k, 0, 0), Vec3(0, 0, 0), u);
  for (int k = 0; k < 6; ++k) b.add(Vec3(0, 0.15 + 0.01 * k, 0), Vec3(0, 3.0, 0), u);

  const auto pm = measure_particles(b.s);
  const auto r = measure_structure(b.s, pm);
  EXPECT_EQ(r.n_disc, 720u);
  EXPECT_EQ(r.n_stream, 50u);
  EXPECT_EQ(r.n_halo, 21u);
  for (std::size_t i = 720; i < 770; ++i) EXPECT_EQ(pm.inside_lobe[i], 1) << i;
  for (std::size_t i = 750; i < 770; ++i) {
    EXPECT_LT(pm.energy[i], 0.0) << i;        // the paper's stream is bound ...
    EXPECT_GT(pm.eccentricity[i], 0.75) << i;  // ... but far from circular
  }
  for (std::size_t i = 770; i < 785; ++i) EXPECT_EQ(pm.inside_lobe[i], 0) << i;
  // The disc's radius and mass ignore the stream and the halo.
  EXPECT_NEAR(r.r_mean, 0.195, 1e-12);
  EXPECT_NEAR(r.mass_disc, 720e-6, 1e-15);
  EXPECT_NEAR(r.mass_total, 791e-6, 1e-15);
  // With max_eccentricity = 1 the criterion is "bound and inside the lobe": the
  // bound stream joins the disc, the unbound one does not.
  StructureOptions o;
  o.max_eccentricity = 1.0;
  const auto pm1 = measure_particles(b.s, o);
  const auto r1 = measure_structure(b.s, pm1, o);
  EXPECT_EQ(r1.n_disc, 740u);
  EXPECT_EQ(r1.n_stream, 30u);
  EXPECT_EQ(r1.n_halo, 21u);
  // The unbound stream falls at ~2 v0 >> c_s: supersonic (Fig. 2 selection).
  EXPECT_GE(r.selections[0].count_all, 30u);
  EXPECT_EQ(r.selections[0].count_disc, 0u);
}

TEST(Structure, RadialMachBands) {
  // Disc particles with prescribed radial inflow |M_r| = 0.1, 0.4, 0.6, 0.9, 1.5
  // (counts 5, 4, 3, 2, 1) on a Keplerian ring: each lands in its Fig. 3 band.
  SnapshotBuilder b;
  const double u = b.u_of_temperature(1e5), cs = std::sqrt(1.01 * 0.01 * u);
  const double mr[5] = {0.1, 0.4, 0.6, 0.9, 1.5};
  int idx = 0;
  for (int band = 0; band < 5; ++band)
    for (int c = 0; c < 5 - band; ++c, ++idx) {
      const double phi = 0.3 * idx, rxy = 0.15, vk = std::sqrt(b.m1() / rxy);
      const double vr = -mr[band] * cs;
      b.add(Vec3(rxy * std::cos(phi), rxy * std::sin(phi), 0),
            Vec3(vr * std::cos(phi) - vk * std::sin(phi), vr * std::sin(phi) + vk * std::cos(phi), 0), u);
    }
  const auto pm = measure_particles(b.s);
  for (std::size_t i = 0; i < b.s.size(); ++i) EXPECT_LT(pm.mach_r[i], 0.0);
  const auto r = measure_structure(b.s, pm);
  EXPECT_EQ(r.selections[1].count_all, 5u);  // 0.00-0.25
  EXPECT_EQ(r.selections[2].count_all, 4u);  // 0.25-0.50
  EXPECT_EQ(r.selections[3].count_all, 3u);  // 0.50-0.75
  EXPECT_EQ(r.selections[4].count_all, 2u);  // 0.75-1.00
  EXPECT_EQ(r.selections[0].count_all, 1u);  // supersonic
  EXPECT_NEAR(pm.mach_r[0], -0.1, 1e-9);
}

TEST(Structure, EmptyDiscGivesNaNNotACrash) {
  SnapshotBuilder b;
  b.add_rot(Vec3(0.8, 0, 0), Vec3(0, 0, 0), 1e-3);
  const auto pm = measure_particles(b.s);
  const auto r = measure_structure(b.s, pm);
  EXPECT_EQ(r.n_disc, 0u);
  EXPECT_TRUE(std::isnan(r.r_mean));
  EXPECT_TRUE(std::isnan(r.j_fit.slope));
}

namespace {
std::string temp_path(const std::string& name) { return ::test::scratch_path(name).string(); }
void write_text(const std::string& p, const std::string& t) { std::ofstream(p) << t; }
}  // namespace

TEST(Structure, DiagnosticsCsvByHeaderName) {
  const auto p = temp_path("diag.csv");
  // Columns in another order, with extra ones, a comment and a blank line.
  std::string t = "# written by a test\nstep,accretion_rate_g_s,time,extra,accretion_rate,accreted\n";
  const double dt = 0.5;
  for (int i = 0; i <= 40; ++i) {
    const double time = i * dt, rate = 10 + (i % 2);
    t += std::to_string(i) + "," + std::to_string(rate * 2e15) + "," + std::to_string(time) + ",x," +
         std::to_string(rate) + "," + std::to_string(10.5 * time) + "\n";
  }
  t += "\n";
  write_text(p, t);
  const auto h = read_diagnostics(p);
  ASSERT_EQ(h.time.size(), 41u);
  EXPECT_DOUBLE_EQ(h.time[3], 1.5);
  EXPECT_DOUBLE_EQ(h.accretion_rate[3], 11.0);
  EXPECT_DOUBLE_EQ(h.accretion_rate_g_s[3], 22e15);
  // Snapshot at t = 15.2: the row at 15.0 (i = 30); the mean over the last period
  // (rows with t >= 15 - 2 pi = 8.717, i.e. i = 18..30: 7 even, 6 odd) is 10 + 6/13.
  const auto a = summarise_accretion(h, 15.2);
  EXPECT_TRUE(a.present);
  EXPECT_DOUBLE_EQ(a.time, 15.0);
  EXPECT_DOUBLE_EQ(a.rate, 10.0);
  EXPECT_NEAR(a.mean_rate, 10 + 6.0 / 13, 1e-12);
  EXPECT_NEAR(a.mean_rate_g_s, (10 + 6.0 / 13) * 2e15, 1e3);
  EXPECT_DOUBLE_EQ(a.accreted, 157.5);
}

TEST(Structure, DiagnosticsCsvErrorsNameFileAndColumn) {
  const auto p = temp_path("bad.csv");
  write_text(p, "time,accreted,accretion_rate\n0,0,0\n");
  try {
    read_diagnostics(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("column accretion_rate_g_s"), std::string::npos) << e.what();
  }
  write_text(p, "time,accreted,accretion_rate,accretion_rate_g_s\n0,0,0,0\n1,2,abc,4\n");
  try {
    read_diagnostics(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: column accretion_rate: expected a number"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_diagnostics(temp_path("does-not-exist.csv")), InputError);
}

TEST(Structure, AlphaSsFromSnapshotParameters) {
  SnapshotBuilder b;
  b.add_kepler(0.2, 0, 0, 1e-3);
  const auto p1 = temp_path("alpha_num.h5"), p2 = temp_path("alpha_text.h5"), p3 = temp_path("alpha_none.h5");
  sphdisc::test::TestParameters num, text;
  num.numbers["viscosity.alpha_ss"] = 1.0;
  text.texts["viscosity.alpha_ss"] = " 0.25 ";
  text.texts["viscosity.law"] = "alpha";
  sphdisc::test::write_test_snapshot(p1, b.s, num);
  sphdisc::test::write_test_snapshot(p2, b.s, text);
  sphdisc::test::write_test_snapshot(p3, b.s);
  double a = -1;
  EXPECT_TRUE(read_snapshot_parameter(p1, "alpha_ss", a));
  EXPECT_EQ(a, 1.0);
  EXPECT_TRUE(read_snapshot_parameter(p2, "alpha_ss", a));
  EXPECT_EQ(a, 0.25);
  EXPECT_FALSE(read_snapshot_parameter(p3, "alpha_ss", a));
  std::string law;
  EXPECT_TRUE(read_snapshot_parameter_text(p2, "viscosity.law", law));
  EXPECT_EQ(law, "alpha");
  EXPECT_FALSE(read_snapshot_parameter(p2, "viscosity.law", a));  // text, not a number
  // The fixture round-trips through the library's reader.
  const auto s = read_snapshot(p1);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_DOUBLE_EQ(s.x[0], 0.2);
  EXPECT_DOUBLE_EQ(s.vy[0], b.s.vy[0]);
  EXPECT_DOUBLE_EQ(s.q, 1.0);
  EXPECT_DOUBLE_EQ(s.gamma, 1.01);
}
