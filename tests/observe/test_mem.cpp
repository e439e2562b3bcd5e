// Maximum-entropy Doppler tomography (mem.hpp) on synthetic trailed spectra whose truth is known.
// Spectra are made analytically (Gaussian S-waves), not with the projection MEM inverts, so that
// the tests do not commit the "inverse crime" of fitting data made by the model's own operator.
#include <gtest/gtest.h>

#include "sphdisc/observe/compare.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "sphdisc/error.hpp"
#include "sphdisc/observe/mem.hpp"
#include "sphdisc/observe/tomography.hpp"

using namespace sphdisc::observe;

namespace {
constexpr double kTwoPi = 6.283185307179586;

struct Blob {
  double vx, vy, flux, sigma;  // km/s, line flux, Gaussian width (km/s) in both Vx and Vy
};

std::vector<double> even_phases(int n) {
  std::vector<double> p(n);
  for (int k = 0; k < n; ++k) p[k] = (k + 0.5) / n;
  return p;
}

// Exact spectra of Gaussian blobs: a 2-D Gaussian of width s projects to a 1-D Gaussian of the same
// width centred on the S-wave gamma - Vx cos + Vy sin; integrated exactly over each bin, per km/s.
TrailedSpectra synthetic(const std::vector<Blob>& blobs, const std::vector<double>& phases,
                         const VelocityAxis& axis, double gamma) {
  TrailedSpectra t(axis, phases, gamma);
  for (std::size_t k = 0; k < phases.size(); ++k)
    for (const auto& b : blobs) {
      const double vr = doppler_radial_velocity(b.vx, b.vy, phases[k], gamma);
      for (int j = 0; j < axis.n; ++j) {
        const double a = (axis.lower_edge(j) - vr) / (std::sqrt(2.0) * b.sigma);
        const double c = (axis.lower_edge(j) + axis.dv_kms - vr) / (std::sqrt(2.0) * b.sigma);
        t.at(k, j) += b.flux * 0.5 * (std::erf(c) - std::erf(a)) / axis.dv_kms;
      }
    }
  return t;
}

// The blobs as a map on the grid (pixel-centre samples of the 2-D Gaussians).
DopplerMap truth_map(const std::vector<Blob>& blobs, const MapGrid& g) {
  DopplerMap m(g);
  for (int iy = 0; iy < g.n; ++iy)
    for (int ix = 0; ix < g.n; ++ix)
      for (const auto& b : blobs) {
        const double dx = g.centre(ix) - b.vx, dy = g.centre(iy) - b.vy;
        m.at(ix, iy) += b.flux / (kTwoPi * b.sigma * b.sigma) *
                        std::exp(-0.5 * (dx * dx + dy * dy) / (b.sigma * b.sigma));
      }
  return m;
}

// A ring of radius r about (0, -k1) as many small blobs.
std::vector<Blob> ring(double r, double k1, double width, double flux, int n = 360) {
  std::vector<Blob> b;
  for (int i = 0; i < n; ++i) {
    const double t = kTwoPi * i / n;
    b.push_back({r * std::cos(t), -k1 + r * std::sin(t), flux / n, width});
  }
  return b;
}

void add_noise(TrailedSpectra& t, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (auto& f : t.flux) f += n(rng);
}

double peak_of(const TrailedSpectra& t) {
  double m = 0;
  for (double f : t.flux) m = std::max(m, f);
  return m;
}

// Pearson r, as the compare command computes it (tested in test_compare).
double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  return sphdisc::observe::pearson_correlation(a, b);
}

void argmax(const DopplerMap& m, int& ix, int& iy) {
  double best = -1e300;
  for (int y = 0; y < m.grid.n; ++y)
    for (int x = 0; x < m.grid.n; ++x)
      if (m.at(x, y) > best) best = m.at(x, y), ix = x, iy = y;
}

const VelocityAxis kAxis{-790.0, 20.0, 80};  // -790 ... +790 km/s, bins of 20 km/s
// Pixels of 20 km/s, the bin width: MEM must be able to represent the data to the noise, and a
// map pixel much coarser than the features leaves a chi^2 floor above the target (measured 2.1
// for a 25 km/s blob on 40 km/s pixels at 2% noise).
const MapGrid kGrid{64, 640.0};
const MapGrid kCoarse{32, 640.0};  // 40 km/s pixels: exercises the sub-pixel projection
}  // namespace

// R and R^T of the MEM wrapper (exposure sub-steps, sub-pixels) are adjoint: for random m and s,
// <R m, s> = <m, R^T s> to rounding (relative 1e-12; the sums have ~1e4 terms of one sign mix).
TEST(MemProjection, IsAdjointWithExposureSmearingAndSubpixels) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const auto phases = even_phases(12);
  MemProjection R(kCoarse, kAxis, phases, std::vector<double>(12, 0.04), 30.0);
  EXPECT_GT(R.substeps(), 1);
  EXPECT_EQ(R.subdivision(), 2);  // 40 km/s pixels on 20 km/s bins
  std::vector<double> m(kCoarse.size()), s(R.n_data());
  for (auto& v : m) v = u(rng);
  for (auto& v : s) v = u(rng) - 0.5;
  const auto Rm = R.forward(m);
  const auto Rts = R.adjoint(s);
  double a = 0, b = 0;
  for (std::size_t i = 0; i < s.size(); ++i) a += Rm[i] * s[i];
  for (std::size_t i = 0; i < m.size(); ++i) b += m[i] * Rts[i];
  EXPECT_NEAR(a, b, 1e-12 * std::abs(b) + 1e-12);
}

// The precomputed R is forward_project itself: the map replicated onto sub-pixels, projected at
// each exposure sub-step's phase (centred in its slice of the exposure) and averaged over them.
TEST(MemProjection, EqualsForwardProjectOverSubstepsAndSubpixels) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  const auto phases = even_phases(12);
  const double width = 0.04, gamma = 30.0;
  const MemProjection R(kCoarse, kAxis, phases, std::vector<double>(12, width), gamma);
  const int sub = R.subdivision(), ns = R.substeps();
  std::vector<double> m(kCoarse.size());
  for (auto& v : m) v = u(rng);
  DopplerMap fine(MapGrid{kCoarse.n * sub, kCoarse.v_max_kms});
  for (int iy = 0; iy < fine.grid.n; ++iy)
    for (int ix = 0; ix < fine.grid.n; ++ix) fine.at(ix, iy) = m[(iy / sub) * kCoarse.n + ix / sub];
  std::vector<double> expected(R.n_data(), 0.0);
  for (int s = 0; s < ns; ++s) {
    std::vector<double> p(phases.size());
    for (std::size_t k = 0; k < p.size(); ++k) p[k] = phases[k] + width * ((s + 0.5) / ns - 0.5);
    const auto t = forward_project(fine, kAxis, p, gamma);
    for (std::size_t i = 0; i < expected.size(); ++i) expected[i] += t.flux[i] / ns;
  }
  const auto got = R.forward(m);
  double peak = 0;
  for (double v : expected) peak = std::max(peak, v);
  for (std::size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], expected[i], 1e-12 * peak) << i;
}

// A point emitter (a blob of 25 km/s, under a 40 km/s pixel) at (Vx, Vy) = (200, 320) km/s, noise
// 2% of the peak spectral flux: the MEM peak is within one pixel of the emitter.
TEST(Mem, PointEmitterPeakWithinAPixel) {
  const Blob b{200.0, 320.0, 1.0, 25.0};
  auto data = synthetic({b}, even_phases(24), kAxis, 0.0);
  const double noise = 0.02 * peak_of(data);
  add_noise(data, noise, 11);
  MemOptions o;
  o.default_map = MemDefault::kUniform;
  const auto r = mem_reconstruct(data, std::vector<double>(24, noise), {}, kGrid, o);
  EXPECT_TRUE(r.converged) << r.report;
  int ix = 0, iy = 0;
  argmax(r.map, ix, iy);
  EXPECT_LE(std::abs(kGrid.centre(ix) - b.vx), kGrid.pixel_kms()) << r.report;
  EXPECT_LE(std::abs(kGrid.centre(iy) - b.vy), kGrid.pixel_kms());
}

// A ring of radius 420 km/s about the primary (0, -K1), K1 = 100 km/s, 30 km/s wide, 2% noise:
// the azimuthal mean of the MEM map about (0, -K1) peaks within one pixel of 420 km/s.
TEST(Mem, RingAtItsRadius) {
  const double R0 = 420, k1 = 100;
  auto data = synthetic(ring(R0, k1, 30.0, 1.0), even_phases(24), kAxis, 0.0);
  const double noise = 0.02 * peak_of(data);
  add_noise(data, noise, 12);
  const auto r = mem_reconstruct(data, std::vector<double>(24, noise), {}, kGrid, {});
  EXPECT_TRUE(r.converged) << r.report;
  const double px = kGrid.pixel_kms();
  std::vector<double> sum(30, 0.0), cnt(30, 0.0);
  for (int iy = 0; iy < kGrid.n; ++iy)
    for (int ix = 0; ix < kGrid.n; ++ix) {
      const double rad = std::hypot(kGrid.centre(ix), kGrid.centre(iy) + k1);
      const int bin = static_cast<int>(rad / px);
      if (bin < 30) sum[bin] += r.map.at(ix, iy), cnt[bin] += 1;
    }
  int best = 0;
  for (int i = 1; i < 30; ++i)
    if (sum[i] / cnt[i] > sum[best] / cnt[best]) best = i;
  EXPECT_LE(std::abs((best + 0.5) * px - R0), px) << r.report;
}

// Noisy data (5% of the peak) of a disc-like image (ring + bright spot + a weaker spot): MEM
// reaches the target chi^2/N = 1 to its 1% tolerance, with TEST small, and its map correlates with
// the true image at r > 0.9 (measured 0.95-0.97; the rest is the resolution MEM trades for
// smoothness at this noise). FBP of the same data correlates with MEM at r > 0.8 (FBP keeps the
// noise that MEM does not fit; measured ~0.9).
TEST(Mem, ReachesTargetChi2AndCorrelatesWithTruth) {
  auto blobs = ring(400, 100, 40.0, 1.0);
  blobs.push_back({-300.0, 250.0, 0.5, 50.0});  // bright-spot-like blob
  blobs.push_back({0.0, 380.0, 0.15, 40.0});  // secondary-like blob
  auto data = synthetic(blobs, even_phases(30), kAxis, 0.0);
  const double noise = 0.05 * peak_of(data);
  add_noise(data, noise, 13);
  const auto r = mem_reconstruct(data, std::vector<double>(30, noise), {}, kGrid, {});
  ASSERT_TRUE(r.converged) << r.report;
  EXPECT_NEAR(r.chi2_reduced, 1.0, 0.01);
  EXPECT_LT(r.test, 1e-2);
  const auto truth = truth_map(blobs, kGrid);
  const double c = correlation(r.map.image, truth.image);
  EXPECT_GT(c, 0.9) << r.report;
  const auto fbp = filtered_back_projection(data, kGrid);
  const double cf = correlation(r.map.image, fbp.image);
  EXPECT_GT(cf, 0.8);
  std::printf("MEM vs truth r = %.4f, MEM vs FBP r = %.4f, chi2/N = %.4f, %d alpha steps, %d BFGS\n",
              c, cf, r.chi2_reduced, r.alpha_steps, r.bfgs_iterations);
}

// The predicted spectra are R I and chi^2 is recomputed from them.
TEST(Mem, PredictedSpectraReproduceChi2) {
  auto data = synthetic({{0.0, 300.0, 1.0, 40.0}}, even_phases(16), kAxis, 25.0);
  const double noise = 0.03 * peak_of(data);
  add_noise(data, noise, 14);
  const auto r = mem_reconstruct(data, std::vector<double>(16, noise), {}, kGrid, {});
  double chi2 = 0;
  for (std::size_t i = 0; i < data.flux.size(); ++i) {
    const double d = (r.predicted.flux[i] - data.flux[i]) / noise;
    chi2 += d * d;
  }
  EXPECT_NEAR(chi2, r.chi2, 1e-9 * r.chi2);
  EXPECT_EQ(r.predicted.gamma_kms, 25.0);
}

TEST(Mem, BadArguments) {
  auto data = synthetic({{0.0, 300.0, 1.0, 40.0}}, even_phases(8), kAxis, 0.0);
  EXPECT_THROW(mem_reconstruct(data, std::vector<double>(8, 0.0), {}, kGrid, {}),
               sphdisc::InputError);
  EXPECT_THROW(mem_reconstruct(data, std::vector<double>(3, 1.0), {}, kGrid, {}),
               sphdisc::InputError);
  auto neg = data;
  for (auto& f : neg.flux) f = -f;
  EXPECT_THROW(mem_reconstruct(neg, std::vector<double>(8, 0.01), {}, kGrid, {}),
               sphdisc::InputError);
  EXPECT_THROW(parse_mem_default("blurred"), sphdisc::InputError);
}

// Exposures of 0.05 in phase smear an emitter at 500 km/s along its S-wave by 2 pi 0.05 500 =
// 157 km/s (spectra made by averaging 64 instants across each exposure; 40 km/s bins and pixels,
// to keep it fast). With the widths, MEM's projection averages over each exposure too: it reaches
// chi^2/N = 1 with the peak within a pixel. Treating exposures as instants also fits (a smear along
// the S-wave is the projection of an arc in the map), but with the flux spread along that arc: the
// map's peak is lower by more than 20% (measured: 1.9 times lower).
TEST(Mem, ExposureWidthIsModelled) {
  const VelocityAxis axis{-780.0, 40.0, 40};
  const Blob b{-300.0, 400.0, 1.0, 30.0};
  const auto ph = even_phases(20);
  TrailedSpectra data(axis, ph, 0.0);
  for (int s = 0; s < 64; ++s) {
    std::vector<double> p(ph.size());
    for (std::size_t k = 0; k < ph.size(); ++k) p[k] = ph[k] + 0.05 * ((s + 0.5) / 64 - 0.5);
    const auto t = synthetic({b}, p, axis, 0.0);
    for (std::size_t i = 0; i < t.flux.size(); ++i) data.flux[i] += t.flux[i] / 64;
  }
  const double noise = 0.02 * peak_of(data);
  add_noise(data, noise, 15);
  const auto with = mem_reconstruct(data, std::vector<double>(20, noise), std::vector<double>(20, 0.05), kCoarse, {});
  EXPECT_TRUE(with.converged) << with.report;
  int ix = 0, iy = 0;
  argmax(with.map, ix, iy);
  EXPECT_LE(std::abs(kCoarse.centre(ix) - b.vx), kCoarse.pixel_kms());
  EXPECT_LE(std::abs(kCoarse.centre(iy) - b.vy), kCoarse.pixel_kms());
  const auto without = mem_reconstruct(data, std::vector<double>(20, noise), {}, kCoarse, {});
  const double pw = *std::max_element(with.map.image.begin(), with.map.image.end());
  const double po = *std::max_element(without.map.image.begin(), without.map.image.end());
  std::printf("exposure modelled: chi2/N %.3f, peak %.3g; ignored: chi2/N %.3f, peak %.3g\n",
              with.chi2_reduced, pw, without.chi2_reduced, po);
  EXPECT_GT(pw, 1.2 * po);
}

namespace {
// Pixel-scale texture: the rms of the map minus its own Gaussian blur of 3 pixels FWHM (the
// floating default's), over the pixels where the truth has flux (within the disc), relative to
// the mean of the map there. A smooth map scores near 0; noise fitted into the map raises it.
double texture(const DopplerMap& m, const DopplerMap& truth) {
  const auto blurred = gaussian_blur(m.image, m.grid.n, 3.0);
  double tmax = 0;
  for (double v : truth.image) tmax = std::max(tmax, v);
  double ss = 0, s = 0, n = 0;
  for (std::size_t j = 0; j < m.image.size(); ++j)
    if (truth.image[j] > 0.05 * tmax) {
      ss += (m.image[j] - blurred[j]) * (m.image[j] - blurred[j]);
      s += m.image[j];
      n += 1;
    }
  return std::sqrt(ss / n) / (s / n);
}
}  // namespace

// Texture against the noise. A disc-like image (ring, bright spot), 30 spectra with 5% noise
// of known sigma. MEM at chi^2/N = 1 with that sigma fits no noise, so its texture is that of
// the truth itself (the blobs' own curvature at the pixel scale), within 50% either way (measured
// 1.15 times the truth's). With sigma understated by a factor 0.85 the same target asks
// chi^2 = 0.72 N of the true noise: MEM must then put noise into the map, and the texture rises
// by more than 1.5 times (measured 2.2); a factor 0.7 is past what any positive map can fit
// (floor chi^2/N = 1.40 in those units).
TEST(Mem, TextureFallsToTheNoiseLevel) {
  auto blobs = ring(400, 100, 40.0, 1.0);
  blobs.push_back({-300.0, 250.0, 0.5, 50.0});
  auto data = synthetic(blobs, even_phases(30), kAxis, 0.0);
  const double noise = 0.05 * peak_of(data);
  add_noise(data, noise, 21);
  const auto truth = truth_map(blobs, kGrid);
  const auto right = mem_reconstruct(data, std::vector<double>(30, noise), {}, kGrid, {});
  const auto under = mem_reconstruct(data, std::vector<double>(30, 0.85 * noise), {}, kGrid, {});
  ASSERT_TRUE(right.converged) << right.report;
  ASSERT_TRUE(under.converged) << under.report;
  const double tt = texture(truth, truth), tr = texture(right.map, truth),
               tu = texture(under.map, truth);
  std::printf("texture: truth %.4f, MEM with the true sigma %.4f, with 0.85 sigma %.4f\n", tt, tr, tu);
  EXPECT_LT(tr, 1.5 * tt);
  EXPECT_GT(tr, 0.5 * tt);
  EXPECT_GT(tu, 1.5 * tr);
}

// The projection's loops are split between threads by spectrum (R) and by block of pixels (R^T),
// each sum in a fixed order: the map is bitwise the same on 1 and 2 threads (sub-pixels and
// exposure sub-steps included).
TEST(Mem, SameMapOnOneAndTwoThreads) {
  auto data = synthetic({{150.0, 300.0, 1.0, 40.0}, {-200.0, -100.0, 0.5, 60.0}}, even_phases(12),
                        kAxis, 10.0);
  add_noise(data, 0.03 * peak_of(data), 16);
  const std::vector<double> sigma(12, 0.03 * peak_of(data)), widths(12, 0.03);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = mem_reconstruct(data, sigma, widths, kCoarse, {});
  omp_set_num_threads(2);
  const auto two = mem_reconstruct(data, sigma, widths, kCoarse, {});
  omp_set_num_threads(before);
  EXPECT_EQ(one.map.image, two.map.image);
  EXPECT_EQ(one.chi2, two.chi2);
}
