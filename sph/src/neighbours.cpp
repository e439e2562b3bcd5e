#include "sphdisc/neighbours.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>

#include <sys/mman.h>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include "team.hpp"
#include "vector_clones.hpp"

namespace sphdisc {

void* allocate_pair_storage(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  if (bytes < 2 * kHuge) {
    void* p = std::malloc(std::max<std::size_t>(bytes, 1));
    if (!p) throw std::bad_alloc();
    return p;
  }
  const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
  void* p = std::aligned_alloc(kHuge, rounded);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: ignored where unsupported
#endif
  return p;
}

void free_pair_storage(void* p) noexcept { std::free(p); }

void PairBuffer::grow(std::size_t need) {
  const std::size_t n = std::max(2 * j.size(), need + 1024);
  auto regrow = [&](auto& v, bool keep) {
    std::remove_reference_t<decltype(v)> w;
    w.resize(n);  // default-initialised (PairStorage): no page touched
    if (keep) std::copy(v.data(), v.data() + used, w.data());
    v.swap(w);
  };
  regrow(j, true);
  regrow(r2, true);
  for (auto* v : {&dx, &dy, &dz}) regrow(*v, any_separations);
}

namespace {
// The spare room of a cell of `count` particles in a grid built with a
// margin. Between builds a cell's particles move out about as often as others
// move in (no particle moves further than the margin: a third of a cell for
// the block substeps' margin of half a support), and a full
// cell borrows a slot from the cells after it (make_room), so a slot and a
// thirty-second suffice; every spare slot inside a row costs the searches a
// test. Measured in docs/performance.md against 2 + count / 2.
std::size_t spare_room(std::size_t count) { return 1 + count / 32; }

// Cell width >= `radius` (the width asked for). Keep the number of cells bounded by ~4N + 1e5 so a
// few far-flung particles cannot blow up memory: wider cells stay correct.
double cell_width(const double lo[3], const double hi[3], std::size_t n, double radius, const Domain& d) {
  const int dim = d.dimensions;
  double cell = radius;
  for (int pass = 0; pass < 64; ++pass) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      if (k >= dim) continue;
      cells *= d.periodic[k] ? std::max(1.0, std::floor((hi[k] - lo[k]) / cell))
                             : std::floor((hi[k] - lo[k]) / cell) + 1;
    }
    if (cells <= 4.0 * n + 1e5) break;
    cell *= 1.25;
  }
  return cell;
}

// NeighbourGrid::divisions() for n particles in the box [lo, hi] (an axis
// thinner than the reach counts as one reach).
int cell_divisions(const double lo[3], const double hi[3], std::size_t n, double reach, const Domain& d) {
  double cells = 1;
  for (int k = 0; k < d.dimensions && k < 3; ++k) cells *= std::max(1.0, (hi[k] - lo[k]) / reach);
  return static_cast<double>(n) >= NeighbourGrid::kDenseCell * cells ? 2 : 1;
}
}  // namespace

double NeighbourGrid::widest_cell(const GridBounds& b, double radius, const Domain& d) {
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    const bool periodic = d.periodic[k] && k < d.dimensions;
    lo[k] = periodic ? d.box_min[k] : b.lo[k];
    hi[k] = periodic ? d.box_max[k] : b.hi[k];
  }
  const double cell = cell_width(lo, hi, b.n, radius / cell_divisions(lo, hi, b.n, radius, d), d);
  double widest = cell;
  for (int k = 0; k < d.dimensions && k < 3; ++k)
    if (d.periodic[k]) {
      const double len = hi[k] - lo[k];
      widest = std::max(widest, len / std::max(1.0, std::floor(len / cell)));
    }
  return widest;
}

void NeighbourGrid::build(const Particles& p, double radius, const Domain& d,
                          const std::vector<std::size_t>* subset, double margin, const GridBounds* bounds) {
  radius_ = radius;
  radius_sq_ = radius * radius;
  margin_ = margin;
  slack_ = margin;
  dim_ = d.dimensions;
  const std::size_t n = subset ? subset->size() : p.size();
  auto index = [&](std::size_t k) { return subset ? (*subset)[k] : k; };
  double lo[3], hi[3];
  bool measure[3];
  for (int k = 0; k < 3; ++k) {
    periodic_[k] = d.periodic[k] && k < dim_;
    measure[k] = !periodic_[k] && !bounds;
    lo[k] = periodic_[k] ? d.box_min[k] : bounds ? bounds->lo[k] : std::numeric_limits<double>::max();
    hi[k] = periodic_[k] ? d.box_max[k] : bounds ? bounds->hi[k] : -std::numeric_limits<double>::max();
  }
  if (measure[0] || measure[1] || measure[2]) {
    // The particles' bounds along the open axes, all in one pass (a min and
    // a max: exact in any order), on the team only for many particles.
    double a[3] = {lo[0], lo[1], lo[2]}, b[3] = {hi[0], hi[1], hi[2]};
    auto bound = [&](std::size_t k, double* mins, double* maxs) {
      const std::size_t i = index(k);
      const double r[3] = {p.x[i], p.y[i], p.z[i]};
      for (int c = 0; c < 3; ++c)
        if (measure[c]) {
          mins[c] = std::min(mins[c], r[c]);
          maxs[c] = std::max(maxs[c], r[c]);
        }
    };
    if (team_runs(n, kSortTeamFrom)) {
#pragma omp parallel for schedule(static) reduction(min : a[:3]) reduction(max : b[:3])
      for (std::size_t k = 0; k < n; ++k) bound(k, a, b);
    } else {
      for (std::size_t k = 0; k < n; ++k) bound(k, a, b);
    }
    for (int k = 0; k < 3; ++k)
      if (measure[k]) {
        lo[k] = n ? a[k] : 0.0;
        hi[k] = n ? b[k] : 0.0;
      }
  }
  const std::size_t count = bounds ? bounds->n : n;
  divisions_ = margin > 0 ? 1 : cell_divisions(lo, hi, count, radius + margin, d);
  const double cell = cell_width(lo, hi, count, (radius + margin) / divisions_, d);
  for (int k = 0; k < 3; ++k) {
    lo_[k] = lo[k];
    length_[k] = hi[k] - lo[k];
    half_[k] = 0.5 * length_[k];
    if (k >= dim_) {
      n_[k] = 1;
      inv_cell_[k] = 0;
    } else if (periodic_[k]) {
      n_[k] = std::max(1, static_cast<int>(std::floor(length_[k] / cell)));
      inv_cell_[k] = n_[k] / length_[k];
    } else {
      n_[k] = static_cast<int>(std::floor(length_[k] / cell)) + 1;
      inv_cell_[k] = 1.0 / cell;
    }
  }
  narrowest_ = HUGE_VAL;
  for (int k = 0; k < dim_; ++k)
    if (n_[k] > 1) narrowest_ = std::min(narrowest_, 1.0 / inv_cell_[k]);
  const std::size_t ncell = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  const bool spare = margin > 0;
  spare_ = spare;
  // The binned copies where something reads them: the scan's test (no
  // periodic axis, AVX-512) and, with a margin, the wake-up's displacement.
  binned_scan_ = !(periodic_[0] || periodic_[1] || periodic_[2]) && binned_test_pays();
  keep_binned_ = spare || binned_scan_;
  binned_extent_ = 0;
  for (int k = 0; k < 3; ++k) binned_extent_ = std::max({binned_extent_, std::abs(lo[k]), std::abs(hi[k])});
  if (!spare) {  // (a grid with spare room sizes them below, keeping their storage)
    slot_.clear();
    cell_of_.clear();
  }
  // Counting sort: stable, deterministic, O(N + cells). With a margin, each
  // cell gets spare room for particles rebinned into it (rebin).
  const std::size_t threads = team_runs(n, kSortTeamFrom) ? static_cast<std::size_t>(omp_get_max_threads()) : 1;
  if (threads > 1 && ncell * threads <= 4 * n) {
    sort_on_team(p, subset, ncell, threads);
    return;
  }
  // (A member: a grid rebuilt every few block substeps allocates nothing.
  // Cell indices fit 32 bits: cell_width bounds the cells by ~4N.)
  std::vector<std::uint32_t>& cell_of = binned_cell_;
  cell_of.resize(n);
  std::uint32_t* const cof = cell_of.data();
  team_for(n, [&](std::size_t k) { cof[k] = static_cast<std::uint32_t>(cell_index(p, index(k))); });
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cof[i] + 1];
  // Each cell's start and (empty) end in one pass over the cells, whose count
  // can be tens of times the particles' (a thin disc in a tall box).
  cell_end_.resize(ncell);
  std::size_t at = 0;
  for (std::size_t c = 0; c < ncell; ++c) {
    const std::size_t count = cell_start_[c + 1];
    cell_end_[c] = at;
    at += spare ? count + spare_room(count) : count;
    cell_start_[c + 1] = at;
  }
  // Not cleared: every slot before a cell's end is written below, and the
  // spare room, and the slot and cell of a particle not binned, are never
  // read (rebin takes binned particles).
  order_.resize(cell_start_[ncell]);
  if (!spare) {
    if (!keep_binned_) {
      for (std::size_t k = 0; k < n; ++k) order_[cell_end_[cof[k]]++] = index(k);
      return;
    }
    size_binned();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = index(k), s = cell_end_[cof[k]]++;
      order_[s] = i;
      bin_copy(s, i, p.x[i], p.y[i], p.z[i]);
    }
    return;
  }
  std::size_t top = 0;
  for (std::size_t k = 0; k < n; ++k) top = std::max(top, index(k) + 1);
  slot_.resize(top);
  cell_of_.resize(top);
  size_binned();
  mark_spare_room();
  // Each particle's slot and cell as it is placed (the same as a pass over
  // the cells after it).
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = index(k), s = cell_end_[cof[k]]++;
    order_[s] = i;
    slot_[i] = s;
    cell_of_[i] = cof[k];
    bin_copy(s, i, p.x[i], p.y[i], p.z[i]);
  }
}

// The binned copies sized for order_.
void NeighbourGrid::size_binned() {
  binned_x_.resize(order_.size());
  binned_y_.resize(order_.size());
  binned_z_.resize(order_.size());
  binned_j_.resize(order_.size());
}

// Every slot binned infinitely far along x, before the particles' slots are
// written: the spare room stays so (rebin keeps it), and a test of the binned
// copies over a row of cells, spare room and all, keeps none of it. One fill,
// not a loop per cell: a grid may have tens of times more cells than
// particles.
void NeighbourGrid::mark_spare_room() { std::fill(binned_x_.begin(), binned_x_.end(), HUGE_VALF); }

// The counting sort of build() by a team, in the order of the serial one:
// thread t counts its static share of the particles per cell; the cells are
// then split between the threads, each of which sizes its cells, and after
// the prefix sum of those blocks places its cells and, in each, every
// thread's first slot (thread 0's particles first, as they come first in
// the serial pass); each thread then writes its share's particles. No pass
// over N or over the cells is serial.
void NeighbourGrid::sort_on_team(const Particles& p, const std::vector<std::size_t>* subset, std::size_t ncell,
                                 std::size_t threads) {
  const std::size_t n = subset ? subset->size() : p.size();
  auto index = [&](std::size_t k) { return subset ? (*subset)[k] : k; };
  const bool spare = spare_;
  thread_local std::vector<std::size_t> cell_of, count, block;
  cell_of.resize(n);
  count.resize(threads * ncell);
  block.assign(threads + 1, 0);
  cell_start_.resize(ncell + 1);
  cell_end_.resize(ncell);
  std::size_t top = 0;
  std::vector<std::size_t>& order = order_;
  // (thread_local: the team's threads name the calling thread's vectors.)
  std::size_t* const cof = cell_of.data();
  std::size_t* const cnt = count.data();
  std::size_t* const blk = block.data();
#pragma omp parallel num_threads(static_cast<int>(threads)) reduction(max : top)
  {
    const std::size_t T = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t lo = n * t / T, hi = n * (t + 1) / T;
    const std::size_t c_lo = ncell * t / T, c_hi = ncell * (t + 1) / T;
    std::size_t* const mine = cnt + t * ncell;
    std::fill(mine, mine + ncell, std::size_t{0});
    for (std::size_t k = lo; k < hi; ++k) {
      const std::size_t i = index(k);
      cof[k] = cell_index(p, i);
      ++mine[cof[k]];
      top = std::max(top, i + 1);
    }
#pragma omp barrier
    // The room of each of my cells (its count, and the spare room), summed.
    std::size_t room = 0;
    for (std::size_t c = c_lo; c < c_hi; ++c) {
      std::size_t total = 0;
      for (std::size_t u = 0; u < T; ++u) total += cnt[u * ncell + c];
      cell_end_[c] = total;
      room += spare ? total + spare_room(total) : total;
    }
    blk[t + 1] = room;
#pragma omp barrier
    std::size_t at = 0;
    for (std::size_t u = 0; u < t; ++u) at += blk[u + 1];
    for (std::size_t c = c_lo; c < c_hi; ++c) {
      const std::size_t total = cell_end_[c];
      cell_start_[c] = at;
      std::size_t slot = at;
      for (std::size_t u = 0; u < T; ++u) {
        const std::size_t m = cnt[u * ncell + c];
        cnt[u * ncell + c] = slot;
        slot += m;
      }
      cell_end_[c] = at + total;
      at += spare ? total + spare_room(total) : total;
    }
    if (t + 1 == T) cell_start_[ncell] = at;
#pragma omp barrier
#pragma omp single
    order.assign(cell_start_[ncell], 0);
    for (std::size_t k = lo; k < hi; ++k) order[mine[cof[k]]++] = index(k);
  }
  if (!keep_binned_) return;  // (a margin keeps them)
  size_binned();
  if (!spare) {
#pragma omp parallel for schedule(static) num_threads(static_cast<int>(threads))
    for (std::size_t s = 0; s < order_.size(); ++s) {
      const std::size_t i = order_[s];
      bin_copy(s, i, p.x[i], p.y[i], p.z[i]);
    }
    return;
  }
  slot_.assign(top, 0);
  cell_of_.assign(top, 0);
  mark_spare_room();
#pragma omp parallel for schedule(static) num_threads(static_cast<int>(threads))
  for (std::size_t c = 0; c < ncell; ++c)
    for (std::size_t s = cell_start_[c]; s < cell_end_[c]; ++s) {
      const std::size_t i = order_[s];
      slot_[i] = s;
      cell_of_[i] = static_cast<std::uint32_t>(c);
      bin_copy(s, i, p.x[i], p.y[i], p.z[i]);
    }
}

// A slot for one more particle in full cell c: the nearest cell after it
// (within kRoomReach cells) with spare room gives up its last free slot, and
// each full cell between moves along by one, its first particle to its end
// (the slots of a row stay contiguous, each cell's particles in one run).
// False, and nothing changed, where no cell that near has room.
bool NeighbourGrid::make_room(std::size_t c) {
  constexpr std::size_t kRoomReach = 64;
  const std::size_t ncell = cell_end_.size();
  std::size_t d = c + 1;
  while (d < ncell && d - c <= kRoomReach && cell_end_[d] == cell_start_[d + 1]) ++d;
  if (d >= ncell || d - c > kRoomReach) return false;
  for (std::size_t k = d; k > c; --k) {
    const std::size_t first = cell_start_[k]++, end = cell_end_[k]++;
    if (first == end) continue;  // an empty cell: its room moves along
    order_[end] = order_[first];
    binned_x_[end] = binned_x_[first];
    binned_y_[end] = binned_y_[first];
    binned_z_[end] = binned_z_[first];
    binned_j_[end] = binned_j_[first];
    slot_[order_[end]] = end;
  }
  return true;  // (c's new slot, c + 1's first before, is filled at once by rebin)
}

bool NeighbourGrid::rebin(std::size_t j, std::size_t to, double x, double y, double z) {
  const std::size_t from = cell_of_[j];
  if (to != from) {
    if (cell_end_[to] == cell_start_[to + 1] && !make_room(to)) return false;
    // Out of `from`: its last particle takes j's place.
    const std::size_t s = slot_[j], last = --cell_end_[from];
    order_[s] = order_[last];
    binned_x_[s] = binned_x_[last];
    binned_y_[s] = binned_y_[last];
    binned_z_[s] = binned_z_[last];
    binned_j_[s] = binned_j_[last];
    binned_x_[last] = HUGE_VALF;  // spare room now
    slot_[order_[s]] = s;
    order_[cell_end_[to]] = j;
    slot_[j] = cell_end_[to]++;
    cell_of_[j] = static_cast<std::uint32_t>(to);
  }
  bin_copy(slot_[j], j, x, y, z);
  binned_extent_ = std::max({binned_extent_, std::abs(x), std::abs(y), std::abs(z)});
  return true;
}

namespace {
// The largest support_per_h h among `members` (a max: exact in any order); on
// the team only for a level of many (a region costs more than a few members).
double largest_support(const Particles& p, const std::vector<std::size_t>& members, double support_per_h) {
  double s = 0;
  const std::size_t m = members.size();
  if (!team_runs(m, kSortTeamFrom)) {
    for (std::size_t k = 0; k < m; ++k) s = std::max(s, support_per_h * p.smoothing_length[members[k]]);
    return s;
  }
#pragma omp parallel for reduction(max : s) schedule(static)
  for (std::size_t k = 0; k < m; ++k) s = std::max(s, support_per_h * p.smoothing_length[members[k]]);
  return s;
}
}  // namespace

void LevelGrid::build(const Particles& p, const Domain& d, double support_per_h, const SpreadFigures* run) {
  support_per_h_ = support_per_h;
  const std::size_t n = p.size();
  double h_min = std::numeric_limits<double>::max();
  if (run) h_min = run->h_min;
  else
    for (std::size_t i = 0; i < n; ++i) h_min = std::min(h_min, p.smoothing_length[i]);
  const std::size_t total = run ? run->bounds.n : n;
  const double w0 = support_per_h * (total ? h_min : 1.0);
  // Level L: support in (w0 2^(L-1), w0 2^L].
  auto level = [&](double s) {
    int L = 0;
    while (w0 * std::ldexp(1.0, L) < s && L < 60) ++L;
    return L;
  };
  std::vector<int> level_of(n);
  int top = 0;
#pragma omp parallel for reduction(max : top) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    level_of[i] = level(support_per_h * p.smoothing_length[i]);
    top = std::max(top, level_of[i]);
  }
  if (run) top = std::max(top, level(support_per_h * run->h_max));
  levels_.assign(total ? top + 1 : 0, Level{});
  for (std::size_t i = 0; i < n; ++i) levels_[level_of[i]].members.push_back(i);
  std::vector<GridBounds> spread;  // each level's over the run (with `run`)
  if (run) {
    // Each level's largest support, bounds and count over the owned particles
    // of every process: v = -support, lo, -hi per level (minima), then the
    // counts (sums).
    const std::size_t nl = levels_.size();
    std::vector<double> v(8 * nl, 0.0);
    for (std::size_t L = 0; L < nl; ++L)
      for (int k = 0; k < 7; ++k) v[7 * L + k] = k == 0 ? 0.0 : std::numeric_limits<double>::max();
    for (std::size_t i : *run->owned) {
      const std::size_t L = static_cast<std::size_t>(level_of[i]);
      double* o = v.data() + 7 * L;
      const double x[3] = {p.x[i], p.y[i], p.z[i]};
      o[0] = std::min(o[0], -support_per_h * p.smoothing_length[i]);
      for (int k = 0; k < 3; ++k) {
        o[1 + k] = std::min(o[1 + k], x[k]);
        o[4 + k] = std::min(o[4 + k], -x[k]);
      }
      v[7 * nl + L] += 1.0;
    }
    run->reduce(v, static_cast<int>(7 * nl));
    spread.resize(nl);
    for (std::size_t L = 0; L < nl; ++L) {
      levels_[L].support = -v[7 * L];
      spread[L].n = static_cast<std::size_t>(v[7 * nl + L]);
      for (int k = 0; k < 3; ++k) {
        spread[L].lo[k] = v[7 * L + 1 + k];
        spread[L].hi[k] = -v[7 * L + 4 + k];
      }
    }
  } else {
    for (Level& l : levels_) l.support = largest_support(p, l.members, support_per_h);
  }
  // Gather grid: cells as wide as the 90th percentile of the supports, or
  // half as wide (NeighbourGrid::divisions()), so that nine in ten particles
  // search 3^d cells or those of a 5^d block that their support reaches.
  double wide = 1.0;
  if (run) {
    if (total) {
      std::vector<double> h;
      h.reserve(run->owned->size());
      for (std::size_t i : *run->owned) h.push_back(p.smoothing_length[i]);
      wide = run->select(h, std::min(total - 1, (total * 9) / 10), run->h_min, run->h_max);
    }
    all_.build(p, support_per_h * wide, d, nullptr, 0.0, &run->bounds);
  } else {
    std::vector<double> h(p.smoothing_length);
    if (!h.empty()) {
      const std::size_t k = std::min(h.size() - 1, (h.size() * 9) / 10);
      std::nth_element(h.begin(), h.begin() + k, h.end());
      wide = h[k];
    }
    all_.build(p, support_per_h * wide, d);
  }
  // Each level's cells as wide as its largest support (or half): a scatter
  // query visits 3^d (5^d) cells, most skipped by their cell support.
  for (std::size_t L = 0; L < levels_.size(); ++L) {
    Level& l = levels_[L];
    if (l.members.empty()) continue;
    l.grid.build(p, l.support, d, &l.members, 0.0, run ? &spread[L] : nullptr);
    l.grid.set_cell_support(p, support_per_h);
  }
}

void LevelGrid::update_support(const Particles& p, const SpreadFigures* run) {
  if (run) {
    // The largest over every process's particles of the level (the halo's h
    // were refreshed from their owners: a maximum, exact in any order).
    std::vector<double> v(levels_.size());
    for (std::size_t L = 0; L < levels_.size(); ++L) v[L] = -largest_support(p, levels_[L].members, support_per_h_);
    run->reduce(v, static_cast<int>(v.size()));
    for (std::size_t L = 0; L < levels_.size(); ++L) levels_[L].support = -v[L];
  }
  for (Level& l : levels_) {
    if (!run) l.support = largest_support(p, l.members, support_per_h_);
    if (!l.members.empty()) l.grid.set_cell_support(p, support_per_h_);
  }
}

void NeighbourGrid::set_cell_support(const Particles& p, double support_per_h) {
  const std::size_t ncell = cell_count();
  cell_support_.assign(ncell, 0.0);
  // A maximum per cell: exact in any order; on the team for a grid of many
  // particles (a level of a few would pay a region for nothing).
  auto one = [&](std::size_t c) {
    for (std::size_t s = cell_start_[c]; s < cell_end_[c]; ++s)
      cell_support_[c] = std::max(cell_support_[c], support_per_h * p.smoothing_length[order_[s]]);
  };
  if (team_runs(order_.size(), kSortTeamFrom)) team_for(ncell, one);
  else
    for (std::size_t c = 0; c < ncell; ++c) one(c);
}

void NeighbourList::reset(std::size_t n) {
  // Indices are stored in 32 bits ([sph] max_particles is at most 2e9).
  if (n >= kNone) throw std::length_error("NeighbourList: more than 2^32 - 1 particles");
  // As many buffers as the largest team so far: a block step runs some
  // substeps on one thread, and a smaller team keeps the others' memory.
  const std::size_t threads = std::max(static_cast<std::size_t>(omp_get_max_threads()), recorded_.size());
  if (where_.size() == n && recorded_.size() == threads) {
    for (auto& r : recorded_) {
      for (std::size_t i : r.list) where_[i] = Where{};
      r.list.clear();
    }
  } else {
    where_.assign(n, Where{});
    recorded_.assign(threads, {});
  }
  buffers_.resize(threads);
  for (PairBuffer& b : buffers_) b.used = 0;
}

PairBuffer& NeighbourList::buffer() { return buffers_[static_cast<std::size_t>(omp_get_thread_num())]; }

void NeighbourList::set(std::size_t i, std::size_t start) { set(i, start, 0.0); }

void NeighbourList::set(std::size_t i, std::size_t start, double radius) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  where_[i] = Where{start, static_cast<std::uint32_t>(t), static_cast<std::uint32_t>(buffers_[t].used - start), radius,
                    buffers_[t].separations};
  recorded_[t].list.push_back(i);
}

void NeighbourList::record(const NeighbourGrid& grid, const Particles& p, std::size_t i) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  PairBuffer& b = buffers_[t];
  const std::size_t start = b.used;
  grid.collect(p, i, b);
  where_[i] = Where{start, static_cast<std::uint32_t>(t), static_cast<std::uint32_t>(b.used - start), 0.0,
                    b.separations};
  recorded_[t].list.push_back(i);
}

std::size_t NeighbourList::pairs() const {
  std::size_t n = 0;
  for (const PairBuffer& b : buffers_) n += b.used;
  return n;
}

namespace {
// One particle's candidates as the grid scan found them.
PairBuffer& candidate_scratch() {
  thread_local PairBuffer s;
  return s;
}

#if defined(__GNUC__) && defined(__x86_64__) && !defined(SPHDISC_NATIVE_BUILD)
#define SPHDISC_COMPRESS_512 1
// The neighbours (b2 < r2max) of len <= 64 candidates kept at out[n..], as
// the scalar loop in take_pairs keeps them, 8 at a time with AVX-512's
// compresses (moves only: the same bits; out has room for 8 beyond the
// last candidate). Returns the new n.
__attribute__((target("avx512f"))) std::size_t compress_512(const std::uint32_t* cj, const double* b2,
                                                             std::size_t len, double r2max, PairBuffer& out,
                                                             std::size_t n) {
  std::uint32_t* oj = out.j.data();
  double* o2 = out.r2.data();
  const __m512d limit = _mm512_set1_pd(r2max);
  for (std::size_t k = 0; k < len; k += 8) {
    const __mmask8 lanes = static_cast<__mmask8>(len - k >= 8 ? 0xff : (1u << (len - k)) - 1);
    const __m512d r2 = _mm512_load_pd(b2 + k);
    const __mmask8 in = _mm512_mask_cmp_pd_mask(lanes, r2, limit, _CMP_LT_OQ);
    const __m512i j = _mm512_maskz_loadu_epi32(static_cast<__mmask16>(lanes), cj + k);
    // Compressed in registers and stored whole (8 lanes, the ones beyond
    // the kept overwritten by the next block or left unused): a compressing
    // store to memory is microcoded on this CPU (AMD Zen), several times slower.
    _mm512_mask_storeu_epi32(oj + n, static_cast<__mmask16>(0xff),
                             _mm512_maskz_compress_epi32(static_cast<__mmask16>(in), j));  // the low 8 lanes
    _mm512_storeu_pd(o2 + n, _mm512_maskz_compress_pd(in, r2));
    n += static_cast<std::size_t>(__builtin_popcount(in));
  }
  return n;
}
// (At static initialisation: the CPU model is read first.) SPHDISC_NO_AVX512
// set and not empty takes the other loops, as on a CPU without AVX-512 (the
// tests run them so; the results are the same bits).
const bool kCompress512 = [] {
  __builtin_cpu_init();
  const char* off = std::getenv("SPHDISC_NO_AVX512");
  return __builtin_cpu_supports("avx512f") != 0 && !(off && *off);
}();
#endif

// out[n..] = the pairs of i's candidates c[0..m) closer than sqrt(r2max) at
// p's positions, with |r_ij|^2 for (dx, dy, dz) = r_i - r_j, each the
// minimum image (half = infinity along an axis that is not periodic, where
// it leaves dx as it is): the separations a list's readers take again
// (NeighbourList::View::separation), so they are not stored. A block of
// candidates at a time: their separations (a loop the compiler vectorises
// with gathers), then the neighbours kept (no branch per pair).
SPHDISC_VECTOR_CLONES std::size_t take_pairs(const double* x, const double* y, const double* z, std::size_t i,
                                             const std::uint32_t* c, std::size_t m, const double length[3],
                                             const double half[3], double r2max, PairBuffer& out,
                                             std::size_t n) {
  const double xi = x[i], yi = y[i], zi = z[i];
  const double lx = length[0], ly = length[1], lz = length[2], hx = half[0], hy = half[1], hz = half[2];
  constexpr std::size_t kBlock = 64;
  alignas(64) double b2[kBlock];
  std::uint32_t* oj = out.j.data();
  double* o2 = out.r2.data();
  out.separations = false;
  for (std::size_t base = 0; base < m; base += kBlock) {
    const std::size_t len = std::min(kBlock, m - base);
    const std::uint32_t* cj = c + base;
    for (std::size_t k = 0; k < len; ++k) {
      double dx = xi - x[cj[k]], dy = yi - y[cj[k]], dz = zi - z[cj[k]];
      dx = nearest_image(dx, hx, lx);
      dy = nearest_image(dy, hy, ly);
      dz = nearest_image(dz, hz, lz);
      b2[k] = dx * dx + dy * dy + dz * dz;
    }
#ifdef SPHDISC_COMPRESS_512
    if (kCompress512) {
      n = compress_512(cj, b2, len, r2max, out, n);
      continue;
    }
#endif
    for (std::size_t k = 0; k < len; ++k) {
      oj[n] = cj[k];
      o2[n] = b2[k];
      n += static_cast<std::size_t>(b2[k] < r2max);
    }
  }
  return n;
}

#ifdef SPHDISC_COMPRESS_512
// Appends to out[n..] the particles bj[s] of the slots [b, e) whose binned
// positions (bx, by, bz)[s] lie closer than sqrt(limit) to (xi, yi, zi),
// but not `skip`, in slot order; returns the new n. 16 slots at a time (the
// kept indices compressed in registers and stored whole, as in compress_512:
// out has room for 16 beyond the last slot).
__attribute__((target("avx512f"))) std::size_t binned_within_512(const float* bx, const float* by,
                                                                  const float* bz, const std::uint32_t* bj,
                                                                  std::size_t b, std::size_t e, float xi,
                                                                  float yi, float zi, float limit,
                                                                  std::uint32_t skip, std::uint32_t* out,
                                                                  std::size_t n) {
  const __m512 px = _mm512_set1_ps(xi), py = _mm512_set1_ps(yi), pz = _mm512_set1_ps(zi);
  const __m512 bound = _mm512_set1_ps(limit);
  const __m512i self = _mm512_set1_epi32(static_cast<int>(skip));
  for (std::size_t s = b; s < e; s += 16) {
    const __mmask16 lanes = static_cast<__mmask16>(e - s >= 16 ? 0xffff : (1u << (e - s)) - 1);
    const __m512 dx = _mm512_sub_ps(px, _mm512_maskz_loadu_ps(lanes, bx + s));
    const __m512 dy = _mm512_sub_ps(py, _mm512_maskz_loadu_ps(lanes, by + s));
    const __m512 dz = _mm512_sub_ps(pz, _mm512_maskz_loadu_ps(lanes, bz + s));
    const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), _mm512_mul_ps(dz, dz));
    const __m512i j = _mm512_maskz_loadu_epi32(lanes, bj + s);
    const __mmask16 in = _mm512_mask_cmpneq_epi32_mask(_mm512_mask_cmp_ps_mask(lanes, d2, bound, _CMP_LT_OQ), j, self);
    _mm512_storeu_si512(out + n, _mm512_maskz_compress_epi32(in, j));
    n += static_cast<std::size_t>(__builtin_popcount(in));
  }
  return n;
}
#endif
}  // namespace

bool NeighbourGrid::binned_test_pays() {
#ifdef SPHDISC_COMPRESS_512
  return kCompress512;
#else
  return false;
#endif
}

void NeighbourGrid::collect_binned(const Particles& p, std::size_t i, double reach, double r2max,
                                   PairBuffer& out) const {
#ifdef SPHDISC_COMPRESS_512
  // A neighbour now lies within reach (the radius and the displacement
  // bound, slack_) of i where it was binned. The candidates that pass the
  // test of the binned copies keep their slot order, and take_pairs keeps
  // those closer than sqrt(r2max) now with the expressions of compact_cells:
  // the same pairs, in the same order, with the same r^2.
  thread_local std::vector<std::uint32_t> candidates;
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
  // In single precision: each coordinate rounds by at most 2^-24 of the
  // largest magnitude among them (binned_extent_ and the point's), each
  // difference, square and sum by 2^-24 of itself. The reach widened by
  // 2^-20 of both, and its square by 2^-20, covers those errors with room
  // (a pair within reach is never dropped; a few more candidates pass).
  const double extent = std::max({binned_extent_, std::abs(xi), std::abs(yi), std::abs(zi)});
  const double widened = reach * (1 + 0x1p-20) + extent * 0x1p-20;
  const float limit = std::nextafter(static_cast<float>(widened * widened * (1 + 0x1p-20)), HUGE_VALF);
  const float xf = static_cast<float>(xi), yf = static_cast<float>(yi), zf = static_cast<float>(zi);
  const std::uint32_t self = static_cast<std::uint32_t>(i);
  std::size_t m = 0;
  // The slots [b, e) of a run of a row's cells at once (their spare room
  // fails the test).
  auto test = [&](std::size_t b, std::size_t e) {
    if (e == b) return;
    if (candidates.size() < m + (e - b) + 16) candidates.resize(2 * (m + (e - b) + 16));
    m = binned_within_512(binned_x_.data(), binned_y_.data(), binned_z_.data(), binned_j_.data(), b, e, xf, yf, zf,
                          limit, self, candidates.data(), m);
  };
  if (reach <= narrowest_) {
    // Cells at least a reach wide (a grid with a margin: its cells are the
    // radius and the margin wide, the reach at most that): the point's cell
    // and its neighbours along each axis, the rows and edge cells farther
    // than the reach left out, in rows_within's order (z, then y, then x)
    // and with its distances (cells widened by 1e-9 of themselves).
    const double pos[3] = {xi, yi, zi};
    int c[3], lo[3], hi[3];
    double below[3], above[3];  // squared distance to the neighbour cell below / above
    for (int k = 0; k < 3; ++k) {
      c[k] = k < dim_ ? cell_coord(k, pos[k]) : 0;
      lo[k] = c[k] > 0 ? c[k] - 1 : c[k];
      hi[k] = c[k] + 1 < n_[k] ? c[k] + 1 : c[k];
      const double w = 1.0 / inv_cell_[k], face = lo_[k] + c[k] * w, slack = 1e-9 * w;
      const double d_below = std::max(0.0, pos[k] - face - slack), d_above = std::max(0.0, face + w - pos[k] - slack);
      below[k] = d_below * d_below;
      above[k] = d_above * d_above;
    }
    const double r2 = reach * reach;
    for (int cz = lo[2]; cz <= hi[2]; ++cz) {
      const double dz = cz < c[2] ? below[2] : cz > c[2] ? above[2] : 0.0;
      if (dz >= r2) continue;
      for (int cy = lo[1]; cy <= hi[1]; ++cy) {
        const double dyz = dz + (cy < c[1] ? below[1] : cy > c[1] ? above[1] : 0.0);
        if (dyz >= r2) continue;
        const std::size_t row = (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0];
        const int x0 = lo[0] < c[0] && dyz + below[0] < r2 ? lo[0] : c[0];
        const int x1 = hi[0] > c[0] && dyz + above[0] < r2 ? hi[0] : c[0];
        test(cell_start_[row + x0], cell_end_[row + x1]);
      }
    }
  } else {
    rows_within(xi, yi, zi, reach, [&](std::size_t row, int cx, int cells, double, double, double) {
      test(cell_start_[row + cx], cell_end_[row + cx + cells - 1]);
    });
  }
  // No periodic axis: r_i - r_j is x_i - x_j (no image taken).
  static const double length[3] = {0, 0, 0}, half[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
  out.ensure(m + 8);
  out.used = take_pairs(p.x.data(), p.y.data(), p.z.data(), i, candidates.data(), m, length, half, r2max, out,
                        out.used);
#else
  (void)p, (void)i, (void)reach, (void)r2max, (void)out;  // not called: binned_test_pays() is false
#endif
}

namespace {
// Sorts a[0..m) ascending: a least-significant-digit radix sort, a byte at
// a time over as many bytes as the largest value has (two for up to 65,536
// particles), without the mispredicted branches of a comparison sort
// (measured: std::sort was a quarter of a run whose lists were rebuilt at
// every step). Short arrays by insertion.
void radix_sort(std::uint32_t* a, std::size_t m) {
  if (m < 24) {
    for (std::size_t k = 1; k < m; ++k) {
      const std::uint32_t v = a[k];
      std::size_t q = k;
      for (; q > 0 && a[q - 1] > v; --q) a[q] = a[q - 1];
      a[q] = v;
    }
    return;
  }
  thread_local std::vector<std::uint32_t> scratch;
  if (scratch.size() < m) scratch.resize(m);
  std::uint32_t top = 0;
  for (std::size_t k = 0; k < m; ++k) top |= a[k];
  std::uint32_t* from = a;
  std::uint32_t* to = scratch.data();
  for (int shift = 0; shift < 32 && (top >> shift) != 0; shift += 8) {
    std::uint32_t count[257] = {};
    for (std::size_t k = 0; k < m; ++k) ++count[((from[k] >> shift) & 0xffu) + 1];
    for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
    for (std::size_t k = 0; k < m; ++k) to[count[(from[k] >> shift) & 0xffu]++] = from[k];
    std::swap(from, to);
  }
  if (from != a) std::copy(from, from + m, a);
}

// Sorts a[0..m) ascending. Where the array was put in cell order a few steps
// before, a list comes nearly sorted (the scan visits cells in index order):
// an insertion sort then moves few elements; else std::sort.
void sort_indices(std::uint32_t* a, std::size_t m) {
  std::size_t descents = 0;
  for (std::size_t k = 1; k < m; ++k) descents += a[k] < a[k - 1];
  if (descents == 0) return;
  if (descents > 8) {
    radix_sort(a, m);
    return;
  }
  for (std::size_t k = 1; k < m; ++k) {
    const std::uint32_t v = a[k];
    std::size_t q = k;
    for (; q > 0 && a[q - 1] > v; --q) a[q] = a[q - 1];
    a[q] = v;
  }
}

// Candidates c[0..m) in order_key order: the index order wherever p's array
// is in key order (by_index), else sorted by key.
void key_sort(const Particles& p, bool by_index, std::uint32_t* c, std::size_t m) {
  if (by_index) sort_indices(c, m);
  else std::sort(c, c + m, [&](std::uint32_t a, std::uint32_t b) { return p.order_key[a] < p.order_key[b]; });
}
}  // namespace

void VerletLists::build(const NeighbourGrid& grid, const Particles& p, const Domain& domain, double support,
                        double skin, const std::vector<std::size_t>* subset) {
  const std::size_t n = p.size();
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("VerletLists: more than 2^32 - 1 particles");
  set_domain(domain);
  reach_.clear();
  support_sq_ = support * support;
  skin_ = skin;
  collect(grid, p, subset, support + skin, nullptr);
  whole_ = !subset;
  ++builds_;
  if (whole_) keep_positions(p);
}

// Every j within the reach of each particle (or of each of `subset`), from
// `grid`, kept per thread in order_key order. The order is the index order
// wherever the array is in key order: a process's array is kept in the
// one-process relative order (DomainDecomposition::exchange), one process's
// is (a reorder renumbers the keys in the new order; removals keep it; an
// injected particle's key is the last).
void VerletLists::collect(const NeighbourGrid& grid, const Particles& p, const std::vector<std::size_t>* subset,
                          double reach, const double* reach_each) {
  const std::size_t n = p.size();
  const std::size_t threads = std::max(static_cast<std::size_t>(omp_get_max_threads()), buffers_.size());
  buffers_.resize(threads);
  for (Buffer& b : buffers_) b.used = 0;
  where_.assign(n, Where{});
  const bool by_index = std::is_sorted(p.order_key.begin(), p.order_key.end());
  const std::size_t count = subset ? subset->size() : n;
  team_for(count, [&](std::size_t k) {
    const std::size_t i = subset ? (*subset)[k] : k;
    PairBuffer& s = candidate_scratch();
    s.used = 0;
    grid.collect_within(p, i, reach_each ? reach_each[i] : reach, s);
    const std::size_t m = s.used;
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    Buffer& b = buffers_[t];
    if (b.used + m > b.j.size()) b.j.resize(std::max(2 * b.j.size(), b.used + m + 1024));
    std::uint32_t* out = b.j.data() + b.used;
    std::copy(s.j.data(), s.j.data() + m, out);
    key_sort(p, by_index, out, m);
    where_[i] = Where{b.used, static_cast<std::uint32_t>(t), static_cast<std::uint32_t>(m)};
    b.used += m;
  }, 256);
}

void VerletLists::set_domain(const Domain& domain) {
  periodic_images(domain, length_, half_);
  for (int k = 0; k < 3; ++k) periodic_[k] = k < domain.dimensions && domain.periodic[k];
}

void VerletLists::keep_positions(const Particles& p) {
  x0_.assign(p.x.begin(), p.x.end());
  y0_.assign(p.y.begin(), p.y.end());
  z0_.assign(p.z.begin(), p.z.end());
  id0_.assign(p.id.begin(), p.id.end());
}

void VerletLists::build(const LevelGrid& levels, const Particles& p, const Domain& domain, double reach_per_h) {
  const std::size_t n = p.size();
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("VerletLists: more than 2^32 - 1 particles");
  set_domain(domain);
  support_sq_ = 0;
  skin_ = 0;
  reach_.resize(n);
  reach_min_ = HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) {
    reach_[i] = reach_per_h * p.smoothing_length[i];
    reach_min_ = std::min(reach_min_, reach_[i]);
  }
  collect(levels.all(), p, nullptr, 0.0, reach_.data());
  whole_ = true;
  ++builds_;
  keep_positions(p);
}

bool VerletLists::take_within(const Particles& p, std::size_t i, double radius, double slack, PairBuffer& out) const {
  if (!(radius * (1 + 1e-9) + slack <= reach_[i])) return false;
  const Where w = where_[i];
  out.ensure(w.count + 8);
  out.used = take_pairs(p.x.data(), p.y.data(), p.z.data(), i, buffers_[w.thread].j.data() + w.start, w.count,
                        length_, half_, radius * radius, out, out.used);
  return true;
}

bool VerletLists::reach_holds(const Particles& p, double slack, double per_h) const {
  const std::size_t n = p.size();
  if (reach_.size() != n) return false;
  const double f = per_h * (1 + 1e-9);
  std::size_t short_of = 0;
  if (!team_runs(n, kSortTeamFrom)) {
    for (std::size_t i = 0; i < n; ++i) short_of += !(f * p.smoothing_length[i] + slack <= reach_[i]);
  } else {
#pragma omp parallel for schedule(static) reduction(+ : short_of)
    for (std::size_t i = 0; i < n; ++i) short_of += !(f * p.smoothing_length[i] + slack <= reach_[i]);
  }
  return short_of == 0;
}

void keyed_collect(const NeighbourGrid& grid, const Particles& p, const Domain& domain, std::size_t i,
                   double radius, bool by_index, PairBuffer& out) {
  // The scan a little beyond `radius` (its separations are of the shifted
  // point, which may round otherwise), the candidates put in key order, then
  // take_pairs's minimum image and test, as from kept candidates.
  PairBuffer& s = candidate_scratch();
  s.used = 0;
  grid.collect_within(p, i, radius * (1 + 1e-9), s);
  const std::size_t m = s.used;
  std::uint32_t* c = s.j.data();
  key_sort(p, by_index, c, m);
  double length[3], half[3];
  periodic_images(domain, length, half);
  out.ensure(m + 8);
  out.used = take_pairs(p.x.data(), p.y.data(), p.z.data(), i, c, m, length, half, radius * radius, out, out.used);
}

double VerletLists::moved(const Particles& p) const {
  const std::size_t n = p.size();
  if (!whole_ || n != id0_.size()) return HUGE_VAL;
  double d2 = 0;
  std::size_t moved_id = 0;
  auto one = [&](std::size_t i, double& m, std::size_t& other) {
    double dx = p.x[i] - x0_[i], dy = p.y[i] - y0_[i], dz = p.z[i] - z0_[i];
    dx = nearest_image(dx, half_[0], length_[0]);
    dy = nearest_image(dy, half_[1], length_[1]);
    dz = nearest_image(dz, half_[2], length_[2]);
    m = std::max(m, dx * dx + dy * dy + dz * dz);
    other += p.id[i] != id0_[i];
  };
  if (!team_runs(n, kSortTeamFrom)) {
    for (std::size_t i = 0; i < n; ++i) one(i, d2, moved_id);
  } else {
#pragma omp parallel for schedule(static) reduction(max : d2) reduction(+ : moved_id)
    for (std::size_t i = 0; i < n; ++i) one(i, d2, moved_id);
  }
  if (moved_id != 0) return HUGE_VAL;
  // 2 |d|max, with room for the rounding of the distances compared.
  return 2.0 * std::sqrt(d2) * (1 + 1e-9) + 1e-300;
}

bool VerletLists::hold(const Particles& p) const {
  // 2 |d|max < skin.
  return skin_ > 0 && reach_.empty() && moved(p) < skin_;
}

void VerletLists::take(const Particles& p, std::size_t i, NeighbourList& list) const {
  const Where w = where_[i];
  PairBuffer& out = list.buffer();
  out.ensure(w.count + 8);  // (compress_512 stores 8 lanes whole)
  const std::size_t start = out.used;
  out.used = take_pairs(p.x.data(), p.y.data(), p.z.data(), i, buffers_[w.thread].j.data() + w.start, w.count,
                        length_, half_, support_sq_, out, start);
  list.set(i, start);
}

std::size_t VerletLists::candidates() const {
  std::size_t n = 0;
  for (const Buffer& b : buffers_) n += b.used;
  return n;
}

}  // namespace sphdisc
