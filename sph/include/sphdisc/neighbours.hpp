#pragma once
// Cell grid for neighbour search: cells a search radius wide or, where the
// particles are dense, half as wide, and a search visits only the cells whose
// nearest point lies within its radius, a row of cells along x at a time
// (with half-width cells about 2.6 candidates per neighbour, against 6.4 for
// the 3^3 cells of a radius). Periodic directions use the minimum image.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "sphdisc/particles.hpp"

namespace sphdisc {

// The nearest periodic image of a separation d along an axis of the given
// length (half = length / 2; half = infinity leaves d as it is).
inline double nearest_image(double d, double half, double length) {
  return d > half ? d - length : (d < -half ? d + length : d);
}

// Passes over all particles of a few nanoseconds each (a grid's sort and
// bounds, the kept lists' displacement test) run on one thread below this
// many particles: a parallel region costs microseconds.
inline constexpr std::size_t kSortTeamFrom = 4096;

struct Domain {
  int dimensions = 3;
  bool periodic[3] = {false, false, false};
  double box_min[3] = {0, 0, 0}, box_max[3] = {1, 1, 1};
};

// Along each of the domain's periodic axes its length and half of it, the
// arguments of nearest_image; elsewhere 0 and infinity (no image).
inline void periodic_images(const Domain& d, double (&length)[3], double (&half)[3]) {
  for (int k = 0; k < 3; ++k) {
    const bool periodic = k < d.dimensions && d.periodic[k];
    length[k] = periodic ? d.box_max[k] - d.box_min[k] : 0.0;
    half[k] = periodic ? 0.5 * length[k] : HUGE_VAL;
  }
}

// Storage for the large scratch arrays of the pair lists: elements left
// uninitialised on growth (a list's arrays are written before they are
// read), and arrays of megabytes in 2 MiB-aligned memory the kernel is asked
// to back with huge pages (madvise), so that the first evaluation of a run
// takes a few hundred page faults instead of tens of thousands (measured: a
// sixth of the 32^3 box's CPU time went to filling the lists' pages).
void* allocate_pair_storage(std::size_t bytes);
void free_pair_storage(void* p) noexcept;
template <class T>
struct PairStorage {
  using value_type = T;
  PairStorage() = default;
  template <class U>
  PairStorage(const PairStorage<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(allocate_pair_storage(n * sizeof(T))); }
  void deallocate(T* p, std::size_t) noexcept { free_pair_storage(p); }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;  // default-initialised: no zeroing
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
  template <class U>
  bool operator==(const PairStorage<U>&) const noexcept { return true; }
};

// One thread's store of neighbour pairs (NeighbourList): j and |r_i - r_j|^2
// as the grid scan computed them, and r_i - r_j where it cannot be computed
// again to the same bits from the positions (`separations`: the scans of a
// grid with a periodic axis, which take a periodic image by shifting the
// searching point), structure of arrays. Elsewhere r_i - r_j is x_i - x_j
// (its minimum image where the domain is periodic), which the readers
// evaluate themselves: three stores per candidate fewer, the most of a
// scan's memory traffic (a store per candidate, a neighbour or not). The
// arrays are kept at their grown length and `used` marks the filled part, so
// that a scan can write every candidate and keep only the neighbours (no
// branch per candidate).
// Cache-line aligned: each thread bumps its own buffer's `used` per row while
// the other reads its own buffer's pointers, which must not share a line.
struct alignas(64) PairBuffer {
  std::vector<std::uint32_t, PairStorage<std::uint32_t>> j;
  std::vector<double, PairStorage<double>> dx, dy, dz, r2;
  std::size_t used = 0;
  bool separations = true;  // whether the last pairs written hold dx, dy, dz
  bool any_separations = false;  // whether any pairs written held them
  void ensure(std::size_t more) {
    if (used + more > j.size()) grow(used + more);
  }
  // Room for `need` pairs, the filled part kept. Only the filled part is
  // copied, and dx, dy, dz only where some pairs held them: the pages beyond
  // are first touched when written, so a buffer's first growth to a whole
  // run's pairs costs its neighbours' pages once, not every doubling's
  // copy of every array (the kernel zeroes each page it hands out).
  void grow(std::size_t need);
};

// The box and particle count a grid's cells are laid out from: by default
// those of the particles binned; a process holding part of a run gives the
// whole run's (all-reduced), so that its cells are the single-process ones.
struct GridBounds {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  std::size_t n = 0;
};

class NeighbourGrid {
 public:
  // Bins the particles into cells of width >= `radius` / divisions()
  // (radius: the kernel support 2h).
  // With `subset`, only those particle indices are binned (one level of a
  // LevelGrid). With `margin`, the cells are (radius + margin) / divisions() wide: the fixed-h
  // searches (collect, for_each_neighbour) stay exact while no binned particle
  // has moved more than `margin` from where it was binned, wherever the
  // searching point is (the block substeps keep one grid for many substeps).
  // With `bounds`, the cells are those of that box and count.
  void build(const Particles& p, double radius, const Domain& domain,
             const std::vector<std::size_t>* subset = nullptr, double margin = 0.0,
             const GridBounds* bounds = nullptr);
  // The widest cell of the grid build() would lay out for these bounds (no margin).
  static double widest_cell(const GridBounds& bounds, double radius, const Domain& domain);

  // f(cell) for each cell within rings x divisions() cells of the one holding
  // (x, y, z), each once: with rings = 1 the cells collect() and
  // for_each_neighbour() search from that point and a few more (no distance
  // test: the cheaper loop where the cells are a reach wide).
  template <class F>
  void for_each_cell_around(double x, double y, double z, int rings, F&& f) const;
  // The cell holding (x, y, z) (clamped to the grid along non-periodic axes):
  // points in one cell have the same for_each_cell_around.
  std::size_t cell_at(double x, double y, double z) const {
    return (static_cast<std::size_t>(cell_coord(2, z)) * n_[1] + cell_coord(1, y)) * n_[0] + cell_coord(0, x);
  }
  // The particles binned in a cell: cell_order()[cell_begin(c) .. cell_end(c)).
  std::size_t cell_begin(std::size_t cell) const { return cell_start_[cell]; }
  std::size_t cell_end(std::size_t cell) const { return cell_end_[cell]; }
  // A grid built with a margin leaves spare room in each cell: particle j
  // (binned) is moved to the cell of (x, y, z), where it then counts as
  // binned. Where that cell is full, a cell up to 64 after it with room
  // gives it a slot; false, and nothing changed, where none has.
  bool rebin(std::size_t j, double x, double y, double z) { return rebin(j, cell_at(x, y, z), x, y, z); }
  // The same, to the cell `to` (cell_at(x, y, z)).
  bool rebin(std::size_t j, std::size_t to, double x, double y, double z);
  // A grid built with a margin: where binned particle j was binned (by the
  // build or its last rebin), to single precision, and a bound on the
  // distance that rounding can hide.
  void binned_position(std::size_t j, double r[3]) const {
    const std::size_t s = slot_[j];
    r[0] = binned_x_[s];
    r[1] = binned_y_[s];
    r[2] = binned_z_[s];
  }
  double binned_rounding() const { return binned_extent_ * 0x1p-23; }
  // A grid built with a margin: the cell binned particle j is in (after the
  // rebins); not to be asked of a particle not binned.
  std::size_t cell_of(std::size_t j) const { return cell_of_[j]; }

  // Calls f(j, dx, dy, dz, r2) for every particle j != skip with r_ij^2 < radius^2,
  // where (dx, dy, dz) = r_i - r_j (minimum image in periodic directions).
  template <class F>
  void for_each_neighbour(const Particles& p, double xi, double yi, double zi, std::size_t skip,
                          F&& f) const;

  // The neighbours for_each_neighbour would visit, in its order and with its
  // (dx, dy, dz, r2), appended to `out` (particle i's own position, skip = i).
  void collect(const Particles& p, std::size_t i, PairBuffer& out) const;
  // The pairs for_each_within(p, x_i, .., radius, i, f) would visit, in its
  // order, appended to `out`.
  void collect_within(const Particles& p, std::size_t i, double radius, PairBuffer& out) const;
  // A grid built with a margin: the searches reach the margin beyond their
  // radius, as far as a binned particle may have moved. Given a smaller bound
  // on how far every binned particle has moved since it was binned, they
  // reach only that far (never beyond the margin): fewer cells, the same
  // pairs in the same order. build() and rebin() leave it as it was.
  void set_moved(double bound) { slack_ = std::clamp(bound, 0.0, margin_); }

  // Whether a search of this radius visits every cell of some periodic
  // direction in plain order (the grid wraps onto itself). If not, the pairs
  // within a smaller radius are visited in the same relative order.
  bool wraps(double radius) const {
    for (int k = 0; k < dim_; ++k)
      if (periodic_[k] && n_[k] > 1 && 2 * static_cast<int>(std::ceil(radius * inv_cell_[k])) + 1 > n_[k]) return true;
    return false;
  }

  // The same for any search radius (variable h): visits as many rings of
  // cells as `radius` needs, every cell at most once.
  template <class F>
  void for_each_within(const Particles& p, double xi, double yi, double zi, double radius,
                       std::size_t skip, F&& f) const;

  // Gather-scatter helper for variable h: f(...) for every j != skip with
  // inner <= r_ij < radius, skipping whole cells whose particles all have a
  // support (set_cell_support) <= inner, i.e. none can reach from there.
  template <class F>
  void for_each_reaching(const Particles& p, double xi, double yi, double zi, double radius, double inner,
                         std::size_t skip, F&& f) const;
  // Largest support_per_h h among each cell's particles (after h changed).
  void set_cell_support(const Particles& p, double support_per_h);

  // Particle indices in cell order (a space-filling order for the arrays;
  // of a grid built without a margin, which has no spare room).
  const std::vector<std::size_t>& cell_order() const { return order_; }
  double radius() const { return radius_; }
  // Cells per search reach (radius + margin) along each axis: 2 where the
  // particles are dense enough that a cell of the reach would hold at least
  // kDenseCell of them on average over the grid's box, else 1 (where the
  // candidates saved do not pay for the rows). Measured: the periodic box of
  // 58 neighbours (13.8 a cell) a third faster with 2, the disc fixture (7.2)
  // 6-9% slower, a grid with a margin (the block substeps', cells holding
  // spare room) a fifth to a third slower (docs/performance.md).
  int divisions() const { return divisions_; }
  static constexpr double kDenseCell = 10.0;
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }

 private:
  int cell_coord(int k, double x) const {
    const double u = (x - lo_[k]) * inv_cell_[k];
    if (!periodic_[k]) {
      // Clamped to [0, n - 1] before the conversion, which then truncates
      // as floor would (a point far outside the grid, such as a removed
      // particle of a block substep parked far away, takes an edge cell):
      // no floor, which the baseline x86-64 target emulates in a dozen
      // instructions.
      const double top = static_cast<double>(n_[k] - 1);
      return static_cast<int>(u > 0 ? (u < top ? u : top) : 0.0);
    }
    // Bounded before the conversion, then wrapped.
    return wrap(k, static_cast<int>(std::clamp(std::floor(u), -1e9, 1e9)));
  }
  std::size_t cell_index(const Particles& p, std::size_t i) const {
    return (static_cast<std::size_t>(cell_coord(2, p.z[i])) * n_[1] + cell_coord(1, p.y[i])) * n_[0] +
           cell_coord(0, p.x[i]);
  }
  // build()'s counting sort on a team of `threads` (the serial one's order).
  void sort_on_team(const Particles& p, const std::vector<std::size_t>* subset, std::size_t ncell,
                    std::size_t threads);
  void mark_spare_room();

  double radius_ = 0, radius_sq_ = 0, margin_ = 0;
  double slack_ = 0;  // how far beyond its radius a search reaches (margin_ or less, set_moved)
  int dim_ = 3;
  bool periodic_[3] = {false, false, false};
  double lo_[3] = {0, 0, 0}, inv_cell_[3] = {1, 1, 1}, length_[3] = {0, 0, 0}, half_[3] = {0, 0, 0};
  int n_[3] = {1, 1, 1};
  std::vector<std::size_t> cell_start_;  // size cells + 1
  std::vector<std::size_t> cell_end_;    // end of each cell's particles (before its spare room)
  std::vector<std::size_t> slot_;        // with a margin: each binned particle's place in order_
  std::vector<std::uint32_t> cell_of_;   // and its cell
  std::vector<std::uint32_t> binned_cell_;  // build()'s scratch: the cell of each particle binned
  std::vector<std::size_t> order_;       // particle indices sorted by cell
  // Each slot's particle and where it was binned, in single precision (slot
  // order; a margin's spare room at x = infinity). A particle's distance
  // from there differs from its distance now by at most the displacement
  // bound (slack_, 0 without a margin): the scan tests these contiguous
  // copies first, and reads the positions only of those within reach.
  std::vector<float> binned_x_, binned_y_, binned_z_;
  std::vector<std::uint32_t> binned_j_;
  double binned_extent_ = 0;  // the largest |coordinate| binned (for the copies' rounding)
  double narrowest_ = HUGE_VAL;  // the narrowest cell along an axis of more than one
  void bin_copy(std::size_t s, std::size_t j, double x, double y, double z) {
    binned_x_[s] = static_cast<float>(x);
    binned_y_[s] = static_cast<float>(y);
    binned_z_[s] = static_cast<float>(z);
    binned_j_[s] = static_cast<std::uint32_t>(j);
  }
  void size_binned();
  bool make_room(std::size_t c);
  bool keep_binned_ = false;  // the copies are kept (a margin, or binned_scan_)
  bool binned_scan_ = false;  // collect_pairs takes collect_binned (no periodic axis, AVX-512)
  std::vector<double> cell_support_;     // variable h only (set_cell_support)
  bool spare_ = false;                   // built with a margin: cells have spare room
  int divisions_ = 1;

  // The cells along axis k that a search of `reach` from `pos` visits:
  // `count` unwrapped indices from `start`, the point's own cell at offset
  // `mid`, and, where `exact`, the squared distances from the point to each
  // (else 0 and infinity: the axis wraps onto itself, `wraps`, or the span is
  // too long to tabulate); with `far` also the largest. `pos` is the point
  // along k, moved by a box length where rounding put it outside the box.
  static constexpr int kMaxSpan = 64;
  struct Span {
    int start, count, mid;
    bool exact, wraps;
    double pos;
    double dmin[kMaxSpan], dmax[kMaxSpan];
    double near(int o) const { return exact ? dmin[o] : 0.0; }
  };
  void span(int k, double pos, double reach, Span& s, bool far = false) const;
  // A cell index into [0, n) along a periodic axis (a division only where needed).
  int wrap(int k, int c) const {
    return !periodic_[k] || (c >= 0 && c < n_[k]) ? c : ((c % n_[k]) + n_[k]) % n_[k];
  }
  // Where the search does not wrap onto itself along periodic axis k, the
  // image of the cell with unwrapped index u is known: r_i - r_j is (x_i +
  // shift) - x_j, with the box length as the shift beyond either edge.
  double shift(int k, const Span& s, int u) const {
    if (!periodic_[k] || s.wraps) return 0.0;
    return u < 0 ? length_[k] : (u >= n_[k] ? -length_[k] : 0.0);
  }
  // (xi, yi, zi) - r_j for particle j, and with MinImage the minimum image
  // along periodic axes (where the search wraps).
  template <bool MinImage>
  void separation(const Particles& p, std::size_t j, double xi, double yi, double zi, double& dx, double& dy,
                  double& dz) const {
    dx = xi - p.x[j];
    dy = yi - p.y[j];
    dz = zi - p.z[j];
    if constexpr (MinImage) {
      if (periodic_[0]) dx = nearest_image(dx, half_[0], length_[0]);
      if (periodic_[1]) dy = nearest_image(dy, half_[1], length_[1]);
      if (periodic_[2]) dz = nearest_image(dz, half_[2], length_[2]);
    }
  }
  // The cells whose nearest point is closer than `reach` to (xi, yi, zi),
  // each once, z-major, then y, then x (unwrapped order), a row at a time:
  // f(row, cx, m, x, y, z) for the m cells cx .. cx + m - 1 of the row
  // starting at cell `row`, whose images lie at (x, y, z) - (xi, yi, zi) from
  // the cells (the point shifted by shift(); a row that wraps around the box
  // comes in two calls).
  template <class F>
  void rows_within(double xi, double yi, double zi, double reach, F&& f) const;
  // f(cell) for each of those cells.
  template <class F>
  void cells_within(double xi, double yi, double zi, double reach, F&& f) const {
    rows_within(xi, yi, zi, reach, [&](std::size_t row, int cx, int m, double, double, double) {
      for (int k = 0; k < m; ++k) f(row + cx + k);
    });
  }
  // The same rows with particles: f(first, m, x, y, z, image) for the m
  // cells from `first` on, image a std::bool_constant: true where the
  // minimum image is taken per candidate (the search wraps, or the grid has
  // a margin).
  template <class F>
  void runs_within(double xi, double yi, double zi, double reach, F&& f) const;
  // run(b, e) over the slots [b, e) of order_ that the m cells from `first`
  // hold: one run in a grid without spare room, else one per cell.
  template <class Run>
  void for_each_run(std::size_t first, int m, Run&& run) const;
  // Those cells' candidates all written to `out`, the neighbours kept, with
  // their separations where Separations.
  template <bool MinImage, bool Separations>
  void compact_cells(const Particles& p, std::size_t first, int m, double xi, double yi, double zi,
                     std::size_t i, double r2max, PairBuffer& out) const;
  // collect() and collect_within(): the pairs within sqrt(r2max), searched to
  // `reach`, with separations only where a periodic axis shifts the point.
  void collect_pairs(const Particles& p, std::size_t i, double reach, double r2max, PairBuffer& out) const;
  // collect_pairs of a grid with no periodic axis: the slots whose binned
  // positions lie within `reach` (a test of contiguous copies), then of
  // those the pairs at the positions now; taken where the CPU has
  // AVX-512 (binned_test_pays), whose 16 lanes and compress make the test
  // cheaper than the scan it saves (a scalar test was measured slower).
  void collect_binned(const Particles& p, std::size_t i, double reach, double r2max, PairBuffer& out) const;
  static bool binned_test_pays();
  // f over the particles in cell order [b, e) closer than sqrt(r2max) (not `skip`).
  template <bool MinImage, class F>
  void within_range(const Particles& p, std::size_t b, std::size_t e, double xi, double yi, double zi,
                    double r2max, std::size_t skip, F&& f) const;
  // f over the particles of those cells closer than `radius` (not `skip`).
  template <bool MinImage, class F>
  void within_cells(const Particles& p, std::size_t first, int m, double xi, double yi, double zi,
                    double r2max, std::size_t skip, F&& f) const;
  template <class CellOk, class F>
  void scan(const Particles& p, double xi, double yi, double zi, double radius, std::size_t skip,
            CellOk&& cell_ok, F&& f) const;
};

// Along a non-periodic axis the edge cells reach out without end (a particle
// beyond the grid is clamped into them), so their distance from a point
// outside is measured to the inner face only.
inline void NeighbourGrid::span(int k, double pos, double reach, Span& s, bool far) const {
  const int c = cell_coord(k, pos);
  s.pos = pos;
  if (k >= dim_ || n_[k] == 1) {
    s.start = c;
    s.count = 1;
    s.mid = 0;
    s.exact = true;
    s.wraps = false;
    s.dmin[0] = 0;
    s.dmax[0] = k >= dim_ ? 0.0 : HUGE_VAL;
    return;
  }
  if (periodic_[k]) {
    // The point as seen from its cell c (cell_coord wrapped its index).
    const double raw = std::floor((pos - lo_[k]) * inv_cell_[k]);
    if (raw != c) s.pos = pos - length_[k] * std::round((raw - c) / n_[k]);
  }
  const int rings = static_cast<int>(std::ceil(reach * inv_cell_[k]));
  bool wraps = false;
  if (periodic_[k]) {
    if (2 * rings + 1 > n_[k]) {
      s.start = 0;
      s.count = n_[k];
      wraps = true;
    } else {
      s.start = c - rings;
      s.count = 2 * rings + 1;
    }
  } else {
    const int lo = std::max(0, c - rings), hi = std::min(n_[k] - 1, c + rings);
    s.start = lo;
    s.count = hi - lo + 1;
  }
  s.wraps = wraps;
  s.mid = c - s.start;
  s.exact = !wraps && s.count <= kMaxSpan;
  if (!s.exact) return;
  // The widening by 1e-9 of a cell keeps rounding from dropping a cell.
  const double w = 1.0 / inv_cell_[k], slack = 1e-9 * w;
  for (int o = 0; o < s.count; ++o) {
    // Unwrapped cell index: its box relative to the point is the minimum image.
    const int idx = s.start + o;
    double a = lo_[k] + idx * w - s.pos, b = a + w;
    if (!periodic_[k] && idx == 0) a = -HUGE_VAL;
    if (!periodic_[k] && idx == n_[k] - 1) b = HUGE_VAL;
    const double near = std::max(0.0, std::max(a, -b) - slack);
    s.dmin[o] = near * near;
    if (far) {
      const double d = std::max(std::abs(a), std::abs(b)) + slack;
      s.dmax[o] = d * d;
    }
  }
}

template <class F>
void NeighbourGrid::rows_within(double xi, double yi, double zi, double reach, F&& f) const {
  if (order_.empty()) return;
  Span sx, sy, sz;
  span(0, xi, reach, sx);
  span(1, yi, reach, sy);
  span(2, zi, reach, sz);
  const double r2 = reach * reach;
  // Wrapped indices stepped along (no division per row).
  auto next = [](int c, int n) { return c + 1 == n ? 0 : c + 1; };
  const int cy0 = wrap(1, sy.start), cx0 = wrap(0, sx.start);
  int cz = wrap(2, sz.start);
  for (int oz = 0; oz < sz.count; ++oz, cz = next(cz, n_[2])) {
    const double zmin = sz.near(oz);
    if (zmin >= r2) continue;
    const std::size_t plane = static_cast<std::size_t>(cz) * n_[1];
    const double z = sz.pos + shift(2, sz, sz.start + oz);
    int cy = cy0;
    for (int oy = 0; oy < sy.count; ++oy, cy = next(cy, n_[1])) {
      const double ymin = zmin + sy.near(oy);
      if (ymin >= r2) continue;
      const std::size_t row = (plane + cy) * n_[0];
      const double y = sy.pos + shift(1, sy, sy.start + oy);
      // The distance along x falls to 0 at the point's cell, then rises:
      // the cells kept are one run, found by counting (no branch per cell).
      int o0 = 0, o1 = sx.count - 1;
      if (sx.exact) {
        const double room = r2 - ymin;
        for (int o = 0; o < sx.mid; ++o) o0 += sx.dmin[o] >= room;
        for (int o = sx.mid + 1; o < sx.count; ++o) o1 -= sx.dmin[o] >= room;
      }
      int cx = cx0 + o0;
      if (cx >= n_[0]) cx -= n_[0];
      const int m = o1 - o0 + 1, first = std::min(m, n_[0] - cx);
      f(row, cx, first, sx.pos + shift(0, sx, sx.start + o0), y, z);
      if (m > first) f(row, 0, m - first, sx.pos + shift(0, sx, sx.start + o0 + first), y, z);
    }
  }
}

template <class F>
void NeighbourGrid::runs_within(double xi, double yi, double zi, double reach, F&& f) const {
  auto runs = [&](auto image) {
    rows_within(xi, yi, zi, reach, [&](std::size_t row, int cx, int m, double x, double y, double z) {
      if (cell_start_[row + cx + m] > cell_start_[row + cx]) f(row + cx, m, x, y, z, image);
    });
  };
  // A grid with a margin holds particles that drifted since it was built,
  // some across a periodic edge: the minimum image per candidate there too
  // (a grid with no periodic axis has no image to take).
  const bool periodic = periodic_[0] || periodic_[1] || periodic_[2];
  if ((spare_ && periodic) || wraps(reach)) runs(std::true_type{});
  else runs(std::false_type{});
}

template <class Run>
inline void NeighbourGrid::for_each_run(std::size_t first, int m, Run&& run) const {
  if (!spare_) {
    run(cell_start_[first], cell_start_[first + m]);
    return;
  }
  for (int k = 0; k < m; ++k) run(cell_start_[first + k], cell_end_[first + k]);
}

template <bool MinImage, class F>
void NeighbourGrid::within_range(const Particles& p, std::size_t b, std::size_t e, double xi, double yi, double zi,
                                 double r2max, std::size_t skip, F&& f) const {
  for (std::size_t s = b; s < e; ++s) {
    const std::size_t j = order_[s];
    if (j == skip) continue;
    double dx, dy, dz;
    separation<MinImage>(p, j, xi, yi, zi, dx, dy, dz);
    const double r2 = dx * dx + dy * dy + dz * dz;
    if (r2 < r2max) f(j, dx, dy, dz, r2);
  }
}

template <bool MinImage, class F>
void NeighbourGrid::within_cells(const Particles& p, std::size_t first, int m, double xi, double yi, double zi,
                                 double r2max, std::size_t skip, F&& f) const {
  for_each_run(first, m,
               [&](std::size_t b, std::size_t e) { within_range<MinImage>(p, b, e, xi, yi, zi, r2max, skip, f); });
}

template <class F>
void NeighbourGrid::for_each_neighbour(const Particles& p, double xi, double yi, double zi, std::size_t skip,
                                       F&& f) const {
  runs_within(xi, yi, zi, radius_ + slack_,
              [&](std::size_t first, int m, double x, double y, double z, auto image) {
                within_cells<decltype(image)::value>(p, first, m, x, y, z, radius_sq_, skip, f);
              });
}

// The candidates for particle i at (xi, yi, zi) of a row's cells all written
// to `out`, the index advanced only for a neighbour (r2 < r2max, j != i),
// with the expressions of within_cells (so the same pairs and values) and no
// branch per candidate.
template <bool MinImage, bool Separations>
inline void NeighbourGrid::compact_cells(const Particles& p, std::size_t first, int m, double xi, double yi,
                                         double zi, std::size_t i, double r2max, PairBuffer& out) const {
  out.ensure(cell_start_[first + m] - cell_start_[first]);  // spare room included: an upper bound
  if constexpr (Separations) out.any_separations = true;
  std::size_t n = out.used;
  std::uint32_t* oj = out.j.data();
  double *ox = out.dx.data(), *oy = out.dy.data(), *oz = out.dz.data(), *o2 = out.r2.data();
  for_each_run(first, m, [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; ++s) {
      const std::size_t j = order_[s];
      double dx, dy, dz;
      separation<MinImage>(p, j, xi, yi, zi, dx, dy, dz);
      const double r2 = dx * dx + dy * dy + dz * dz;
      oj[n] = static_cast<std::uint32_t>(j);
      if constexpr (Separations) {
        ox[n] = dx;
        oy[n] = dy;
        oz[n] = dz;
      }
      o2[n] = r2;
      n += static_cast<std::size_t>((r2 < r2max) & (j != i));
    }
  });
  out.used = n;
}

inline void NeighbourGrid::collect_pairs(const Particles& p, std::size_t i, double reach, double r2max,
                                         PairBuffer& out) const {
  // Without a periodic axis the point is never shifted: r_i - r_j is x_i - x_j.
  const bool shifted = periodic_[0] || periodic_[1] || periodic_[2];
  out.separations = shifted;
  if (binned_scan_) {
    collect_binned(p, i, reach, r2max, out);
    return;
  }
  auto scan = [&](auto separations) {
    runs_within(p.x[i], p.y[i], p.z[i], reach, [&](std::size_t first, int m, double x, double y, double z, auto image) {
      compact_cells<decltype(image)::value, decltype(separations)::value>(p, first, m, x, y, z, i, r2max, out);
    });
  };
  if (shifted) scan(std::true_type{});
  else scan(std::false_type{});
}

inline void NeighbourGrid::collect(const Particles& p, std::size_t i, PairBuffer& out) const {
  collect_pairs(p, i, radius_ + slack_, radius_sq_, out);
}

inline void NeighbourGrid::collect_within(const Particles& p, std::size_t i, double radius, PairBuffer& out) const {
  collect_pairs(p, i, radius + slack_, radius * radius, out);
}

template <class F>
void NeighbourGrid::for_each_within(const Particles& p, double xi, double yi, double zi, double radius,
                                    std::size_t skip, F&& f) const {
  const double r2max = radius * radius;
  runs_within(xi, yi, zi, radius + slack_,
              [&](std::size_t first, int m, double x, double y, double z, auto image) {
                within_cells<decltype(image)::value>(p, first, m, x, y, z, r2max, skip, f);
              });
}

template <class F>
void NeighbourGrid::for_each_reaching(const Particles& p, double xi, double yi, double zi, double radius,
                                      double inner, std::size_t skip, F&& f) const {
  const double inner2 = inner * inner;
  // A cell is searched only if some particle in it could reach i from beyond
  // `inner`: its support exceeds inner and its distance, and it is not wholly
  // inside the inner sphere (those pairs the gather found).
  scan(p, xi, yi, zi, radius, skip,
       [&](std::size_t cell, double dmin2, double dmax2) {
         const double s = cell_support_[cell];
         return s > inner && dmax2 >= inner2 && dmin2 < s * s;
       },
       [&](std::size_t j, double dx, double dy, double dz, double r2) {
         if (r2 >= inner2) f(j, dx, dy, dz, r2);
       });
}

// Visits the cells within `radius` of (xi, yi, zi) that cell_ok(cell, dmin2,
// dmax2) accepts, and calls f for each particle in them closer than `radius`.
// dmin2 and dmax2 bound the squared distance from the point to the cell
// (Span; 0 and infinity along an axis that wraps onto itself).
template <class CellOk, class F>
void NeighbourGrid::scan(const Particles& p, double xi, double yi, double zi, double radius, std::size_t skip,
                         CellOk&& cell_ok, F&& f) const {
  if (order_.empty()) return;
  const double r2max = radius * radius;
  Span sp[3];
  span(0, xi, radius + slack_, sp[0], true);
  span(1, yi, radius + slack_, sp[1], true);
  span(2, zi, radius + slack_, sp[2], true);
  auto far = [&](int k, int o) { return sp[k].exact ? sp[k].dmax[o] : HUGE_VAL; };
  for (int oz = 0; oz < sp[2].count; ++oz) {
    const int cz = wrap(2, sp[2].start + oz);
    const double zmin = sp[2].near(oz), zmax = far(2, oz);
    for (int oy = 0; oy < sp[1].count; ++oy) {
      const int cy = wrap(1, sp[1].start + oy);
      const double ymin = zmin + sp[1].near(oy), ymax = zmax + far(1, oy);
      const std::size_t row = (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0];
      for (int ox = 0; ox < sp[0].count; ++ox) {
        const std::size_t cell = row + wrap(0, sp[0].start + ox);
        const double cmin = ymin + sp[0].near(ox), cmax = ymax + far(0, ox);
        if (!cell_ok(cell, cmin, cmax)) continue;
        // A branch per candidate: cheaper than compact_cells's stores where
        // few candidates are taken (the scatter searches of adaptive h).
        within_range<true>(p, cell_start_[cell], cell_end_[cell], xi, yi, zi, r2max, skip, f);
      }
    }
  }
}

template <class F>
void NeighbourGrid::for_each_cell_around(double x, double y, double z, int rings, F&& f) const {
  if (order_.empty()) return;
  rings *= divisions_;
  const double pos[3] = {x, y, z};
  int start[3], count[3];
  for (int k = 0; k < 3; ++k) {
    const int c = cell_coord(k, pos[k]);
    if (k >= dim_ || n_[k] == 1) {
      start[k] = c;
      count[k] = 1;
    } else if (periodic_[k]) {
      start[k] = 2 * rings + 1 > n_[k] ? 0 : c - rings;
      count[k] = std::min(2 * rings + 1, n_[k]);
    } else {
      start[k] = std::max(0, c - rings);
      count[k] = std::min(n_[k] - 1, c + rings) - start[k] + 1;
    }
  }
  for (int oz = 0; oz < count[2]; ++oz)
    for (int oy = 0; oy < count[1]; ++oy) {
      const std::size_t row = (static_cast<std::size_t>(wrap(2, start[2] + oz)) * n_[1] + wrap(1, start[1] + oy)) * n_[0];
      for (int ox = 0; ox < count[0]; ++ox) f(row + wrap(0, start[0] + ox));
    }
}

// The neighbours of each particle as one fixed-h grid scan found them, in the
// scan's order with the scan's separations: recorded by the first pass of a
// force evaluation (the density) and read by the later ones (velocity
// gradient, forces) at the same positions, so that each pair is searched
// once per evaluation. Every sum over a list adds the same terms in the same
// order as over the scan, so results are bitwise those of scanning again.
// Each thread appends to its own buffer; a list does not depend on which
// thread recorded it (1 and 2 threads give the same sums). A list may also be
// filled from kept candidates (VerletLists::take), in their order.
class NeighbourList {
 public:
  // The periodic images of the domain the lists are of: where a list holds
  // no separations, r_i - r_j is their minimum image of x_i - x_j.
  void set_domain(const Domain& d) { periodic_images(d, length_, half_); }
  // Forgets every list (keeping the buffers' memory) for n particles.
  void reset(std::size_t n);
  bool has(std::size_t i) const { return where_[i].count != kNone; }
  // How many neighbours i's list holds (0 if none was recorded).
  std::size_t count(std::size_t i) const { return i < where_.size() && has(i) ? where_[i].count : 0; }
  // Records i's neighbours (grid.collect) into the calling thread's buffer.
  void record(const NeighbourGrid& grid, const Particles& p, std::size_t i);
  // The calling thread's buffer, to fill directly, and i's list as its pairs
  // from `start` to its end.
  PairBuffer& buffer();
  void set(std::size_t i, std::size_t start);
  // The same for a list of every pair within `radius` (an adaptive-h
  // gather wider than the support), which radius() then returns.
  void set(std::size_t i, std::size_t start, double radius);
  double radius(std::size_t i) const { return where_[i].radius; }
  // f over i's recorded pairs with r2 < r2max, in order: the pairs of a
  // search of a smaller radius than the recorded one (NeighbourGrid::wraps).
  template <class F>
  void for_each_closer(const Particles& p, std::size_t i, double r2max, F&& f) const {
    for_each(p, i, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      if (r2 < r2max) f(j, dx, dy, dz, r2);
    });
  }
  // i's recorded pairs as arrays, in the scan's order (for loops over blocks
  // of pairs). dx, dy and dz are null where the list holds no separations:
  // r_i - r_j is then separation(), from the positions the list was of.
  struct View {
    const std::uint32_t* j;
    const double *dx, *dy, *dz, *r2;
    std::size_t count;
    double length[3], half[3];
    // r_i - r_j along axis k from x_i and x_j (the minimum image, as the
    // list's producer took it: the same bits).
    double separation(int k, double xi, double xj) const { return nearest_image(xi - xj, half[k], length[k]); }
  };
  View view(std::size_t i) const {
    const Where w = where_[i];
    const PairBuffer& b = buffers_[w.thread];
    const bool s = w.separations;
    return {b.j.data() + w.start, s ? b.dx.data() + w.start : nullptr, s ? b.dy.data() + w.start : nullptr,
            s ? b.dz.data() + w.start : nullptr, b.r2.data() + w.start, w.count,
            {length_[0], length_[1], length_[2]}, {half_[0], half_[1], half_[2]}};
  }
  // f(j, dx, dy, dz, r2) over i's recorded neighbours, in the scan's order
  // (p at the positions the list was recorded at).
  template <class F>
  void for_each(const Particles& p, std::size_t i, F&& f) const {
    const View v = view(i);
    if (v.dx) {
      for (std::size_t k = 0; k < v.count; ++k) f(static_cast<std::size_t>(v.j[k]), v.dx[k], v.dy[k], v.dz[k], v.r2[k]);
      return;
    }
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
    for (std::size_t k = 0; k < v.count; ++k) {
      const std::size_t j = v.j[k];
      f(j, v.separation(0, xi, p.x[j]), v.separation(1, yi, p.y[j]), v.separation(2, zi, p.z[j]), v.r2[k]);
    }
  }
  std::size_t pairs() const;  // recorded in all

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  struct Where {
    std::size_t start = 0;
    std::uint32_t thread = 0, count = kNone;
    double radius = 0;  // set(i, start, radius) only
    bool separations = true;  // the buffer's flag when the list was set
  };
  std::vector<Where> where_;
  double length_[3] = {0, 0, 0}, half_[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL};  // set_domain
  std::vector<PairBuffer> buffers_;
  // The particles each thread recorded since the last reset: a reset for the
  // same n forgets only those (a block substep records few of many). One
  // cache line per thread's vector, as each thread appends per particle.
  struct alignas(64) Recorded {
    std::vector<std::size_t> list;
  };
  std::vector<Recorded> recorded_;
};

class LevelGrid;

// Pair lists kept across evaluations (Verlet lists with a skin; Verlet 1967,
// Phys. Rev. 159, 98): each particle's candidates, every j within support +
// skin of it when they were built. While twice the largest displacement of
// any particle since then is below the skin, every pair within the support is
// among them (|r_ij| grew or shrank by at most that), so an evaluation takes
// its pairs from them without a grid scan. A particle's candidates are kept
// in the order of their Particles::order_key (the place in the one-process
// array, the same on every process), and take() computes r_i - r_j from the
// current positions (the minimum image along periodic axes): the pairs, their
// order and their separations are those of the positions alone, not of when
// the candidates were built, of the skin or of the process count.
class VerletLists {
 public:
  // Candidates within support + skin of each particle of `subset` (all if
  // null), from `grid` (built over p at its current positions, any radius).
  // hold() is false after a build for a subset.
  void build(const NeighbourGrid& grid, const Particles& p, const Domain& domain, double support, double skin,
             const std::vector<std::size_t>* subset = nullptr);
  // Whether the candidates still hold every pair within the support: built
  // for all of the same particles (ids, in the same places) and no particle
  // moved (minimum image) half the skin since.
  bool hold(const Particles& p) const;
  // i's pairs within the support at p's positions, in candidate order, as
  // i's list in `list` (the calling thread's buffer).
  void take(const Particles& p, std::size_t i, NeighbourList& list) const;
  // How many candidates were kept, and how many builds so far.
  std::size_t candidates() const;
  std::size_t builds() const { return builds_; }

  // Adaptive h (global steps): each particle's candidates are every j within
  // R_i = reach_per_h h_i (the h of p at the build) of it, from the gather
  // grid of `levels` built over p at its current positions. While a radius
  // r stays within R_i - moved(), every j within r of i is among i's
  // candidates: |r_ij| was at most moved() shorter at the build.
  void build(const LevelGrid& levels, const Particles& p, const Domain& domain, double reach_per_h);
  double reach(std::size_t i) const { return reach_[i]; }
  double smallest_reach() const { return reach_min_; }
  // Twice the largest displacement since the build (minimum image), with
  // room for the rounding of the compared distances; infinity where the
  // build was not of all of p's particles (ids in the same places).
  double moved(const Particles& p) const;
  // i's pairs within `radius` at p's positions, in candidate order, appended
  // to `out`; false (nothing appended) where radius + slack exceeds R_i.
  bool take_within(const Particles& p, std::size_t i, double radius, double slack, PairBuffer& out) const;
  // Whether every particle's per_h h_i + slack is within its R_i (with room
  // for rounding).
  bool reach_holds(const Particles& p, double slack, double per_h) const;
  // f(j, dx, dy, dz, r2) over i's candidates with r2 >= inner^2 (minimum
  // image at p's positions), in candidate order.
  template <class F>
  void for_each_beyond(const Particles& p, std::size_t i, double inner, F&& f) const {
    const Where w = where_[i];
    const std::uint32_t* c = buffers_[w.thread].j.data() + w.start;
    const double inner2 = inner * inner;
    for (std::size_t k = 0; k < w.count; ++k) {
      const std::size_t j = c[k];
      const double dx = nearest_image(p.x[i] - p.x[j], half_[0], length_[0]);
      const double dy = nearest_image(p.y[i] - p.y[j], half_[1], length_[1]);
      const double dz = nearest_image(p.z[i] - p.z[j], half_[2], length_[2]);
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= inner2) f(j, dx, dy, dz, r2);
    }
  }

 private:
  void collect(const NeighbourGrid& grid, const Particles& p, const std::vector<std::size_t>* subset, double reach,
               const double* reach_each);
  void set_domain(const Domain& domain);
  void keep_positions(const Particles& p);
  struct Where {
    std::size_t start = 0;
    std::uint32_t thread = 0, count = 0;
  };
  struct alignas(64) Buffer {
    std::vector<std::uint32_t, PairStorage<std::uint32_t>> j;
    std::size_t used = 0;
  };
  std::vector<Where> where_;
  std::vector<Buffer> buffers_;
  std::vector<double> x0_, y0_, z0_;  // positions at the build
  std::vector<std::uint64_t> id0_;
  bool whole_ = false;  // built for every particle (hold() may be true)
  bool periodic_[3] = {false, false, false};
  double length_[3] = {0, 0, 0}, half_[3] = {0, 0, 0};
  double support_sq_ = 0, skin_ = 0;
  std::vector<double> reach_;  // adaptive h: R_i of the build
  double reach_min_ = 0;
  std::size_t builds_ = 0;
};

// Adaptive h on global steps: i's pairs within `radius` (minimum image, in
// order_key order) from a scan of `grid`, appended to `out`: the pairs
// VerletLists::take_within gives, the same bits, from wherever the
// candidates came (by_index: p's array is in key order).
void keyed_collect(const NeighbourGrid& grid, const Particles& p, const Domain& domain, std::size_t i,
                   double radius, bool by_index, PairBuffer& out);
// f(j, dx, dy, dz, r2) for every j with r2 >= inner^2 (minimum image) and
// |r_ij| below support_per_h max(h_i, h_j) (to a relative 1e-6 beyond), in
// order_key order: the scatter search's pairs that may contribute, in the
// order of VerletLists::for_each_beyond.
template <class F>
void keyed_scatter(const LevelGrid& levels, const Particles& p, const Domain& domain, std::size_t i, double inner,
                   double support_per_h, F&& f);

// A fixed-h grid with the lists its first pass records (what the fixed-h
// passes search); with `kept`, the first pass takes each list from those
// candidates instead of scanning the grid.
struct ListedGrid {
  const NeighbourGrid& grid;
  NeighbourList& list;
  const VerletLists* kept = nullptr;
};

// A process holding part of a run, its domain and a halo: the figures of the
// whole run that a LevelGrid lays its grids out from, so that they are the
// single-process ones (DomainDecomposition). Over the owned particles of each
// process (each particle once): the run's bounds and count, smallest and
// largest h; reduce() makes v's first `mins` entries their minimum over the
// processes and the rest their sum; select(v, k) is the k-th smallest
// (0-based) of every process's v together, given their minimum and maximum.
struct SpreadFigures {
  const std::vector<std::size_t>* owned = nullptr;
  GridBounds bounds;
  double h_min = 0, h_max = 0;
  std::function<void(std::vector<double>& v, int mins)> reduce;
  std::function<double(const std::vector<double>& v, std::size_t k, double lo, double hi)> select;
};

class LevelGrid;
// The levels of an adaptive-h evaluation with the gather lists its density
// pass records (what the adaptive passes search).
// On global steps (`keyed`) the pairs are in order_key order with minimum-
// image separations, so that they do not depend on where they came from:
// from `kept` (candidates within their reach less `slack`) or a scan of
// `levels`; the j beyond a list's radius whose support reaches i from
// `kept` where `kept_beyond` and the widest support plus `slack` is within
// i's reach, else the levels' scatter search. A particle
// whose h iteration outgrew its kept reach is marked in `outgrown` and left
// as it was (its h, no list), to be solved again from a scan.
struct ListedLevels {
  const LevelGrid& levels;
  NeighbourList& list;
  bool keyed = false;
  const VerletLists* kept = nullptr;
  double slack = 0;
  bool kept_beyond = false;
  char* outgrown = nullptr;
  bool by_index = false;
  double widest = HUGE_VAL;  // keyed: the largest support 2 h_j (no pair beyond a list wider than it)
  const Domain* domain = nullptr;
};

// Neighbour search for variable smoothing lengths. Gather sums (r < 2 h_i) use
// one grid over all particles with cells as wide as the 90th-percentile support (or half). The
// gather-scatter sums of the forces (r < 2 max(h_i, h_j)) also need the j whose
// own support reaches i from beyond 2 h_i: for those the particles are split
// into levels by h (level L holds 2h <= w0 2^L, each level binned in its own
// grid), and only the levels whose largest support exceeds 2 h_i are searched,
// for j beyond 2 h_i (so no pair is found twice), skipping the cells whose
// particles' supports cannot reach beyond 2 h_i. Both are exact; a few
// wide-h particles (stream, halo) do not widen the cells of the dense disc.
class LevelGrid {
 public:
  // Grids from the current p.smoothing_length (support = support_per_h h).
  // With `run`, laid out from the whole run's figures (the smallest h, the
  // 90th percentile, each level's bounds, count and largest support).
  void build(const Particles& p, const Domain& domain, double support_per_h = 2.0,
             const SpreadFigures* run = nullptr);
  // After h changed (density pass): each level's largest support, so that
  // the scatter search stays exact whatever level a particle was put in.
  void update_support(const Particles& p, const SpreadFigures* run = nullptr);

  // f(j, dx, dy, dz, r2) for every j != skip with r_ij < radius.
  template <class F>
  void gather(const Particles& p, double xi, double yi, double zi, double radius, std::size_t skip,
              F&& f) const {
    all_.for_each_within(p, xi, yi, zi, radius, skip, f);
  }
  // f(...) once for every j != i with r_ij < max(radius_i, support of j's
  // level): a superset of the pairs with r_ij < 2 max(h_i, h_j).
  template <class F>
  void pairs(const Particles& p, std::size_t i, double radius_i, F&& f) const {
    all_.for_each_within(p, p.x[i], p.y[i], p.z[i], radius_i, i, f);
    scatter(p, i, radius_i, f);
  }
  // The second part of pairs(): the j beyond radius_i whose support reaches i.
  template <class F>
  void scatter(const Particles& p, std::size_t i, double radius_i, F&& f) const {
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
    for (const Level& l : levels_)
      if (!l.members.empty() && l.support > radius_i) l.grid.for_each_reaching(p, xi, yi, zi, l.support, radius_i, i, f);
  }
  // The grid of the gather searches.
  const NeighbourGrid& all() const { return all_; }
  std::size_t level_count() const { return levels_.size(); }

 private:
  struct Level {
    NeighbourGrid grid;
    std::vector<std::size_t> members;
    double support = 0;  // largest support_per_h h among the members
  };
  NeighbourGrid all_;
  std::vector<Level> levels_;
  double support_per_h_ = 2.0;
};

template <class F>
void keyed_scatter(const LevelGrid& levels, const Particles& p, const Domain& domain, std::size_t i, double inner,
                   double support_per_h, F&& f) {
  // The scatter search a little inside `inner` (its separations are of the
  // shifted point, which may round otherwise), then the minimum image's
  // test: the complement of keyed_collect's pairs within `inner`. The level
  // search's superset (j within its level's largest support) is cut to the
  // j whose support, or i's, may reach, before the sort.
  thread_local std::vector<std::uint32_t> js;
  js.clear();
  const double s2 = support_per_h * support_per_h * (1 + 1e-6), hi = p.smoothing_length[i];
  levels.scatter(p, i, inner * (1 - 1e-9), [&](std::size_t j, double, double, double, double r2) {
    const double h = std::max(hi, p.smoothing_length[j]);
    if (r2 < s2 * h * h) js.push_back(static_cast<std::uint32_t>(j));
  });
  if (js.empty()) return;
  std::sort(js.begin(), js.end(), [&](std::uint32_t a, std::uint32_t b) { return p.order_key[a] < p.order_key[b]; });
  double length[3], half[3];
  periodic_images(domain, length, half);
  const double inner2 = inner * inner;
  for (const std::uint32_t j : js) {
    const double dx = nearest_image(p.x[i] - p.x[j], half[0], length[0]);
    const double dy = nearest_image(p.y[i] - p.y[j], half[1], length[1]);
    const double dz = nearest_image(p.z[i] - p.z[j], half[2], length[2]);
    const double r2 = dx * dx + dy * dy + dz * dz;
    if (r2 >= inner2) f(j, dx, dy, dz, r2);
  }
}

}  // namespace sphdisc
