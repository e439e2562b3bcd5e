// Pair lists kept across evaluations ([sph] list_skin, VerletLists): while
// they hold, they give exactly the pairs within the support, against a
// brute-force search; a run's results do not depend on the skin (bitwise),
// and agree with the grid scan of every evaluation (list_skin = 0) to the
// rounding of sums added in another order.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <random>
#include <vector>

#include "sphdisc/neighbours.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"
#include "sphdisc/units.hpp"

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
  list.set_domain(d);
  list.reset(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) kept.take(p, i, list);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto want = brute(p, i, support);
    const NeighbourList::View v = list.view(i);
    ASSERT_EQ(v.count, want.size()) << "particle " << i;
    // Separations are taken again from the positions (the minimum image), not stored.
    ASSERT_EQ(v.dx, nullptr);
    for (std::size_t k = 0; k < v.count; ++k) {
      const std::size_t j = v.j[k];
      ASSERT_EQ(j, want[k].first) << "particle " << i;
      EXPECT_NEAR(v.r2[k], want[k].second, 1e-15);
      const double dx = v.separation(0, p.x[i], p.x[j]), dy = v.separation(1, p.y[i], p.y[j]),
                   dz = v.separation(2, p.z[i], p.z[j]);
      EXPECT_EQ(dx * dx + dy * dy + dz * dz, v.r2[k]);
      EXPECT_LT(std::abs(dx), 0.5);  // the minimum image in the unit box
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

// Adaptive h: candidates within R_i = 3 h_i (h varying by a factor 2
// between particles). After moves of up to a fifth of the skin, each
// particle's pairs within its gather 2.2 h_i are the brute-force ones, in j
// order; where the widest support 2 h_max plus twice the largest move is
// within R_i, the candidates beyond the gather hold every j whose support
// 2 h_j reaches i; a gather beyond R_i less twice the largest move is refused.
TEST(KeptLists, AdaptiveCandidatesHoldEveryGatherAndScatterPair) {
  std::mt19937_64 rng(11);
  Particles p = random_box(3000, rng);
  std::uniform_real_distribution<double> u(0.03, 0.06);
  for (double& h : p.smoothing_length) h = u(rng);
  const Domain d = unit_cube();
  const double reach_per_h = 3.0;
  LevelGrid levels;
  levels.build(p, d, reach_per_h);
  VerletLists kept;
  kept.build(levels, p, d, reach_per_h);
  EXPECT_LT(kept.moved(p), 1e-200);
  EXPECT_FALSE(kept.hold(p));  // (the fixed-h criterion does not apply)
  // Moves of 0.0012 at most: 2 |d|max <= 0.0024, within the room
  // 0.8 h_i >= 0.024 left beyond each gather.
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double v[3] = {g(rng), g(rng), g(rng)};
    const double s = 0.0012 * u(rng) / 0.06 / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double* x[3] = {&p.x[i], &p.y[i], &p.z[i]};
    for (int k = 0; k < 3; ++k) *x[k] = std::fmod(*x[k] + s * v[k] + 1.0, 1.0);
  }
  const double slack = kept.moved(p);
  ASSERT_LT(slack, 0.0025);
  ASSERT_GT(slack, 0.0015);
  EXPECT_TRUE(kept.reach_holds(p, slack, 2.2));
  EXPECT_FALSE(kept.reach_holds(p, slack + 0.8 * 0.03, 2.2));
  std::size_t gathered = 0, scattered = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double gather = 2.2 * p.smoothing_length[i];
    PairBuffer out;
    ASSERT_TRUE(kept.take_within(p, i, gather, slack, out));
    const auto want = brute(p, i, gather);
    ASSERT_EQ(out.used, want.size()) << "particle " << i;
    for (std::size_t k = 0; k < out.used; ++k) {
      ASSERT_EQ(out.j[k], want[k].first) << "particle " << i;
      EXPECT_NEAR(out.r2[k], want[k].second, 1e-15);
    }
    gathered += out.used;
    std::vector<std::uint32_t> beyond;
    kept.for_each_beyond(p, i, gather, [&](std::size_t j, double, double, double, double r2) {
      EXPECT_GE(r2, gather * gather);
      beyond.push_back(static_cast<std::uint32_t>(j));
    });
    EXPECT_TRUE(std::is_sorted(beyond.begin(), beyond.end()));
    if (!(0.12 + slack <= kept.reach(i))) continue;
    for (const auto& [j, r2] : brute(p, i, 0.12))
      if (r2 >= gather * gather && r2 < 4 * p.smoothing_length[j] * p.smoothing_length[j]) {
        EXPECT_TRUE(std::binary_search(beyond.begin(), beyond.end(), j)) << i << " misses " << j;
        ++scattered;
      }
    PairBuffer wide;
    EXPECT_FALSE(kept.take_within(p, i, 3.0 * p.smoothing_length[i] - 0.5 * slack, slack, wide));
  }
  // 4/3 pi (2.2 h)^3 x 3000 at <h^3> = (0.06^4 - 0.03^4) / (4 x 0.03): 13.5 each.
  EXPECT_NEAR(static_cast<double>(gathered) / p.size(), 13.5, 1.0);
  EXPECT_GT(scattered, p.size() / 10);  // the scatter pairs were tested
}

namespace {

struct AdaptiveRun {
  Particles p;
  std::size_t builds, rescans;
};

AdaptiveRun run(const Scene& s, int threads, const Particles* initial = nullptr) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Simulation sim = initial ? Simulation(s, *initial) : Simulation(s);
  while (sim.time() < s.end_time) sim.step(s.end_time);
  omp_set_num_threads(before);
  return {sim.particles(), sim.hydro().list_builds(), sim.hydro().list_rescans()};
}

// A scene with adaptive h on global steps to its end.
AdaptiveRun adaptive(const std::string& scene, std::vector<std::string> set, double skin, int threads = 1) {
  set.push_back("sph.smoothing=\"adaptive\"");
  set.push_back("sph.list_skin=" + std::to_string(skin));
  return run(load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/tests/" + scene, set), threads);
}

// A small Sedov blast (10^3 lattice in a periodic unit box, adaptive h, the
// energy in the 8 central particles) to t = 0.01, from h = 0.6 dx, half the
// lattice's own: the first evaluation's h iterations all outgrow the kept
// reach (every particle solved again from a scan, the scatter pairs from the
// levels), and the hot particles' h grows as they expand.
AdaptiveRun blast(double skin, int threads = 1) {
  const std::string text =
      "[gas]\ngamma = 1.6666666666666667\n[sph]\ndimensions = 3\nsmoothing = \"adaptive\"\nh = 0.06\nh_max = 3.0\n"
      "list_skin = " + std::to_string(skin) + "\n[physics]\nframe = \"none\"\n"
      "[boundaries]\nperiodic = [true, true, true]\nbox_min = [-0.5, -0.5, -0.5]\nbox_max = [0.5, 0.5, 0.5]\n"
      "[initial]\nsetup = \"lattice\"\nspacing = 0.1\ndensity = 1.0\npressure = 1e-6\namplitude = 0.0\n"
      "[time]\nend = 0.01\n";
  const Scene s = parse_scene(text, "blast (test_kept_lists)");
  const Units u = Units::from_binary(s.m1_msun, s.m2_msun, s.separation_cm, s.gamma, s.mean_molecular_weight);
  Particles p = make_initial_particles(s, u);
  std::vector<std::size_t> hot;
  double m_hot = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] * p.x[i] + p.y[i] * p.y[i] + p.z[i] * p.z[i] < 0.01) {
      hot.push_back(i);
      m_hot += p.mass[i];
    }
  EXPECT_EQ(hot.size(), 8u);
  for (std::size_t i : hot) p.internal_energy[i] = 1.0 / m_hot;
  return run(s, threads, &p);
}

void expect_bitwise(const Particles& a, const Particles& b, const std::string& what) {
  EXPECT_EQ(a.x, b.x) << what;
  EXPECT_EQ(a.vx, b.vx) << what;
  EXPECT_EQ(a.density, b.density) << what;
  EXPECT_EQ(a.smoothing_length, b.smoothing_length) << what;
  EXPECT_EQ(a.internal_energy, b.internal_energy) << what;
}

}  // namespace

// Adaptive h: Sod's tube (1-D; the shock moves the gas by about c_s, so
// the lists are rebuilt at most steps), the viscous shear wave (2-D
// periodic, the physical viscosity's pair loop) and the blast above: skins
// of 0.02 h (0.001 h in the blast) and 0.5 h end bitwise alike and as 2
// threads do; the grid scan of every evaluation (list_skin = 0, the pairs in
// the scan's order) agrees to rounding (a lost pair would move a density by
// m W / rho ~ 1e-2 in 1-D, 1e-3 in 3-D).
TEST(KeptLists, AdaptiveResultsDoNotDependOnTheSkinAndAgreeWithTheGridScan) {
  const std::vector<std::string> sod = {"time.end=0.1"};
  const AdaptiveRun a = adaptive("sod.toml", sod, 0.02), b = adaptive("sod.toml", sod, 0.5),
                    b2 = adaptive("sod.toml", sod, 0.5, 2), scan = adaptive("sod.toml", sod, 0.0);
  EXPECT_GE(b.builds, 2u);
  EXPECT_EQ(scan.builds, 0u);
  expect_bitwise(a.p, b.p, "Sod, skins 0.02 and 0.5");
  expect_bitwise(b.p, b2.p, "Sod, 1 and 2 threads");
  // Shock-capturing flow: rounding grows across the shock, but stays far
  // below a pair's weight.
  EXPECT_LT(largest_difference(a.p.density, scan.p.density), 1e-9);
  EXPECT_LT(largest_difference(a.p.x, scan.p.x), 1e-11);
  const std::vector<std::string> shear = {"time.end=0.1"};
  const AdaptiveRun c = adaptive("shear-decay.toml", shear, 0.02), e = adaptive("shear-decay.toml", shear, 0.5),
                    e2 = adaptive("shear-decay.toml", shear, 0.5, 2), sscan = adaptive("shear-decay.toml", shear, 0.0);
  EXPECT_GE(c.builds, 1u);
  expect_bitwise(c.p, e.p, "shear, skins 0.02 and 0.5");
  expect_bitwise(e.p, e2.p, "shear, 1 and 2 threads");
  EXPECT_LT(largest_difference(c.p.vx, sscan.p.vx), 1e-13);
  EXPECT_LT(largest_difference(c.p.density, sscan.p.density), 1e-12);
  const AdaptiveRun f = blast(0.001), k = blast(0.5), k2 = blast(0.5, 2), bscan = blast(0.0);
  std::printf("blast: %zu builds, %zu rescans (skin 0.001); %zu, %zu (skin 0.5)\n", f.builds, f.rescans, k.builds,
              k.rescans);
  EXPECT_GT(f.rescans, 0u);
  EXPECT_GT(f.builds, k.builds);
  expect_bitwise(f.p, k.p, "blast, skins 0.001 and 0.5");
  expect_bitwise(k.p, k2.p, "blast, 1 and 2 threads");
  EXPECT_LT(largest_difference(f.p.density, bscan.p.density), 1e-9);
  EXPECT_LT(largest_difference(f.p.smoothing_length, bscan.p.smoothing_length), 1e-9);
}
