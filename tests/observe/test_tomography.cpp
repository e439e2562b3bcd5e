// Doppler tomography (Marsh & Horne 1988): the projections are an adjoint pair,
// a point emitter makes the S-wave and comes back within a pixel, a Keplerian
// ring makes a circle about (0, -K1), and the model map of a constructed disc
// agrees with the back-projection of its own trailed spectra.
#include <gtest/gtest.h>

#include "sphdisc/observe/compare.hpp"

#include <cmath>
#include <random>

#include "observe_builders.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/tomography.hpp"

using namespace sphdisc;
using namespace sphdisc::observe;

namespace {
std::pair<int, int> peak(const DopplerMap& m) {
  int bx = 0, by = 0;
  for (int iy = 0; iy < m.grid.n; ++iy)
    for (int ix = 0; ix < m.grid.n; ++ix)
      if (m.at(ix, iy) > m.at(bx, by)) { bx = ix; by = iy; }
  return {bx, by};
}

// Pearson r, as the compare command computes it (tested in test_compare).
double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  return sphdisc::observe::pearson_correlation(a, b);
}

// Radius of the brightest annulus (one pixel wide) about (cx, cy).
double ring_radius(const DopplerMap& m, double cx, double cy) {
  const double px = m.grid.pixel_kms();
  std::vector<double> sum(m.grid.n, 0.0), cnt(m.grid.n, 0.0);
  for (int iy = 0; iy < m.grid.n; ++iy)
    for (int ix = 0; ix < m.grid.n; ++ix) {
      const double r = std::hypot(m.grid.centre(ix) - cx, m.grid.centre(iy) - cy);
      const int b = static_cast<int>(r / px);
      if (b < m.grid.n) { sum[b] += m.at(ix, iy); cnt[b] += 1; }
    }
  int best = 0;
  for (int b = 1; b < m.grid.n; ++b)
    if (cnt[b] > 0 && sum[b] / cnt[b] > sum[best] / std::max(1.0, cnt[best])) best = b;
  return (best + 0.5) * px;
}
}  // namespace

// <R m, s> = <m, R^T s> for random m and s: the projections are exact adjoints
// (the same interpolation weights), so only rounding separates the two sides.
TEST(Tomography, ForwardAndBackProjectionAreAdjoint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const MapGrid grid{41, 500};
  DopplerMap m(grid);
  for (double& v : m.image) v = u(rng);
  const auto axis = VelocityAxis::symmetric(650, 77);
  std::vector<double> phases;
  for (int k = 0; k < 17; ++k) phases.push_back(0.37 * k * k / 17.0 + 0.01 * u(rng));  // uneven
  TrailedSpectra s(axis, phases, 13.0);
  for (double& v : s.flux) v = u(rng);
  const TrailedSpectra Rm = forward_project(m, axis, phases, 13.0);
  const DopplerMap Rts = back_project(s, grid);
  double lhs = 0, rhs = 0, scale = 0;
  for (std::size_t i = 0; i < s.flux.size(); ++i) {
    lhs += Rm.flux[i] * s.flux[i];
    scale += std::abs(Rm.flux[i] * s.flux[i]);
  }
  for (std::size_t i = 0; i < m.image.size(); ++i) rhs += m.image[i] * Rts.image[i];
  // Relative to the sum of |terms|: ~1e4 terms in double precision.
  EXPECT_NEAR(lhs, rhs, 1e-12 * scale);
}

TEST(Tomography, ForwardProjectionConservesFlux) {
  // A map wholly inside the axis' reach: each spectrum integrates to sum(map * area).
  const MapGrid grid{32, 300};
  DopplerMap m(grid);
  m.at(10, 20) = 2.0;
  m.at(25, 5) = 1.0;
  const auto axis = VelocityAxis::symmetric(600, 120);
  const auto s = forward_project(m, axis, orbit_phases(10), 0.0);
  for (std::size_t k = 0; k < 10; ++k) {
    double f = 0;
    for (int j = 0; j < axis.n; ++j) f += s.at(k, j) * axis.dv_kms;
    EXPECT_NEAR(f, 3.0 * grid.pixel_area(), 1e-12 * grid.pixel_area());
  }
}

TEST(Tomography, PhaseWeightsSumToHalfAnOrbit) {
  for (const auto& p : {orbit_phases(40), std::vector<double>{0.0, 0.1, 0.15, 0.4},
                        std::vector<double>{0.0, 0.5}}) {
    double s = 0;
    for (double w : projection_phase_weights(p)) s += w;
    EXPECT_NEAR(s, 0.5, 1e-14);
  }
  // A full even orbit: every spectrum weighs 1/(2N).
  for (double w : projection_phase_weights(orbit_phases(8))) EXPECT_NEAR(w, 1.0 / 16, 1e-15);
}

// A point emitter at (Vx, Vy) traces v_r = gamma - Vx cos + Vy sin; FBP puts it
// back within a pixel.
TEST(Tomography, PointEmitterSWaveAndFbpPeak) {
  const double inc = 70.0, gamma = 30.0, Vx = 150.0, Vy = -250.0;
  auto s = obstest::empty_snapshot(0.4);
  const double v0 = s.velocity_unit_kms(), si = std::sin(inc * M_PI / 180);
  obstest::add_particle(s, 0.15, -0.05, 0, Vx / si / v0, Vy / si / v0, 0, 1.0, 1e4);
  const Emitters em = make_emitters(s, {});
  const auto axis = VelocityAxis::symmetric(600, 300);  // 4 km/s bins
  const auto phases = orbit_phases(64);
  const auto ts = line_profiles(em, Observer{inc, gamma}, phases, axis);
  for (std::size_t k = 0; k < phases.size(); ++k) {
    double a = 0, m = 0;
    for (int j = 0; j < axis.n; ++j) {
      a += ts.at(k, j);
      m += ts.at(k, j) * axis.centre(j);
    }
    // sigma = 9.1 km/s >> 4 km/s bins: the binned mean is exact to ~1e-9 km/s.
    EXPECT_NEAR(m / a, doppler_radial_velocity(Vx, Vy, phases[k], gamma), 1e-6);
  }
  const MapGrid grid{151, 600};  // 7.9 km/s pixels
  for (FbpWindow w : {FbpWindow::RamLak, FbpWindow::Hann, FbpWindow::Hamming}) {
    const DopplerMap fbp = filtered_back_projection(ts, grid, w);
    const auto [ix, iy] = peak(fbp);
    EXPECT_LE(std::abs(grid.centre(ix) - Vx), grid.pixel_kms()) << to_string(w);
    EXPECT_LE(std::abs(grid.centre(iy) - Vy), grid.pixel_kms()) << to_string(w);
  }
}

// A Keplerian ring of radius R: in the model map and in the FBP map a circle of
// radius u = v_K(R) sin i centred on the primary, (0, -K1).
TEST(Tomography, KeplerianRingIsCircleAboutPrimary) {
  const double q = 0.5, R = 0.2, inc = 60.0;
  const auto s = obstest::keplerian_ring(q, R, 3600, 1e4);
  const Emitters em = make_emitters(s, {});
  const double v0 = s.velocity_unit_kms(), si = std::sin(inc * M_PI / 180);
  const double u = std::sqrt(1.0 / (1 + q) / R) * v0 * si, K1 = k1_kms(q, v0, inc);
  const Observer obs{inc, 0};
  const MapGrid grid{200, 1000};  // 10 km/s pixels; the ring reaches K1 + u = 834 km/s
  const auto ts = line_profiles(em, obs, orbit_phases(90), VelocityAxis::symmetric(1000, 200));
  for (const DopplerMap& m : {model_doppler_map(em, obs, grid), filtered_back_projection(ts, grid)}) {
    // Centre: flux-weighted centroid of the bright ring (pixels above 30% of
    // the peak: the FBP's negative ripples and the far field would weigh in
    // with large lever arms otherwise). 90 phases and 3600 azimuths sample the
    // ring symmetrically; half a pixel allows for the pixel grid's bias.
    const auto [px, py] = peak(m);
    const double top = m.at(px, py);
    double sw = 0, sx = 0, sy = 0;
    for (int iy = 0; iy < grid.n; ++iy)
      for (int ix = 0; ix < grid.n; ++ix)
        if (m.at(ix, iy) > 0.3 * top) {
          sw += m.at(ix, iy);
          sx += m.at(ix, iy) * grid.centre(ix);
          sy += m.at(ix, iy) * grid.centre(iy);
        }
    std::printf("ring centre (%.3f, %.3f) km/s, expected (0, %.3f); radius %.1f, expected %.1f\n",
                sx / sw, sy / sw, -K1, ring_radius(m, 0.0, -K1), u);
    EXPECT_NEAR(sx / sw, 0.0, 0.5 * grid.pixel_kms());
    EXPECT_NEAR(sy / sw, -K1, 0.5 * grid.pixel_kms());
    // Radius: the brightest one-pixel annulus about (0, -K1) holds u (the
    // annulus is one pixel wide, so within a pixel).
    EXPECT_NEAR(ring_radius(m, 0.0, -K1), u, grid.pixel_kms());
  }
}

// Round trip on a constructed disc (Keplerian, spiral arms, 1e4 K): the model
// map against the FBP of the disc's own trailed spectra. The default scene's
// SPH snapshot is not available to unit tests; this disc stands in for it.
TEST(Tomography, RoundTripModelMapVersusFbpOfOwnSpectra) {
  const auto s = obstest::constructed_disc(1.0, 200000, 1e4);
  const Emitters em = make_emitters(s, {});
  const Observer obs{60.0, 0};
  const double vmax = std::ceil(1.05 * max_radial_speed_kms(em, obs, 0) / 50) * 50;
  const MapGrid grid{200, vmax};
  const auto ts = line_profiles(em, obs, orbit_phases(100), VelocityAxis::symmetric(vmax, 200));
  const DopplerMap model = model_doppler_map(em, obs, grid);
  const DopplerMap fbp = filtered_back_projection(ts, grid, FbpWindow::Hann);
  const double r = correlation(model.image, fbp.image);
  RecordProperty("correlation", std::to_string(r));
  std::printf("model vs FBP correlation: %.4f\n", r);
  // Measured 0.982 (200k particles, 100 phases, Hann window, pixel = bin).
  // What separates them: the Hann window's blur (FWHM ~ 2 pixels) and the
  // particles' shot noise spread by the back-projection. 0.95 leaves room for
  // other seeds and thread counts; a broken convention does not come close:
  // the same FBP map mirrored in Vy (a sign error) or shifted by 3 pixels.
  EXPECT_GT(r, 0.95);
  DopplerMap flipped(grid), shifted(grid);
  for (int iy = 0; iy < grid.n; ++iy)
    for (int ix = 0; ix < grid.n; ++ix) {
      flipped.at(ix, iy) = fbp.at(ix, grid.n - 1 - iy);
      shifted.at(ix, iy) = fbp.at(std::min(grid.n - 1, ix + 3), iy);
    }
  const double r_flip = correlation(model.image, flipped.image);
  const double r_shift = correlation(model.image, shifted.image);
  std::printf("mirrored in Vy: %.4f, shifted 3 pixels: %.4f\n", r_flip, r_shift);
  EXPECT_LT(r_flip, 0.8);
  EXPECT_LT(r_shift, r - 0.02);
  // Total flux of the reconstruction: the sampled-kernel ramp filter has the
  // right zero frequency, so the map keeps the line flux (1) up to what the
  // ripples carry beyond the map; 5%.
  double f = 0;
  for (double v : fbp.image) f += v * grid.pixel_area();
  EXPECT_NEAR(f, 1.0, 0.05);
}
