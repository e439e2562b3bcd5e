// Kernels: normalisation and gradient in 1, 2 and 3 dimensions; the neighbour
// grid against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include <omp.h>

#include "sphdisc/kernel.hpp"
#include "sphdisc/neighbours.hpp"

using namespace sphdisc;

namespace {
// Integral of W over R^d by the radial quadrature S_d r^{d-1} (midpoint rule,
// 20000 intervals on [0, 2h]: error ~1e-9, far below the tolerance).
template <class K>
double integral(int dim, double h) {
  const Kernel<K> W(h, dim);
  const int n = 20000;
  const double dr = 2 * h / n;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * dr;
    const double shell = dim == 1 ? 2.0 : dim == 2 ? 2 * M_PI * r : 4 * M_PI * r * r;
    s += W.W(r) * shell * dr;
  }
  return s;
}
template <class K>
void check_gradient(int dim, double h) {
  const Kernel<K> W(h, dim);
  for (double q = 0.05; q < 2.0; q += 0.0731) {
    const double r = q * h, e = 1e-6 * h;
    const double fd = (W.W(r + e) - W.W(r - e)) / (2 * e);
    // Central difference error ~ e^2 W''' / 6: relative 1e-9 of the scale W/h.
    EXPECT_NEAR(W.dW_dr(r), fd, 1e-6 * W.W(0) / h) << "q = " << q << " dim " << dim;
  }
  EXPECT_EQ(W.W(2.0 * h), 0.0);
  EXPECT_EQ(W.dW_dr(2.0 * h), 0.0);
}
}  // namespace

TEST(Kernel, M4NormalisedIn1D2D3D) {
  for (int d = 1; d <= 3; ++d) EXPECT_NEAR(integral<M4CubicSpline>(d, 0.37), 1.0, 1e-7) << d;
}
TEST(Kernel, WendlandNormalisedIn1D2D3D) {
  EXPECT_NEAR(integral<WendlandC2Line>(1, 0.37), 1.0, 1e-7);
  EXPECT_NEAR(integral<WendlandC2>(2, 0.37), 1.0, 1e-7);
  EXPECT_NEAR(integral<WendlandC2>(3, 0.37), 1.0, 1e-7);
}
TEST(Kernel, GradientsMatchFiniteDifferences) {
  for (int d = 1; d <= 3; ++d) check_gradient<M4CubicSpline>(d, 0.2);
  check_gradient<WendlandC2Line>(1, 0.2);
  check_gradient<WendlandC2>(2, 0.2);
  check_gradient<WendlandC2>(3, 0.2);
}

namespace {
Particles random_particles(const Domain& d, std::size_t n, std::mt19937& rng) {
  Particles p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uniform_real_distribution<double> U[3] = {
        std::uniform_real_distribution<double>(d.box_min[0], d.box_max[0]),
        std::uniform_real_distribution<double>(d.box_min[1], d.box_max[1]),
        std::uniform_real_distribution<double>(d.box_min[2], d.box_max[2])};
    p.x[i] = U[0](rng);
    p.y[i] = d.dimensions > 1 ? U[1](rng) : 0;
    p.z[i] = d.dimensions > 2 ? U[2](rng) : 0;
  }
  return p;
}

// The j != i within `radius` of particle i, by testing every particle.
std::set<std::size_t> brute_force(const Particles& p, const Domain& d, std::size_t i, double radius) {
  std::set<std::size_t> slow;
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    double dx[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
    for (int k = 0; k < 3; ++k)
      if (d.periodic[k]) {
        const double L = d.box_max[k] - d.box_min[k];
        dx[k] -= L * std::round(dx[k] / L);
      }
    if (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2] < radius * radius) slow.insert(j);
  }
  return slow;
}

// for_each_neighbour finds each neighbour once, and collect() records the same pairs in
// the same order with the same separations: stored where a periodic axis shifts the
// searching point, else taken again from the positions by a list's readers
// (NeighbourList::for_each), to the same bits.
void search_equals_brute_force(const NeighbourGrid& g, const Particles& p, const Domain& d, double radius) {
  PairBuffer buf;
  bool periodic = false;
  for (int k = 0; k < d.dimensions; ++k) periodic |= d.periodic[k];
  NeighbourList list;
  list.set_domain(d);
  list.reset(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) list.record(g, p, i);
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::set<std::size_t> fast;
    std::vector<std::array<double, 5>> seen;
    g.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      EXPECT_TRUE(fast.insert(j).second);
      seen.push_back({static_cast<double>(j), dx, dy, dz, r2});
    });
    ASSERT_EQ(fast, brute_force(p, d, i, radius)) << "particle " << i;
    buf.used = 0;
    g.collect(p, i, buf);
    ASSERT_EQ(buf.used, seen.size());
    ASSERT_EQ(buf.separations, periodic);
    for (std::size_t k = 0; k < seen.size(); ++k)
      ASSERT_TRUE(buf.j[k] == seen[k][0] && buf.r2[k] == seen[k][4] &&
                  (!periodic || (buf.dx[k] == seen[k][1] && buf.dy[k] == seen[k][2] && buf.dz[k] == seen[k][3])));
    std::size_t k = 0;
    list.for_each(p, i, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      ASSERT_LT(k, seen.size());
      // Bitwise (memcmp: the sign of a zero too).
      const std::array<double, 5> got = {static_cast<double>(j), dx, dy, dz, r2};
      EXPECT_EQ(std::memcmp(got.data(), seen[k].data(), sizeof got), 0) << "particle " << i << ", pair " << k;
      ++k;
    });
    EXPECT_EQ(k, seen.size());
  }
}

// `divisions`: the cells per radius the grid must choose for this density.
void grid_equals_brute_force(const Domain& d, std::size_t n, double radius, unsigned seed, int divisions) {
  std::mt19937 rng(seed);
  const Particles p = random_particles(d, n, rng);
  NeighbourGrid g;
  g.build(p, radius, d);
  ASSERT_EQ(g.divisions(), divisions);
  search_equals_brute_force(g, p, d, radius);
}
}  // namespace

TEST(NeighbourGrid, EqualsBruteForceOpen3D) {
  Domain d;
  d.box_min[0] = -0.6; d.box_max[0] = 0.6;
  d.box_min[1] = -0.5; d.box_max[1] = 0.4;
  d.box_min[2] = -0.1; d.box_max[2] = 0.1;
  grid_equals_brute_force(d, 3000, 0.04, 1, 1);
  grid_equals_brute_force(d, 3000, 0.1, 5, 2);
}
TEST(NeighbourGrid, EqualsBruteForcePeriodic3D) {
  Domain d;
  for (int k = 0; k < 3; ++k) d.periodic[k] = true;
  grid_equals_brute_force(d, 3000, 0.12, 2, 1);
  grid_equals_brute_force(d, 3000, 0.16, 9, 2);
}
TEST(NeighbourGrid, EqualsBruteForceMixed2DAnd1D) {
  Domain d2;
  d2.dimensions = 2;
  d2.periodic[0] = true;
  grid_equals_brute_force(d2, 2000, 0.05, 3, 1);
  grid_equals_brute_force(d2, 2000, 0.08, 10, 2);
  Domain d1;
  d1.dimensions = 1;
  grid_equals_brute_force(d1, 500, 0.01, 4, 1);
  grid_equals_brute_force(d1, 500, 0.03, 11, 2);
}
// A periodic box only a few supports wide: the search wraps onto itself.
TEST(NeighbourGrid, EqualsBruteForceWhereTheSearchWraps) {
  Domain d;
  for (int k = 0; k < 3; ++k) d.periodic[k] = true;
  grid_equals_brute_force(d, 400, 0.3, 6, 2);
}
// A grid built with a margin (the block substeps'): after every particle moved by less than
// the margin, some beyond the grid's bounds, and some were moved to their new cells, the
// searches are still exact, and the cells around a particle hold all its neighbours.
TEST(NeighbourGrid, ExactWithinItsMargin) {
  for (const bool periodic : {false, true})
  for (const double radius : {0.06, 0.12}) {
    Domain d;
    for (int k = 0; k < 3; ++k) d.periodic[k] = periodic;
    std::mt19937 rng(periodic ? 7 : 8);
    Particles p = random_particles(d, 3000, rng);
    const double margin = 0.25 * radius;
    NeighbourGrid g;
    g.build(p, radius, d, nullptr, margin);
    ASSERT_EQ(g.divisions(), 1);
    std::uniform_real_distribution<double> step(-margin / std::sqrt(3.0), margin / std::sqrt(3.0));
    for (std::size_t i = 0; i < p.size(); ++i) {
      double* r[3] = {&p.x[i], &p.y[i], &p.z[i]};
      for (int k = 0; k < 3; ++k) {
        *r[k] += 0.999 * step(rng);
        if (periodic) *r[k] -= std::floor(*r[k]);
      }
      if (i % 3 == 0) g.rebin(i, p.x[i], p.y[i], p.z[i]);
    }
    search_equals_brute_force(g, p, d, radius);
    std::vector<char> in(g.cell_count());
    for (std::size_t i = 0; i < p.size(); i += 7) {
      std::fill(in.begin(), in.end(), 0);
      g.for_each_cell_around(p.x[i], p.y[i], p.z[i], 1, [&](std::size_t c) { in[c] = 1; });
      std::set<std::size_t> around;
      for (std::size_t c = 0; c < in.size(); ++c)
        if (in[c])
          for (std::size_t s = g.cell_begin(c); s < g.cell_end(c); ++s) around.insert(g.cell_order()[s]);
      for (std::size_t j : brute_force(p, d, i, radius)) ASSERT_TRUE(around.count(j)) << i << " " << j;
    }
  }
}

// A rebin into a full cell takes a slot from the nearest cell after it with room, each full
// cell between moving along by one. 50 particles are moved into one cell of a grid
// with a margin (far beyond its spare room of 1 + count / 32, within the slot each of the
// 64 cells after it gives), one by one, each to a different place in it: every rebin
// succeeds while the cells after it have room, every cell's slots then hold exactly the
// particles whose cell_of it is, and the searches equal brute force. Into the last cell,
// which has no cell after it, rebins are refused once its room is used up, and a refused
// rebin changes nothing.
TEST(NeighbourGrid, RebinIntoAFullCellTakesRoomFromTheCellsAfter) {
  for (const bool last : {false, true}) {
    Domain d;
    std::mt19937 rng(last ? 52 : 51);
    Particles p = random_particles(d, 3000, rng);
    const double radius = 0.1, margin = 0.25 * radius;
    NeighbourGrid g;
    g.build(p, radius, d, nullptr, margin);
    g.set_moved(margin);
    // The target: a cell in the middle of the box, or the last cell (the box's corner).
    const double at = last ? 0.999 : 0.5;
    const std::size_t target = g.cell_at(at, at, at);
    ASSERT_EQ(target == g.cell_count() - 1, last);
    const std::size_t room = g.cell_begin(target + 1) - g.cell_begin(target);
    std::uniform_real_distribution<double> jitter(-0.02, 0.02);
    std::size_t moved = 0, refused = 0;
    for (std::size_t i = 0; i < p.size() && moved < 50; ++i) {
      if (g.cell_of(i) == target) continue;
      double x = 0, y = 0, z = 0;
      do {
        x = at + jitter(rng);
        y = at + jitter(rng);
        z = at + jitter(rng);
      } while (g.cell_at(x, y, z) != target);
      const std::size_t from = g.cell_of(i), begin = g.cell_begin(target), end = g.cell_end(target);
      if (!g.rebin(i, x, y, z)) {
        ++refused;
        EXPECT_EQ(g.cell_of(i), from);
        EXPECT_EQ(g.cell_begin(target), begin);
        EXPECT_EQ(g.cell_end(target), end);
        continue;
      }
      p.x[i] = x;
      p.y[i] = y;
      p.z[i] = z;
      ++moved;
    }
    if (last) {
      EXPECT_GT(refused, 0u) << "the last cell took more than its room";
      EXPECT_EQ(g.cell_end(target) - g.cell_begin(target), room);
    } else {
      EXPECT_EQ(refused, 0u);
      EXPECT_EQ(moved, 50u);
      EXPECT_GT(g.cell_end(target) - g.cell_begin(target), room + 40);
    }
    std::vector<std::size_t> slot_cell(p.size(), g.cell_count());
    for (std::size_t c = 0; c < g.cell_count(); ++c) {
      ASSERT_LE(g.cell_begin(c), g.cell_end(c));
      ASSERT_LE(g.cell_end(c), g.cell_begin(c + 1));
      for (std::size_t s = g.cell_begin(c); s < g.cell_end(c); ++s) {
        ASSERT_EQ(slot_cell[g.cell_order()[s]], g.cell_count()) << "particle in two slots";
        slot_cell[g.cell_order()[s]] = c;
      }
    }
    for (std::size_t i = 0; i < p.size(); ++i) ASSERT_EQ(slot_cell[i], g.cell_of(i)) << "particle " << i;
    search_equals_brute_force(g, p, d, radius);
  }
}

// A grid with a margin and no periodic axis tests each slot's binned position, in single
// precision, before it reads the position now. Far from the origin (coordinates of 1000,
// where a float rounds by 3e-5, half a percent of a support of 0.012) the test must still
// drop no pair: with the particles where they were binned and no displacement allowed
// (set_moved(0)), after moves of up to the bound allowed, some of them rebinned (also for
// a search wider than the cells), and built again, when the spare room of the cells holds
// the earlier build's slots.
TEST(NeighbourGrid, BinnedTestDropsNoPairFarFromTheOrigin) {
  Domain d;
  for (int k = 0; k < 3; ++k) {
    d.box_min[k] = 1000.0;
    d.box_max[k] = 1000.12;
  }
  std::mt19937 rng(41);
  Particles p = random_particles(d, 4000, rng);
  const double radius = 0.012, margin = 0.25 * radius;
  NeighbourGrid g;
  g.build(p, radius, d, nullptr, margin);
  g.set_moved(0);
  search_equals_brute_force(g, p, d, radius);
  const double bound = 0.5 * margin;
  std::uniform_real_distribution<double> step(-bound / std::sqrt(3.0), bound / std::sqrt(3.0));
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] += 0.999 * step(rng);
    p.y[i] += 0.999 * step(rng);
    p.z[i] += 0.999 * step(rng);
    if (i % 4 == 0) g.rebin(i, p.x[i], p.y[i], p.z[i]);
  }
  g.set_moved(bound);
  search_equals_brute_force(g, p, d, radius);
  // A search wider than the cells (the rows of more than three cells): collect_within gives
  // for_each_within's pairs, in its order, and they are the brute force's.
  PairBuffer buf;
  for (std::size_t i = 0; i < p.size(); i += 13) {
    const double wide = 2.5 * radius;
    std::vector<std::array<double, 2>> seen;
    std::set<std::size_t> fast;
    g.for_each_within(p, p.x[i], p.y[i], p.z[i], wide, i, [&](std::size_t j, double, double, double, double r2) {
      fast.insert(j);
      seen.push_back({static_cast<double>(j), r2});
    });
    ASSERT_EQ(fast, brute_force(p, d, i, wide)) << "particle " << i;
    buf.used = 0;
    g.collect_within(p, i, wide, buf);
    ASSERT_EQ(buf.used, seen.size()) << "particle " << i;
    for (std::size_t k = 0; k < seen.size(); ++k) ASSERT_TRUE(buf.j[k] == seen[k][0] && buf.r2[k] == seen[k][1]);
  }
  // Built again where they are now: the spare room holds copies of the first build's.
  g.build(p, radius, d, nullptr, margin);
  g.set_moved(0);
  search_equals_brute_force(g, p, d, radius);
}

// A grid with a margin keeps each binned particle's cell (cell_of) through its builds and
// rebins: the cell whose slots hold the particle, also where a rebin found the new cell full.
// So the particles of a set of marked cells are the same whether read from the cells' slots
// or from one pass over the particles' cells (the two ways a block substep lists the
// particles it touches), for all particles and for a subset binned.
TEST(NeighbourGrid, CellOfIsTheCellWhoseSlotsHoldTheParticle) {
  for (const bool periodic : {false, true})
    for (const bool subset : {false, true}) {
      Domain d;
      for (int k = 0; k < 3; ++k) d.periodic[k] = periodic;
      std::mt19937 rng(periodic ? 31 : 32);
      Particles p = random_particles(d, 3000, rng);
      std::vector<std::size_t> which;
      std::vector<char> binned(p.size(), subset ? 0 : 1);
      for (std::size_t i = 0; i < p.size(); i += 2) {
        which.push_back(i);
        binned[i] = 1;
      }
      const double radius = 0.08, margin = 0.25 * radius;
      NeighbourGrid g;
      g.build(p, radius, d, subset ? &which : nullptr, margin);
      // Moves of up to three cells, so that some rebins find their new cell full (and take
      // room from the cells after it).
      std::uniform_real_distribution<double> step(-3 * radius, 3 * radius);
      std::size_t into_full = 0;
      for (std::size_t i = 0; i < p.size(); i += 3) {
        if (!binned[i]) continue;
        p.x[i] += step(rng);
        p.y[i] += step(rng);
        if (periodic) {
          p.x[i] -= std::floor(p.x[i]);
          p.y[i] -= std::floor(p.y[i]);
        }
        const std::size_t to = g.cell_at(p.x[i], p.y[i], p.z[i]);
        into_full += to != g.cell_of(i) && g.cell_end(to) == g.cell_begin(to + 1) ? 1 : 0;
        g.rebin(i, p.x[i], p.y[i], p.z[i]);
      }
      ASSERT_GT(into_full, 0u) << "no rebin found its cell full: the test does not reach that case";
      std::vector<std::size_t> slot_cell(p.size(), g.cell_count());
      for (std::size_t c = 0; c < g.cell_count(); ++c)
        for (std::size_t s = g.cell_begin(c); s < g.cell_end(c); ++s) slot_cell[g.cell_order()[s]] = c;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (binned[i]) ASSERT_EQ(g.cell_of(i), slot_cell[i]) << "particle " << i;
      // The cells around ten binned particles (at most 270 of the grid's 1000), marked; their
      // particles both ways.
      std::vector<char> marked(g.cell_count(), 0);
      for (std::size_t i = 0; i < p.size(); i += 302)
        if (binned[i]) g.for_each_cell_around(p.x[i], p.y[i], p.z[i], 1, [&](std::size_t c) { marked[c] = 1; });
      std::vector<std::size_t> by_slots, by_pass;
      for (std::size_t c = 0; c < g.cell_count(); ++c)
        if (marked[c])
          for (std::size_t s = g.cell_begin(c); s < g.cell_end(c); ++s) by_slots.push_back(g.cell_order()[s]);
      for (std::size_t i = 0; i < p.size(); ++i)
        if (binned[i] && marked[g.cell_of(i)]) by_pass.push_back(i);
      std::sort(by_slots.begin(), by_slots.end());
      ASSERT_GT(by_pass.size(), 100u);
      ASSERT_LT(by_pass.size(), p.size() / 2);
      ASSERT_EQ(by_slots, by_pass);
    }
}

// The counting sort on a team (grids of thousands of particles) against the definition of
// the serial one: every particle in the cell that holds it, the cells in index order with
// each cell's particles in ascending index (a stable sort), each cell's room (its count, and
// with a margin its spare room 1 + count / 32); and bit for bit the grid of one thread, with
// 2 and 3 threads, for all particles, a subset and a margin (then also after the same moves
// into other cells).
TEST(NeighbourGrid, SortOnATeamIsTheStableSerialSort) {
  const int before = omp_get_max_threads();
  for (const bool periodic : {false, true})
    for (const int variant : {0, 1, 2}) {  // all particles; every third; with a margin
      Domain d;
      for (int k = 0; k < 3; ++k) d.periodic[k] = periodic;
      std::mt19937 rng(periodic ? 21 : 22);
      Particles p = random_particles(d, 20000, rng);
      std::vector<std::size_t> subset;
      for (std::size_t i = 0; i < p.size(); i += 3) subset.push_back(i);
      const std::vector<std::size_t>* which = variant == 1 ? &subset : nullptr;
      const double radius = 0.1, margin = variant == 2 ? 0.02 : 0.0;
      std::vector<NeighbourGrid> grids;
      for (const int threads : {1, 2, 3}) {
        omp_set_num_threads(threads);
        grids.emplace_back();
        grids.back().build(p, radius, d, which, margin);
      }
      omp_set_num_threads(before);
      const NeighbourGrid& g = grids[0];
      // The definition, from the one-thread grid.
      std::vector<std::size_t> binned = which ? subset : std::vector<std::size_t>(p.size());
      if (!which)
        for (std::size_t i = 0; i < p.size(); ++i) binned[i] = i;
      std::vector<char> seen(p.size(), 0);
      std::size_t at = 0;
      for (std::size_t c = 0; c < g.cell_count(); ++c) {
        ASSERT_EQ(g.cell_begin(c), at);
        const std::size_t count = g.cell_end(c) - g.cell_begin(c);
        for (std::size_t s = g.cell_begin(c); s < g.cell_end(c); ++s) {
          const std::size_t i = g.cell_order()[s];
          ASSERT_FALSE(seen[i]);
          seen[i] = 1;
          if (s > g.cell_begin(c)) ASSERT_LT(g.cell_order()[s - 1], i);
          std::size_t own = g.cell_count();
          g.for_each_cell_around(p.x[i], p.y[i], p.z[i], 0, [&](std::size_t cell) { own = cell; });
          ASSERT_EQ(own, c) << "particle " << i;
        }
        at += margin > 0 ? count + 1 + count / 32 : count;
      }
      for (std::size_t i : binned) ASSERT_TRUE(seen[i]);
      ASSERT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(binned.size()));
      // The same moves rebinned in each grid (the slots the sort wrote) leave them equal.
      if (margin > 0)
        for (std::size_t i = 0; i < p.size(); i += 5) {
          const double x = p.x[i] + 0.015, y = p.y[i] - 0.01;
          bool moved[3];
          for (int t = 0; t < 3; ++t) moved[t] = grids[t].rebin(i, x, y, p.z[i]);
          ASSERT_TRUE(moved[1] == moved[0] && moved[2] == moved[0]);
        }
      for (int t = 1; t < 3; ++t) {
        ASSERT_EQ(grids[t].cell_count(), g.cell_count());
        ASSERT_EQ(grids[t].cell_order(), g.cell_order()) << t + 1 << " threads";
        for (std::size_t c = 0; c < g.cell_count(); ++c)
          ASSERT_TRUE(grids[t].cell_begin(c) == g.cell_begin(c) && grids[t].cell_end(c) == g.cell_end(c));
      }
    }
}
