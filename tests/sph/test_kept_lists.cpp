// Pair lists kept across evaluations ([sph] list_skin, VerletLists): while
// they hold, they give exactly the pairs within the support, against a
// brute-force search; a run's results do not depend on the skin (bitwise),
// and agree with the grid scan of every evaluation (list_skin = 0) to the
// rounding of sums added in another order.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "sphdisc/neighbours.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;

namespace {

// i's pairs within `support` by brute force, (j, r2) in j order, minimum image in a periodic unit cube.
std::vector<std::pair<std::uint32_t, double>> brute(const Particles& p, std::size_t i, double support) {
  std::vector<std::pair<std::uint32_t, double>> out;
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    double d2 = 0;
    for (const auto* v : {&p.x, &p.y, &p.z}) {
      double d = (*v)[i] - (*v)[j];
      d = d > 0.5 ? d - 1.0 : (d < -0.5 ? d + 1.0 : d);
      d2 += d * d;
    }
    if (d2 < support * support) out.emplace_back(static_cast<std::uint32_t>(j), d2);
  }
  return out;
}

Particles random_box(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = u(rng);
    p.y[i] = u(rng);
    p.z[i] = u(rng);
    p.id[i] = 1000 + i;
    p.order_key[i] = i;
  }
  return p;
}

Domain unit_cube() {
  Domain d;
  for (int k = 0; k < 3; ++k) d.periodic[k] = true;
  return d;
}

}  // namespace

// Particles moved by up to just under half the skin (some across the
// periodic faces): each particle's list is the brute-force set of pairs
// within the support, in j order, with r2 to rounding; a particle moved
// beyond half the skin, or one removed, and the lists no longer hold.
TEST(KeptLists, HoldEveryPairWithinTheSupportUntilHalfTheSkinIsMoved) {
  std::mt19937_64 rng(7);
  Particles p = random_box(3000, rng);
  const Domain d = unit_cube();
  const double support = 0.1, skin = 0.03;
  NeighbourGrid grid;
  grid.build(p, support, d);
  VerletLists kept;
  kept.build(grid, p, d, support, skin);
  ASSERT_TRUE(kept.hold(p));
  // Every particle moved in a random direction by 0.49 skin, wrapped into the box.
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double v[3] = {g(rng), g(rng), g(rng)};
    const double s = 0.49 * skin / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double* x[3] = {&p.x[i], &p.y[i], &p.z[i]};
    for (int k = 0; k < 3; ++k) *x[k] = std::fmod(*x[k] + s * v[k] + 1.0, 1.0);
  }
  ASSERT_TRUE(kept.hold(p));
  NeighbourList list;
  list.reset(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) kept.take(p, i, list);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto want = brute(p, i, support);
    const NeighbourList::View v = list.view(i);
    ASSERT_EQ(v.count, want.size()) << "particle " << i;
    for (std::size_t k = 0; k < v.count; ++k) {
      ASSERT_EQ(v.j[k], want[k].first) << "particle " << i;
      EXPECT_NEAR(v.r2[k], want[k].second, 1e-15);
      EXPECT_DOUBLE_EQ(v.dx[k] * v.dx[k] + v.dy[k] * v.dy[k] + v.dz[k] * v.dz[k], v.r2[k]);
    }
    pairs += v.count;
  }
  // 4/3 pi 0.1^3 x 3000 = 12.6 neighbours each.
  EXPECT_NEAR(static_cast<double>(pairs) / p.size(), 12.6, 1.0);
  Particles moved = p;
  moved.x[17] = std::fmod(moved.x[17] + 0.6 * skin, 1.0);
  EXPECT_FALSE(kept.hold(moved));
  Particles fewer = p;
  std::vector<char> keep(p.size(), 1);
  keep[5] = 0;
  fewer.compact(keep);
  EXPECT_FALSE(kept.hold(fewer));
}

namespace {

struct ShearRun {
  Particles p;
  std::size_t builds;
};

// The periodic viscous shear wave (2-D, v_x = A sin(2 pi y)) to t = 0.25.
ShearRun shear(double skin, int threads = 1) {
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/shear-decay.toml",
                             {"time.end=0.25", "sph.list_skin=" + std::to_string(skin)});
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Simulation sim(s);
  while (sim.time() < s.end_time) sim.step(s.end_time);
  omp_set_num_threads(before);
  return {sim.particles(), sim.hydro().list_builds()};
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

// Skins of 0.02 h and 0.5 h rebuild the lists at different evaluations, and
// end bitwise alike, on 1 and 2 threads; the grid scan of every evaluation
// agrees to rounding: the sums are the same terms in another order, so each
// evaluation differs by a few ulp of the accelerations, which the decay
// (viscous, not chaotic) does not amplify. A lost pair (a wrong criterion)
// would be an error of order m W / rho ~ 1e-3 of the density.
TEST(KeptLists, ResultsDoNotDependOnTheSkinAndAgreeWithTheGridScan) {
  const ShearRun a = shear(0.02), b = shear(0.5), b2 = shear(0.5, 2), scan = shear(0.0);
  EXPECT_GT(a.builds, 3 * b.builds) << a.builds << " builds against " << b.builds;
  EXPECT_GE(b.builds, 1u);
  EXPECT_EQ(scan.builds, 0u);
  EXPECT_EQ(a.p.x, b.p.x);
  EXPECT_EQ(a.p.vx, b.p.vx);
  EXPECT_EQ(a.p.density, b.p.density);
  EXPECT_EQ(a.p.internal_energy, b.p.internal_energy);
  EXPECT_EQ(b.p.x, b2.p.x);
  EXPECT_EQ(b.p.vx, b2.p.vx);
  EXPECT_EQ(b.p.density, b2.p.density);
  // Amplitude 0.01, density 1, positions of order 1: rounding is ~1e-16 of each.
  EXPECT_LT(largest_difference(a.p.vx, scan.p.vx), 1e-13);
  EXPECT_LT(largest_difference(a.p.x, scan.p.x), 1e-13);
  EXPECT_LT(largest_difference(a.p.density, scan.p.density), 1e-12);
}
