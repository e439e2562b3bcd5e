// Variable smoothing length: h_i = eta (m_i / rho_i)^(1/d)
// solved together with the summation density, the grad-h term Omega_i, and
// the level neighbour search behind them, each against an independent
// brute-force computation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "sphdisc/hydro.hpp"
#include "sphdisc/kernel.hpp"
#include "sphdisc/neighbours.hpp"
#include "sphdisc/particles.hpp"

using namespace sphdisc;

namespace {

// A clumpy 3-D cloud in [0,1)^3: a uniform background plus a dense Gaussian
// clump, so h varies by a large factor; equal masses.
Particles cloud(std::size_t n_background, std::size_t n_clump, unsigned seed) {
  Particles p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> G(0.0, 0.04);
  for (std::size_t k = 0; k < n_background + n_clump; ++k) {
    const std::size_t i = p.append();
    if (k < n_background) {
      p.x[i] = U(rng); p.y[i] = U(rng); p.z[i] = U(rng);
    } else {
      auto wrap = [](double v) { return v - std::floor(v); };
      p.x[i] = wrap(0.5 + G(rng)); p.y[i] = wrap(0.5 + G(rng)); p.z[i] = wrap(0.5 + G(rng));
    }
    p.mass[i] = 1.0 / static_cast<double>(n_background + n_clump);
    p.internal_energy[i] = 1.0;
    p.smoothing_length[i] = 0.05;  // a poor first guess on purpose
    p.id[i] = k;
  }
  return p;
}

HydroConfig adaptive_config(bool periodic) {
  HydroConfig c;
  c.dimensions = 3;
  c.h = 0.05;
  c.gamma = 1.4;
  c.adaptive_h = true;
  c.h_factor = smoothing_factor(57.9, 3);
  c.h_min = 0;
  c.h_max = periodic ? 0.24 : 10.0;
  c.h_tolerance = 1e-10;
  c.domain.dimensions = 3;
  for (int k = 0; k < 3; ++k) {
    c.domain.periodic[k] = periodic;
    c.domain.box_min[k] = 0;
    c.domain.box_max[k] = 1;
  }
  return c;
}

double min_image(double d, bool periodic) {
  if (!periodic) return d;
  return d - std::round(d);
}

// sum_j m_j W(r_ij, h) by brute force (self included), and its h derivative.
void brute_density(const Particles& p, std::size_t i, double h, bool periodic, double& rho, double& drho_dh) {
  const double sigma = M4CubicSpline::sigma(3);
  rho = 0;
  drho_dh = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const double dx = min_image(p.x[i] - p.x[j], periodic), dy = min_image(p.y[i] - p.y[j], periodic),
                 dz = min_image(p.z[i] - p.z[j], periodic);
    const double q = std::sqrt(dx * dx + dy * dy + dz * dz) / h;
    const double w = M4CubicSpline::w(q);
    rho += p.mass[j] * sigma / (h * h * h) * w;
    drho_dh -= p.mass[j] * sigma / (h * h * h * h) * (3 * w + q * M4CubicSpline::dw_dq(q));
  }
}

}  // namespace

TEST(AdaptiveH, SmoothingFactorFromNeighbourNumber) {
  // N = V_d (2 eta)^d: eta = 1.2 gives 4.8, 18.1, 57.9 in 1-3 D.
  EXPECT_NEAR(smoothing_factor(4.8, 1), 1.2, 1e-12);
  EXPECT_NEAR(smoothing_factor(M_PI * 2.4 * 2.4, 2), 1.2, 1e-12);
  EXPECT_NEAR(smoothing_factor(4.0 * M_PI / 3.0 * 2.4 * 2.4 * 2.4, 3), 1.2, 1e-12);
}

// The neighbour search behind the adaptive passes must find exactly the pairs
// with r < 2 max(h_i, h_j), each once, with h varying 20x, periodic or not.
TEST(AdaptiveH, LevelSearchFindsExactlyThePairs) {
  for (bool periodic : {false, true}) {
    Particles p = cloud(400, 400, 3);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (std::size_t i = 0; i < p.size(); ++i) p.smoothing_length[i] = 0.005 + 0.1 * std::pow(U(rng), 3);
    Domain d = adaptive_config(periodic).domain;
    LevelGrid levels;
    levels.build(p, d);
    EXPECT_GT(levels.level_count(), 3u);
    std::size_t mismatches = 0, pairs = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::multiset<std::size_t> found;
      levels.pairs(p, i, 2.0 * p.smoothing_length[i], [&](std::size_t j, double, double, double, double r2) {
        const double s = 2.0 * std::max(p.smoothing_length[i], p.smoothing_length[j]);
        if (r2 < s * s) found.insert(j);
      });
      std::multiset<std::size_t> expected;
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (j == i) continue;
        const double dx = min_image(p.x[i] - p.x[j], periodic), dy = min_image(p.y[i] - p.y[j], periodic),
                     dz = min_image(p.z[i] - p.z[j], periodic);
        const double s = 2.0 * std::max(p.smoothing_length[i], p.smoothing_length[j]);
        if (dx * dx + dy * dy + dz * dz < s * s) expected.insert(j);
      }
      pairs += expected.size();
      if (found != expected) ++mismatches;
    }
    std::printf("periodic %d: %zu pairs, %zu particles with a wrong neighbour set\n", periodic, pairs, mismatches);
    EXPECT_GT(pairs, 10 * p.size());
    EXPECT_EQ(mismatches, 0u);
  }
}

// h and rho solved together: every particle ends with h = eta (m/rho)^(1/3) to
// the iteration's tolerance, rho equal to a brute-force sum at that h, and
// Omega equal to 1 + h/(3 rho) d rho/dh by brute force; the clump's h is much
// smaller than the background's.
TEST(AdaptiveH, DensityAndGradHAgainstBruteForce) {
  for (bool periodic : {false, true}) {
    Particles p = cloud(1500, 1500, 5);
    const HydroConfig c = adaptive_config(periodic);
    Hydro hydro(c);
    NeighbourGrid unused;
    hydro.compute_density(p, unused);
    double worst_h = 0, worst_rho = 0, worst_omega = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double h = p.smoothing_length[i];
      worst_h = std::max(worst_h, std::abs(h / (c.h_factor * std::cbrt(p.mass[i] / p.density[i])) - 1.0));
    }
    for (std::size_t i = 0; i < p.size(); i += 37) {
      double rho, drho;
      brute_density(p, i, p.smoothing_length[i], periodic, rho, drho);
      worst_rho = std::max(worst_rho, std::abs(p.density[i] / rho - 1.0));
      const double omega = 1.0 + p.smoothing_length[i] / (3.0 * rho) * drho;
      worst_omega = std::max(worst_omega, std::abs(p.grad_h[i] - omega));
    }
    std::vector<double> h(p.smoothing_length);
    std::sort(h.begin(), h.end());
    std::printf("periodic %d: |h/(eta (m/rho)^1/3) - 1| <= %.2e, rho vs brute force %.2e, Omega %.2e; "
                "h from %.4f to %.4f\n", periodic, worst_h, worst_rho, worst_omega, h.front(), h.back());
    EXPECT_LT(worst_h, 1e-8);     // tolerance 1e-10 in h, Newton converged
    EXPECT_LT(worst_rho, 1e-12);  // the same sum, in another order
    EXPECT_LT(worst_omega, 1e-10);
    EXPECT_GT(h.back(), 4.0 * h.front());
  }
}

// A particle with too few neighbours for the target keeps h_max, with Omega = 1.
TEST(AdaptiveH, IsolatedParticleKeepsTheCap) {
  Particles p;
  for (int k = 0; k < 3; ++k) {
    const std::size_t i = p.append();
    p.x[i] = 0.3 * k;
    p.mass[i] = 1.0;
    p.internal_energy[i] = 1.0;
    p.smoothing_length[i] = 0.01;
  }
  HydroConfig c = adaptive_config(false);
  c.h_max = 0.05;
  Hydro hydro(c);
  NeighbourGrid unused;
  hydro.compute_density(p, unused);
  EXPECT_EQ(hydro.floors().h_max, 3u);  // counted, not silent
  EXPECT_EQ(hydro.floors().h_min, 0u);
  EXPECT_EQ(hydro.floors().omega_floor, 0u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_DOUBLE_EQ(p.smoothing_length[i], 0.05);
    EXPECT_DOUBLE_EQ(p.grad_h[i], 1.0);
    EXPECT_NEAR(p.density[i], 1.0 * M4CubicSpline::sigma(3) / std::pow(0.05, 3), 1e-9);
  }
}
