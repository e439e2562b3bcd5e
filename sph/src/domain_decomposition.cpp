#include "domain_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "sphdisc/error.hpp"
#include "sphdisc/processes.hpp"

#ifdef SPHDISC_HAVE_MPI
#include <mpi.h>
#endif

namespace sphdisc {

void assign_cell_order(const NeighbourGrid& grid, Particles& p) {
  const auto& order = grid.cell_order();
  const std::size_t ncell = grid.cell_count();
  constexpr std::uint64_t kPlace = 24;  // bits for the place in a cell
  if (ncell >= (std::uint64_t{1} << (62 - kPlace))) throw RuntimeError("cell order: more than 2^38 cells");
  for (std::size_t c = 0; c < ncell; ++c)
    if (grid.cell_end(c) - grid.cell_begin(c) >= (std::uint64_t{1} << kPlace))
      throw RuntimeError("cell order: more than 2^24 particles in one cell");
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < ncell; ++c) {
    const std::size_t b = grid.cell_begin(c);
    for (std::size_t s = b; s < grid.cell_end(c); ++s)
      p.order_key[order[s]] = (std::uint64_t{1} << 62) | (static_cast<std::uint64_t>(c) << kPlace) | (s - b);
  }
}

namespace {

// Adds the calling thread's CPU time over its scope to `into`.
class CpuTimer {
 public:
  explicit CpuTimer(double& into) : into_(into), start_(now()) {}
  ~CpuTimer() { into_ += now() - start_; }
  CpuTimer(const CpuTimer&) = delete;
  CpuTimer& operator=(const CpuTimer&) = delete;

 private:
  static double now() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }
  double& into_;
  double start_;
};

// The records a particle travels as, each a list of fields visited in one
// order at both ends. Every field travels with a migrated particle and a block
// substep's ghost.
struct WholeRecord {
  static constexpr std::size_t bytes = 0
#define SPHDISC_SIZE(type, name, ...) +sizeof(type)
      SPHDISC_PARTICLE_FIELDS(SPHDISC_SIZE)
#undef SPHDISC_SIZE
      ;
  template <class P, class F>
  static void each(P& p, F&& f) {
#define SPHDISC_VISIT(type, name, ...) f(p.name);
    SPHDISC_PARTICLE_FIELDS(SPHDISC_VISIT)
#undef SPHDISC_VISIT
  }
};

// A halo copy carries what the passes read of a neighbour before the
// refreshes bring its density-pass results (and stress): position, velocity,
// mass, h (the levels bin by it), and the id and key that place it.
#define SPHDISC_HALO_FIELDS(X) \
  X(x) X(y) X(z) X(vx) X(vy) X(vz) X(mass) X(smoothing_length) X(id) X(order_key)
struct HaloRecord {
  static constexpr std::size_t bytes = 0
#define SPHDISC_HALO_SIZE(name) +sizeof(Particles{}.name[0])
      SPHDISC_HALO_FIELDS(SPHDISC_HALO_SIZE)
#undef SPHDISC_HALO_SIZE
      ;
  template <class P, class F>
  static void each(P& p, F&& f) {
#define SPHDISC_VISIT(name) f(p.name);
    SPHDISC_HALO_FIELDS(SPHDISC_VISIT)
#undef SPHDISC_VISIT
  }
};
constexpr std::size_t kParticleBytes = WholeRecord::bytes, kHaloBytes = HaloRecord::bytes;

// Appends particle i as a Record.
template <class Record>
void pack(const Particles& p, std::size_t i, std::vector<unsigned char>& out) {
  const std::size_t at = out.size();
  out.resize(at + Record::bytes);
  unsigned char* o = out.data() + at;
  Record::each(p, [&](const auto& field) {
    std::memcpy(o, &field[i], sizeof(field[i]));
    o += sizeof(field[i]);
  });
}

// Appends the particles packed in `in` as Records (the fields a Record does
// not carry zero); returns how many.
template <class Record>
std::size_t unpack(const std::vector<unsigned char>& in, Particles& p) {
  const std::size_t count = in.size() / Record::bytes, base = p.size();
  p.resize(base + count);
  for (std::size_t k = 0; k < count; ++k) {
    const unsigned char* o = in.data() + k * Record::bytes;
    Record::each(p, [&](auto& field) {
      std::memcpy(&field[base + k], o, sizeof(field[base + k]));
      o += sizeof(field[base + k]);
    });
  }
  return count;
}

// The permutation that sorts the array by order (keys are unique).
std::vector<std::size_t> order_by_key(const Particles& p) {
  std::vector<std::size_t> perm(p.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  if (!std::is_sorted(p.order_key.begin(), p.order_key.end()))
    std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return p.order_key[a] < p.order_key[b]; });
  return perm;
}

template <class T>
void permute_vector(std::vector<T>& v, const std::vector<std::size_t>& perm) {
  std::vector<T> t(v.size());
  for (std::size_t i = 0; i < perm.size(); ++i) t[i] = v[perm[i]];
  v.swap(t);
}

// Morton key: the bits of the coarse cell's coordinates interleaved.
std::uint64_t morton(const int c[3], int dim) {
  std::uint64_t key = 0;
  for (int bit = 0; bit < 21; ++bit)
    for (int k = 0; k < dim; ++k) key |= static_cast<std::uint64_t>((c[k] >> bit) & 1) << (bit * dim + k);
  return key;
}

bool identity(const std::vector<std::size_t>& perm) {
  for (std::size_t i = 0; i < perm.size(); ++i)
    if (perm[i] != i) return false;
  return true;
}

}  // namespace

int DomainDecomposition::Coarse::coord(int k, double x) const {
  int c = static_cast<int>(std::floor((x - lo[k]) / w[k]));
  if (periodic[k]) {
    c %= n[k];
    if (c < 0) c += n[k];
    return c;
  }
  return c < 0 ? 0 : (c >= n[k] ? n[k] - 1 : c);
}

DomainDecomposition::DomainDecomposition(const Domain& domain)
    : domain_(domain), rank_(processes::rank()), size_(processes::size()) {}

void DomainDecomposition::keep_share(Particles& p) const {
  const std::size_t n = p.size();
  const std::size_t lo = n * rank_ / size_, hi = n * (rank_ + 1) / size_;
  std::vector<char> keep(n, 0);
  for (std::size_t i = lo; i < hi; ++i) keep[i] = 1;
  p.compact(keep);
}

namespace {
double g_collective_cpu_s = 0;  // in the static collectives below
std::uint64_t g_collectives = 0;  // collective calls, all of this file's
}  // namespace

double DomainDecomposition::collective_cpu_s() { return g_collective_cpu_s; }
std::uint64_t DomainDecomposition::collective_calls() { return g_collectives; }

#ifdef SPHDISC_HAVE_MPI

double DomainDecomposition::min_all(double v) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  double r = v;
  ++g_collectives;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return r;
}

std::uint64_t DomainDecomposition::sum_all(std::uint64_t v) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  std::uint64_t r = v;
  ++g_collectives;
  MPI_Allreduce(&v, &r, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  return r;
}

double DomainDecomposition::max_all(double v) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  double r = v;
  ++g_collectives;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return r;
}

bool DomainDecomposition::any_all(bool v) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  int a = v ? 1 : 0, r = 0;
  ++g_collectives;
  MPI_Allreduce(&a, &r, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return r != 0;
}

std::vector<double> DomainDecomposition::all_gather(const std::vector<double>& v, std::vector<int>* lengths) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  int mine = static_cast<int>(v.size());
  if (mine > 0) {
    counts_.messages += size_ - 1;
    counts_.bytes += v.size() * sizeof(double) * (size_ - 1);
  }
  std::vector<int> counts(size_), displ(size_, 0);
  ++g_collectives;
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 1; r < size_; ++r) displ[r] = displ[r - 1] + counts[r - 1];
  std::vector<double> all(static_cast<std::size_t>(displ[size_ - 1] + counts[size_ - 1]));
  ++g_collectives;
  MPI_Allgatherv(v.data(), mine, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  if (lengths) *lengths = counts;
  return all;
}

namespace {
int g_mins = 0;  // reduce_all's split, for the operation below (one call at a time)
void min_then_sum(void* in, void* inout, int* len, MPI_Datatype*) {
  const double* a = static_cast<const double*>(in);
  double* b = static_cast<double*>(inout);
  for (int k = 0; k < *len; ++k) b[k] = k < g_mins ? std::min(a[k], b[k]) : a[k] + b[k];
}
}  // namespace

void DomainDecomposition::reduce_all(std::vector<double>& v, int mins) {
  const CpuTimer in_mpi(g_collective_cpu_s);
  static MPI_Op op = [] {
    MPI_Op o;
    MPI_Op_create(&min_then_sum, 1, &o);
    return o;
  }();
  g_mins = mins;
  ++g_collectives;
  MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, op, MPI_COMM_WORLD);
}

std::vector<unsigned char> DomainDecomposition::exchange_bytes(const std::vector<std::vector<unsigned char>>& b,
                                                              std::vector<int>* from, const std::vector<int>* expect) {
  std::vector<int> send(size_), recv(size_), sdispl(size_, 0), rdispl(size_, 0);
  std::vector<unsigned char> flat;
  for (int r = 0; r < size_; ++r) {
    if (b[r].size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
      throw RuntimeError("halo exchange: more than 1 GiB for one process");
    send[r] = static_cast<int>(b[r].size());
    sdispl[r] = static_cast<int>(flat.size());
    flat.insert(flat.end(), b[r].begin(), b[r].end());
    if (r != rank_ && send[r] > 0) {
      ++counts_.messages;
      counts_.bytes += b[r].size();
    }
  }
  const CpuTimer in_mpi(counts_.mpi_cpu_s);
  if (expect) recv = *expect;
  else {
    ++g_collectives;
    MPI_Alltoall(send.data(), 1, MPI_INT, recv.data(), 1, MPI_INT, MPI_COMM_WORLD);
  }
  for (int r = 1; r < size_; ++r) rdispl[r] = rdispl[r - 1] + recv[r - 1];
  std::vector<unsigned char> in(static_cast<std::size_t>(rdispl[size_ - 1] + recv[size_ - 1]));
  ++g_collectives;
  MPI_Alltoallv(flat.data(), send.data(), sdispl.data(), MPI_BYTE, in.data(), recv.data(), rdispl.data(), MPI_BYTE,
                MPI_COMM_WORLD);
  if (from) *from = recv;
  return in;
}

void DomainDecomposition::gather_to_root(Particles& p) {
  std::vector<unsigned char> mine;
  mine.reserve(p.size() * kParticleBytes);
  for (std::size_t i = 0; i < p.size(); ++i) pack<WholeRecord>(p, i, mine);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_), displ(size_, 0);
  ++g_collectives;
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (rank_ != 0 && n > 0) {
    ++counts_.messages;
    counts_.bytes += mine.size();
  }
  std::vector<unsigned char> all;
  if (rank_ == 0) {
    for (int r = 1; r < size_; ++r) displ[r] = displ[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(displ[size_ - 1] + counts[size_ - 1]));
  }
  ++g_collectives;
  MPI_Gatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displ.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  p.resize(0);
  if (rank_ != 0) return;
  unpack<WholeRecord>(all, p);
  const auto perm = order_by_key(p);
  if (!identity(perm)) p.permute(perm);
}

#else

double DomainDecomposition::min_all(double v) { return v; }
std::uint64_t DomainDecomposition::sum_all(std::uint64_t v) { return v; }
bool DomainDecomposition::any_all(bool v) { return v; }
double DomainDecomposition::max_all(double v) { return v; }
std::vector<double> DomainDecomposition::all_gather(const std::vector<double>& v, std::vector<int>* lengths) {
  if (lengths) lengths->assign(1, static_cast<int>(v.size()));
  return v;
}
void DomainDecomposition::reduce_all(std::vector<double>&, int) {}
std::vector<unsigned char> DomainDecomposition::exchange_bytes(const std::vector<std::vector<unsigned char>>& b,
                                                              std::vector<int>* from, const std::vector<int>*) {
  if (from) from->assign(1, static_cast<int>(b[0].size()));
  return b[0];
}
void DomainDecomposition::gather_to_root(Particles&) {}

#endif

int DomainDecomposition::owner(const Particles& p, std::size_t i) const {
  const double x[3] = {p.x[i], p.y[i], p.z[i]};
  int c[3] = {0, 0, 0};
  for (int k = 0; k < domain_.dimensions; ++k) c[k] = coarse_.coord(k, x[k]);
  return owner_[coarse_.cell(c)];
}

void DomainDecomposition::rebalance(const Particles& p, const GridBounds& b, double depth) {
  // A coarse grid of cells at least `depth` wide over the run's bounds (the
  // periodic box), at most 2^16 cells (each a unit of the balance).
  Coarse g;
  g.depth = depth;
  const int dim = domain_.dimensions;
  for (double width = depth;; width *= 1.25) {
    std::size_t cells = 1;
    for (int k = 0; k < dim; ++k) {
      g.periodic[k] = domain_.periodic[k];
      g.lo[k] = g.periodic[k] ? domain_.box_min[k] : b.lo[k];
      const double len = g.periodic[k] ? domain_.box_max[k] - domain_.box_min[k] : b.hi[k] - b.lo[k];
      g.n[k] = std::max(1, static_cast<int>(std::floor(len / width)));
      g.w[k] = std::max(len / g.n[k], width);
      cells *= static_cast<std::size_t>(g.n[k]);
    }
    if (cells <= 65536) break;
  }
  coarse_ = g;
  const std::size_t ncell = static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2];
  // Each particle's cost from the last evaluation (the mean for those made since).
  double known = 0;
  for (float c : cost_) known += c;
  const double fallback = cost_.empty() ? 1.0 : known / static_cast<double>(cost_.size());
  std::vector<double> cost(ncell, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto it = std::lower_bound(cost_order_.begin(), cost_order_.end(), p.order_key[i]);
    const double c = it != cost_order_.end() && *it == p.order_key[i] ? cost_[it - cost_order_.begin()] : fallback;
    const double x[3] = {p.x[i], p.y[i], p.z[i]};
    int cc[3] = {0, 0, 0};
    for (int k = 0; k < dim; ++k) cc[k] = g.coord(k, x[k]);
    cost[g.cell(cc)] += c;
  }
#ifdef SPHDISC_HAVE_MPI
  ++g_collectives;
  MPI_Allreduce(MPI_IN_PLACE, cost.data(), static_cast<int>(ncell), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
#endif
  // Cells in Morton order, cut into size_ runs of equal cost.
  std::vector<std::pair<std::uint64_t, std::size_t>> keyed(ncell);
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y)
      for (int x = 0; x < g.n[0]; ++x) {
        const int c[3] = {x, y, z};
        keyed[g.cell(c)] = {morton(c, dim), g.cell(c)};
      }
  std::sort(keyed.begin(), keyed.end());
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
  owner_.assign(ncell, 0);
  double before = 0;
  for (std::size_t k = 0; k < ncell; ++k) {
    const std::size_t c = keyed[k].second;
    const double mid = total > 0 ? (before + 0.5 * cost[c]) / total : (k + 0.5) / static_cast<double>(ncell);
    owner_[c] = std::min(size_ - 1, static_cast<int>(mid * size_));
    before += cost[c];
  }
  balanced_ = true;
  since_rebalance_ = 0;
  ++counts_.rebalances;
}

void DomainDecomposition::exchange(Particles& p, double radius, int layers, bool reorder, NeighbourGrid& grid,
                                   const Hydro* adaptive) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  ++counts_.exchanges;
  // The run's bounds and count: the single-process grid's layout.
  GridBounds b;
  double h_lo = std::numeric_limits<double>::max(), h_hi = 0, reach_hi = 0, ids = 0;
  for (std::uint64_t id : p.id) ids = std::max(ids, static_cast<double>(id) + 1);
  for (double h : p.smoothing_length) {
    h_lo = std::min(h_lo, h);
    h_hi = std::max(h_hi, h);
  }
  if (adaptive)
    for (std::size_t i = 0; i < p.size(); ++i) reach_hi = std::max(reach_hi, reach(*adaptive, p.smoothing_length[i], p.id[i]));
#ifdef SPHDISC_HAVE_MPI
  double ext[6];
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::max(), hi = -lo;
    const auto& c = k == 0 ? p.x : k == 1 ? p.y : p.z;
    for (double v : c) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    ext[k] = lo;
    ext[3 + k] = -hi;
  }
  // The bounds, the count and the last evaluation's cost (its maximum and
  // sum, for the load imbalance) in one all-reduce: the count and costs are
  // integers, exact as doubles below 2^53 in any order.
  double most = 0, sum = 0;
  {
    const CpuTimer in_mpi(counts_.mpi_cpu_s);
    std::vector<double> v = {ext[0], ext[1], ext[2], ext[3], ext[4], ext[5], -local_cost_, h_lo, -h_hi, -reach_hi,
                             -ids, static_cast<double>(p.size()), local_cost_};
    reduce_all(v, 11);
    for (int k = 0; k < 6; ++k) ext[k] = v[k];
    most = -v[6];
    h_lo = v[7];
    h_hi = -v[8];
    reach_hi = -v[9];
    ids = -v[10];
    b.n = static_cast<std::size_t>(v[11]);
    sum = v[12];
  }
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = b.n ? ext[k] : 0.0;
    b.hi[k] = b.n ? -ext[3 + k] : 0.0;
  }
  counts_.imbalance = sum > 0 ? most * size_ / sum - 1.0 : 0.0;
#endif
  total_ = b.n;
  // Halo depth: `layers` kernel supports (the neighbours of each owned
  // particle), and for a reorder whole grid cells around each owned particle
  // (the reorder's cell places).
  const double diagonal = std::sqrt(static_cast<double>(domain_.dimensions)) * NeighbourGrid::widest_cell(b, radius, domain_);
  const double uniform = std::max(layers * radius, reorder ? diagonal : 0.0);
  const double depth = std::max(uniform, reach_hi) * (1.0 + 1e-9);  // adaptive h: the widest reach
  bool narrow = false;
  for (int k = 0; k < domain_.dimensions; ++k) narrow = narrow || coarse_.w[k] < depth;
  ++since_rebalance_;
  if (!balanced_ || narrow || (counts_.imbalance > kRebalanceAbove && since_rebalance_ >= 5))
    // (Adaptive h: cells a quarter wider than the widest reach, so that h
    // growing does not make them narrow again at once; narrower again when
    // the reach shrinks.)
    rebalance(p, b, adaptive ? std::max(1.25 * depth, radius) : std::max({depth, coarse_.depth, radius}));

  // Migration: each particle to its owner.
  std::vector<std::vector<unsigned char>> out(size_);
  std::vector<char> keep(p.size(), 1);
  std::size_t leaving = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int o = owner(p, i);
    if (o == rank_) continue;
    pack<WholeRecord>(p, i, out[o]);
    keep[i] = 0;
    ++leaving;
  }
  if (leaving) p.compact(keep);
  counts_.migrated += unpack<WholeRecord>(exchange_bytes(out), p);
  const std::size_t owned = p.size();

  // Halo: copies of the owned particles within `depth` of a coarse cell of
  // another process (cells are at least `depth` wide: the adjacent ones).
  // Adaptive h: within the particle's reach or the cell's (the widest of its
  // particles', all-reduced; as floats rounded up).
  for (auto& o : out) o.clear();
  send_ids_.assign(size_, {});
  const int dim = domain_.dimensions;
  const double d2 = depth * depth;
  std::vector<float> cell_reach;
  auto reach_of = [&](std::size_t i) {
    return std::max(reach(*adaptive, p.smoothing_length[i], p.id[i]), uniform) * (1.0 + 1e-9);
  };
  if (adaptive) {
    cell_reach.assign(static_cast<std::size_t>(coarse_.n[0]) * coarse_.n[1] * coarse_.n[2], 0.0f);
    for (std::size_t i = 0; i < owned; ++i) {
      const double x[3] = {p.x[i], p.y[i], p.z[i]};
      int c[3] = {0, 0, 0};
      for (int k = 0; k < dim; ++k) c[k] = coarse_.coord(k, x[k]);
      float& r = cell_reach[coarse_.cell(c)];
      r = std::max(r, std::nextafter(static_cast<float>(reach_of(i)), HUGE_VALF));
    }
#ifdef SPHDISC_HAVE_MPI
    const CpuTimer in_mpi(counts_.mpi_cpu_s);
    ++g_collectives;
    MPI_Allreduce(MPI_IN_PLACE, cell_reach.data(), static_cast<int>(cell_reach.size()), MPI_FLOAT, MPI_MAX,
                  MPI_COMM_WORLD);
    if (size_ > 1) {  // an all-reduce counted as its vector sent once
      counts_.bytes += cell_reach.size() * sizeof(float);
      ++counts_.messages;
    }
#endif
  }
  std::vector<int> to;
  for (std::size_t i = 0; i < owned; ++i) {
    const double x[3] = {p.x[i], p.y[i], p.z[i]};
    int c[3] = {0, 0, 0};
    for (int k = 0; k < dim; ++k) c[k] = coarse_.coord(k, x[k]);
    const double own_reach = adaptive ? reach_of(i) : 0.0;
    to.clear();
    const int span[3] = {dim > 0 ? 1 : 0, dim > 1 ? 1 : 0, dim > 2 ? 1 : 0};
    for (int oz = -span[2]; oz <= span[2]; ++oz)
      for (int oy = -span[1]; oy <= span[1]; ++oy)
        for (int ox = -span[0]; ox <= span[0]; ++ox) {
          const int off[3] = {ox, oy, oz};
          int nc[3] = {0, 0, 0};
          double r2 = 0;
          bool inside = true;
          for (int k = 0; k < dim && inside; ++k) {
            const Coarse& g = coarse_;
            int ck = c[k] + off[k];
            if (g.periodic[k]) ck = ((ck % g.n[k]) + g.n[k]) % g.n[k];
            else if (ck < 0 || ck >= g.n[k]) inside = false;
            nc[k] = ck;
            if (!inside) break;
            // Distance from x to the cell's interval (edge cells reach out
            // without end: particles beyond the grid are clamped into them).
            double a = g.lo[k] + ck * g.w[k], e = a + g.w[k];
            if (!g.periodic[k] && ck == 0) a = -HUGE_VAL;
            if (!g.periodic[k] && ck == g.n[k] - 1) e = HUGE_VAL;
            auto gap = [&](double v) { return v < a ? a - v : (v > e ? v - e : 0.0); };
            double dk = gap(x[k]);
            if (g.periodic[k]) {
              const double len = g.w[k] * g.n[k];
              dk = std::min({dk, gap(x[k] - len), gap(x[k] + len)});
            }
            r2 += dk * dk;
          }
          if (!inside) continue;
          if (adaptive) {
            const double d = std::max(own_reach, static_cast<double>(cell_reach[coarse_.cell(nc)]));
            if (r2 >= d * d) continue;
          } else if (r2 >= d2) {
            continue;
          }
          const int o = owner_[coarse_.cell(nc)];
          if (o != rank_ && std::find(to.begin(), to.end(), o) == to.end()) to.push_back(o);
        }
    for (int o : to) {
      pack<HaloRecord>(p, i, out[o]);
      send_ids_[o].push_back(p.id[i]);
    }
  }
  std::vector<int> from;
  counts_.halo_particles += unpack<HaloRecord>(exchange_bytes(out, &from), p);
  halo_.assign(p.size(), 1);
  std::fill(halo_.begin(), halo_.begin() + owned, 0);
  recv_ids_.assign(size_, {});
  for (std::size_t r = 0, i = owned; r < from.size(); ++r)
    for (std::size_t k = 0; k < static_cast<std::size_t>(from[r]) / kHaloBytes; ++k) recv_ids_[r].push_back(p.id[i++]);

  // Every array in the single-process relative order.
  auto sort_by_key = [&] {
    const auto perm = order_by_key(p);
    if (identity(perm)) return;
    p.permute(perm);
    permute_vector(halo_, perm);
  };
  sort_by_key();
  grid.build(p, radius, domain_, nullptr, 0.0, &b);
  if (reorder && b.n > 1) {
    // Owned particles' cells are whole here (depth >= a cell's diagonal): their
    // keys are those of the single-process reorder. The halo's are not, but
    // keep its relative order within each cell, all that this evaluation reads.
    assign_cell_order(grid, p);
    p.permute(grid.cell_order());
    permute_vector(halo_, grid.cell_order());
    grid.build(p, radius, domain_, nullptr, 0.0, &b);
  }
  link_halo(p);
  if (adaptive) {
    counts_.adaptive = true;
    ids_now_ = static_cast<std::uint64_t>(ids);
    h_before_.resize(owned_.size());
    reach_before_.resize(owned_.size());
    for (std::size_t k = 0; k < owned_.size(); ++k) {
      const std::size_t i = owned_[k];
      h_before_[k] = p.smoothing_length[i];
      reach_before_[k] = reach(*adaptive, p.smoothing_length[i], p.id[i]);
    }
    figures_.owned = &owned_;
    figures_.bounds = b;
    figures_.h_min = h_lo;
    figures_.h_max = h_hi;
    figures_.reduce = [this](std::vector<double>& v, int mins) { reduce_counted(v, mins); };
    figures_.select = [this](const std::vector<double>& v, std::size_t k, double lo, double hi) {
      return select(v, k, lo, hi);
    };
  }
}

double DomainDecomposition::reach(const Hydro& hydro, double h, std::uint64_t id) const {
  double factor = id >= seen_below_ ? fresh_ : 1.0;
  if (!widen_.empty()) {
    const auto it = std::lower_bound(widen_.begin(), widen_.end(), std::pair{id, 0.0});
    if (it != widen_.end() && it->first == id) factor = std::max(factor, it->second);
  }
  // No gather reaches beyond 2 h_max, whatever a widening asks for.
  return std::min(hydro.first_gather(h) * factor, std::max(hydro.first_gather(h), hydro.widest_gather()));
}

bool DomainDecomposition::halo_held(Particles& p, const Hydro& hydro) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  // Of each owned particle that gathered beyond its reach (its halo covered
  // that, at least: its cell's covered more), the factor to its widest
  // gather, negated; of each whose h grew by more than 5%, that growth: it
  // reaches as much farther at the next exchange (a gas expanding). A
  // particle in its first evaluation (injected since the last) reaches as
  // far as the widest such first gather yet. Every process's, wherever the particle goes next (a
  // rebalance may move it), as (id bits, factor) pairs.
  std::vector<double> mine;
  for (std::size_t k = 0; k < owned_.size(); ++k) {
    const std::size_t i = owned_[k];
    const double need = hydro.gathered_within(i), growth = p.smoothing_length[i] / h_before_[k];
    double factor = 0;
    if (need > reach_before_[k]) factor = -need / hydro.first_gather(h_before_[k]) * (1 + 1e-9);
    else if (growth > 1.05) factor = growth;
    if (factor == 0) continue;
    double bits = 0;
    std::memcpy(&bits, &p.id[i], 8);
    mine.insert(mine.end(), {bits, factor});
  }
  const std::vector<double> all = all_gather(mine);
  std::vector<std::pair<std::uint64_t, double>> w;
  bool short_of = false;
  for (std::size_t k = 0; k + 1 < all.size(); k += 2) {
    std::uint64_t id = 0;
    std::memcpy(&id, &all[k], 8);
    short_of = short_of || all[k + 1] < 0;
    if (all[k + 1] < 0 && id >= seen_below_) fresh_ = std::max(fresh_, -all[k + 1]);
    w.emplace_back(id, std::abs(all[k + 1]));
  }
  if (short_of)  // the widening of the last exchange stays (the same evaluation again)
    for (const auto& e : widen_) w.push_back(e);
  std::sort(w.begin(), w.end());
  widen_.clear();
  for (const auto& e : w)  // the widest of each id's
    if (!widen_.empty() && widen_.back().first == e.first) widen_.back().second = e.second;
    else widen_.push_back(e);
  if (!short_of) {
    seen_below_ = ids_now_;
    return true;
  }
  ++counts_.retries;
  --counts_.exchanges;  // the evaluation redone counts once (its bytes twice)
  for (std::size_t k = 0; k < owned_.size(); ++k) p.smoothing_length[owned_[k]] = h_before_[k];
  drop_halo(p);
  owned_.clear();
  return false;
}

void DomainDecomposition::reduce_counted(std::vector<double>& v, int mins) {
  const CpuTimer in_mpi(counts_.mpi_cpu_s);
  reduce_all(v, mins);
  if (size_ > 1 && !v.empty()) {  // an all-reduce counted as its vector sent once
    counts_.bytes += v.size() * sizeof(double);
    ++counts_.messages;
  }
}

double DomainDecomposition::select(const std::vector<double>& v, std::size_t k, double lo, double hi) {
  // Positive doubles order as their bit patterns do. Every value left lies in
  // [lo, hi] and shares their leading bits; the next 6 bits cut that range
  // into 64 bins, and one all-reduce gives each bin's count, least and
  // greatest value. The bin holding the k-th becomes [lo, hi]: at least 6
  // more bits known a round, and where the values cluster (many h alike)
  // the bin's extremes fix many more. Done when lo = hi.
  auto bits = [](double x) {
    std::uint64_t u = 0;
    std::memcpy(&u, &x, 8);
    return u;
  };
  constexpr int kBits = 6, kBins = 1 << kBits;
  std::vector<double> r(3 * kBins);
  while (lo < hi) {
    const std::uint64_t a = bits(lo), b = bits(hi);
    int known = 0;  // leading bits alike (the sign bits: at least 1)
    while (known < 64 && ((a ^ b) >> (63 - known) & 1) == 0) ++known;
    const int d = std::min(kBits, 64 - known), shift = 64 - known - d;
    for (int j = 0; j < kBins; ++j) {
      r[j] = HUGE_VAL;           // least (a minimum)
      r[kBins + j] = HUGE_VAL;   // -greatest (a minimum)
      r[2 * kBins + j] = 0;      // count (a sum)
    }
    for (double x : v) {
      if (x < lo || x > hi) continue;
      const std::size_t j = (bits(x) >> shift) & ((std::uint64_t{1} << d) - 1);
      r[j] = std::min(r[j], x);
      r[kBins + j] = std::min(r[kBins + j], -x);
      r[2 * kBins + j] += 1.0;
    }
    reduce_counted(r, 2 * kBins);
    std::size_t j = 0;
    double below = 0;
    while (below + r[2 * kBins + j] <= static_cast<double>(k)) below += r[2 * kBins + j++];
    k -= static_cast<std::size_t>(below);
    lo = r[j];
    hi = -r[kBins + j];
  }
  return lo;
}

void DomainDecomposition::link_halo(const Particles& p) {
  // Both ends list a peer's copies in id order: the values a refresh sends
  // land on the copies they belong to.
  std::vector<std::pair<std::uint64_t, std::size_t>> by_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) by_id[i] = {p.id[i], i};
  std::sort(by_id.begin(), by_id.end());
  auto indices = [&](std::vector<std::uint64_t>& ids) {
    std::sort(ids.begin(), ids.end());
    std::vector<std::size_t> at(ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k)
      at[k] = std::lower_bound(by_id.begin(), by_id.end(), std::pair{ids[k], std::size_t{0}})->second;
    return at;
  };
  send_at_.assign(size_, {});
  recv_at_.assign(size_, {});
  for (int r = 0; r < size_; ++r) {
    send_at_[r] = indices(send_ids_[r]);
    recv_at_[r] = indices(recv_ids_[r]);
  }
  owned_.clear();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!halo_[i]) owned_.push_back(i);
}

void DomainDecomposition::refresh(const std::vector<SharedField>& written) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  const std::size_t per = 8 * written.size();
  std::vector<std::vector<unsigned char>> out(size_);
  for (int r = 0; r < size_; ++r) {
    out[r].resize(send_at_[r].size() * per);
    unsigned char* o = out[r].data();
    for (std::size_t i : send_at_[r])
      for (const SharedField& f : written) {
        std::memcpy(o, f.data + 8 * i, 8);
        o += 8;
      }
  }
  std::vector<int> from;
  const std::vector<unsigned char> in = exchange_bytes(out, &from);
  const unsigned char* o = in.data();
  for (int r = 0; r < size_; ++r) {
    if (static_cast<std::size_t>(from[r]) != recv_at_[r].size() * per)
      throw RuntimeError("halo refresh: process " + std::to_string(r) + " sent " + std::to_string(from[r]) +
                         " bytes where " + std::to_string(recv_at_[r].size() * per) + " were expected");
    for (std::size_t i : recv_at_[r])
      for (const SharedField& f : written) {
        std::memcpy(f.data + 8 * i, o, 8);
        o += 8;
      }
  }
  ++counts_.refreshes;
}

void DomainDecomposition::drop_halo(Particles& p) {
  std::vector<char> keep(halo_.size());
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = !halo_[i];
  p.compact(keep);
  halo_.clear();
}

int DomainDecomposition::owner_at(double x, double y, double z) const {
  const double r[3] = {x, y, z};
  int c[3] = {0, 0, 0};
  for (int k = 0; k < domain_.dimensions; ++k) c[k] = coarse_.coord(k, r[k]);
  return owner_[coarse_.cell(c)];
}

bool DomainDecomposition::owns(double x, double y, double z) const { return owner_at(x, y, z) == rank_; }

void DomainDecomposition::measure(const Particles& p, const Hydro& hydro) {
  cost_order_.clear();
  cost_.clear();
  local_cost_ = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double c = 1.0 + static_cast<double>(hydro.neighbour_count(i));
    cost_order_.push_back(p.order_key[i]);
    cost_.push_back(static_cast<float>(c));
    local_cost_ += c;
  }
  std::vector<std::size_t> perm(cost_order_.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return cost_order_[a] < cost_order_[b]; });
  permute_vector(cost_order_, perm);
  permute_vector(cost_, perm);
}

void DomainDecomposition::import_ghosts(Particles& p, const std::vector<std::vector<std::size_t>>& exports,
                                        std::uint64_t now) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  ++counts_.exchanges;
  exported_ = exports;
  now_ = now;
  own_ = p.size();
  std::vector<std::vector<unsigned char>> out(size_);
  for (int r = 0; r < size_; ++r)
    for (std::size_t i : exports[r]) pack<WholeRecord>(p, i, out[r]);
  std::vector<int> from;
  const std::vector<unsigned char> in = exchange_bytes(out, &from);
  ghost_from_.assign(size_ + 1, own_);
  for (int r = 0; r < size_; ++r)
    ghost_from_[r + 1] = ghost_from_[r] + static_cast<std::size_t>(from[r]) / kParticleBytes;
  ghosts_ = unpack<WholeRecord>(in, p);
  counts_.halo_particles += ghosts_;
}

void DomainDecomposition::refresh_ghosts(Particles& p, const std::vector<SharedField>& written) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  const std::size_t per = 8 * written.size();
  auto active = [&](std::size_t i) { return p.tick_start[i] + p.tick_length[i] == now_; };
  std::vector<std::vector<unsigned char>> out(size_);
  std::vector<int> expect(size_, 0);
  for (int r = 0; r < size_; ++r) {
    for (std::size_t i : exported_[r])
      if (active(i))
        for (const SharedField& f : written) out[r].insert(out[r].end(), f.data + 8 * i, f.data + 8 * i + 8);
    for (std::size_t g = ghost_from_[r]; g < ghost_from_[r + 1]; ++g) expect[r] += active(g) ? static_cast<int>(per) : 0;
  }
  const std::vector<unsigned char> in = exchange_bytes(out, nullptr, &expect);
  const unsigned char* o = in.data();
  for (int r = 0; r < size_; ++r)
    for (std::size_t g = ghost_from_[r]; g < ghost_from_[r + 1]; ++g)
      if (active(g))
        for (const SharedField& f : written) {
          std::memcpy(f.data + 8 * g, o, 8);
          o += 8;
        }
  ++counts_.refreshes;
}

void DomainDecomposition::keep_signals(const Particles& p) {
  signals_.assign(size_, {});
  for (int r = 0; r < size_; ++r) {
    const std::size_t n = ghost_from_[r + 1] - ghost_from_[r];
    signals_[r].resize(8 * n);
    for (std::size_t k = 0; k < n; ++k) std::memcpy(signals_[r].data() + 8 * k, &p.dt_signal[ghost_from_[r] + k], 8);
  }
  signalled_ = exported_;
  signals_at_ = now_;
}

void DomainDecomposition::drop_signals() {
  signals_.clear();
  signalled_.clear();
}

std::uint64_t DomainDecomposition::next_substep(std::uint64_t next, Particles& p, std::vector<std::size_t>& arrived) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  std::vector<std::vector<unsigned char>> out = std::move(signals_);
  out.resize(size_);
  signalled_.resize(size_);
  std::vector<int> expect(size_, 0);
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    const unsigned char* at = reinterpret_cast<const unsigned char*>(&next);
    out[r].insert(out[r].end(), at, at + 8);
    expect[r] = static_cast<int>(8 * signalled_[r].size() + 8);
  }
  const std::vector<unsigned char> in = exchange_bytes(out, nullptr, &expect);
  const unsigned char* o = in.data();
  std::uint64_t earliest = next;
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    for (std::size_t i : signalled_[r]) {
      double v = 0;
      std::memcpy(&v, o, 8);
      o += 8;
      if (p.tick_start[i] != signals_at_ && v < p.dt_signal[i]) {
        p.dt_signal[i] = v;
        arrived.push_back(i);
      }
    }
    std::uint64_t theirs = 0;
    std::memcpy(&theirs, o, 8);
    o += 8;
    earliest = std::min(earliest, theirs);
  }
  drop_signals();
  return earliest;
}

void DomainDecomposition::gather_substep(const std::vector<double>& near, const Particles& p,
                                         const ActiveSet& active) {
  // How many of the values are near the injectors, then those, then the active.
  std::vector<double> mine = {static_cast<double>(near.size())};
  mine.reserve(1 + near.size() + 3 * active.size());
  mine.insert(mine.end(), near.begin(), near.end());
  for (std::size_t i : active) mine.insert(mine.end(), {p.x[i], p.y[i], p.z[i]});
  std::vector<int> lengths;
  const std::vector<double> all = all_gather(mine, &lengths);
  near_all_.clear();
  active_at_.assign(size_, {});
  const double* o = all.data();
  for (int r = 0; r < size_; ++r) {
    const auto n = static_cast<std::size_t>(o[0]), m = static_cast<std::size_t>(lengths[r]);
    near_all_.insert(near_all_.end(), o + 1, o + 1 + n);
    if (r != rank_) active_at_[r].assign(o + 1 + n, o + m);
    o += m;
  }
}

void DomainDecomposition::add_injected(double x, double y, double z) {
  const int r = owner_at(x, y, z);
  if (r != rank_) active_at_[r].insert(active_at_[r].end(), {x, y, z});
}

void DomainDecomposition::drop_ghosts(Particles& p) {
  p.resize(own_);
  ghosts_ = 0;
  exported_.clear();
}

void DomainDecomposition::finish(Particles& p, const Hydro& hydro) {
  const CpuTimer in_exchange(counts_.exchange_cpu_s);
  cost_order_.clear();
  cost_.clear();
  local_cost_ = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (halo_[i]) continue;
    const double c = 1.0 + static_cast<double>(hydro.neighbour_count(i));
    cost_order_.push_back(p.order_key[i]);
    cost_.push_back(static_cast<float>(c));
    local_cost_ += c;
  }
  std::vector<char> keep(halo_.size());
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = !halo_[i];
  p.compact(keep);
  halo_.clear();
  owned_.clear();
  send_at_.clear();
  recv_at_.clear();
}

ForceShare::ForceShare() : rank_(processes::rank()), size_(processes::size()) { counts_.shared = true; }

ActiveSet ForceShare::cut(const Particles& p, const ActiveSet* active, int dimensions) {
  const std::size_t n = active ? active->size() : p.size();
  // The support's volume over h^d: 2h, pi (2h)^2, 4/3 pi (2h)^3.
  const double volume = dimensions == 1 ? 4.0 : dimensions == 2 ? 4.0 * M_PI : 32.0 * M_PI / 3.0;
  std::vector<double> before(n + 1, 0.0);  // cost of the particles before each, in order
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const double neighbours = p.mass[i] > 0 ? p.density[i] * volume * std::pow(p.smoothing_length[i], dimensions) / p.mass[i] : 0.0;
    before[k + 1] = before[k] + 1.0 + (std::isfinite(neighbours) ? neighbours : 0.0);
  }
  runs_.assign(size_, {});
  std::size_t from = 0;
  for (int r = 0; r < size_; ++r) {
    std::size_t to = n;
    if (r + 1 < size_) {
      const double share = before[n] * (r + 1) / size_;
      to = static_cast<std::size_t>(std::lower_bound(before.begin() + from, before.end(), share) - before.begin());
      to = std::min(std::max(to, from), n);
    }
    runs_[r].reserve(to - from);
    for (std::size_t k = from; k < to; ++k) runs_[r].push_back(active ? (*active)[k] : k);
    from = to;
  }
  return runs_[rank_];
}

#ifdef SPHDISC_HAVE_MPI

void ForceShare::exchange(const std::vector<SharedField>& written, const Hydro* measured) {
  const std::size_t per = written.size() * 8;  // bytes per particle
  const ActiveSet& own_run = runs_[rank_];
  if (own_run.size() * per > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
    throw RuntimeError("force share: more than 1 GiB for one process");
  std::vector<unsigned char> mine(own_run.size() * per);
  for (std::size_t k = 0; k < own_run.size(); ++k)
    for (std::size_t f = 0; f < written.size(); ++f)
      std::memcpy(mine.data() + k * per + 8 * f, written[f].data + 8 * own_run[k], 8);
  double cost = 0;
  if (measured)
    for (std::size_t i : own_run) cost += 1.0 + static_cast<double>(measured->neighbour_count(i));
  // Every process cut the same active set alike; each says how long its own
  // run is (a check that the copies of the run have not parted) and its cost.
  const double own[2] = {static_cast<double>(own_run.size()), cost};
  std::vector<double> said(2 * size_, 0.0);
  ++g_collectives;
  MPI_Allgather(own, 2, MPI_DOUBLE, said.data(), 2, MPI_DOUBLE, MPI_COMM_WORLD);
  counts_.messages += size_ - 1;
  counts_.bytes += sizeof own * (size_ - 1);
  for (int r = 0; r < size_; ++r)
    if (said[2 * r] != static_cast<double>(runs_[r].size()))
      throw RuntimeError("force share: process " + std::to_string(r) + " cut " +
                         std::to_string(static_cast<std::size_t>(said[2 * r])) + " particles where process " +
                         std::to_string(rank_) + " expected " + std::to_string(runs_[r].size()) +
                         ": the processes' copies of the run differ");
  if (measured) {
    double most = 0, sum = 0;
    for (int r = 0; r < size_; ++r) {
      most = std::max(most, said[2 * r + 1]);
      sum += said[2 * r + 1];
    }
    most_ += most;
    mean_ += sum / size_;
    counts_.imbalance = mean_ > 0 ? most_ / mean_ - 1.0 : 0.0;
    ++counts_.exchanges;
  }
  std::vector<int> bytes(size_), displ(size_, 0);
  for (int r = 0; r < size_; ++r) bytes[r] = static_cast<int>(runs_[r].size() * per);
  for (int r = 1; r < size_; ++r) displ[r] = displ[r - 1] + bytes[r - 1];
  std::vector<unsigned char> all(static_cast<std::size_t>(displ[size_ - 1]) + bytes[size_ - 1]);
  ++g_collectives;
  MPI_Allgatherv(mine.data(), bytes[rank_], MPI_BYTE, all.data(), bytes.data(), displ.data(), MPI_BYTE,
                 MPI_COMM_WORLD);
  if (!mine.empty()) {
    counts_.messages += size_ - 1;
    counts_.bytes += mine.size() * (size_ - 1);
  }
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    const unsigned char* o = all.data() + displ[r];
    for (std::size_t i : runs_[r])
      for (std::size_t f = 0; f < written.size(); ++f, o += 8) std::memcpy(written[f].data + 8 * i, o, 8);
    counts_.halo_particles += runs_[r].size();
  }
}

void ForceShare::min_signal(Particles& p, const std::vector<std::size_t>* which) {
  const std::size_t n = which ? which->size() : p.size();
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) v[k] = p.dt_signal[which ? (*which)[k] : k];
  ++g_collectives;
  MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(n), MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  for (std::size_t k = 0; k < n; ++k) p.dt_signal[which ? (*which)[k] : k] = v[k];
  if (n > 0 && size_ > 1) {  // an all-reduce counted as its vector sent once
    counts_.bytes += n * sizeof(double);
    ++counts_.messages;
  }
}

void ForceShare::sum_all(std::uint64_t* v, int count) {
  ++g_collectives;
  MPI_Allreduce(MPI_IN_PLACE, v, count, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
}

#else

void ForceShare::exchange(const std::vector<SharedField>&, const Hydro*) {}
void ForceShare::min_signal(Particles&, const std::vector<std::size_t>*) {}
void ForceShare::sum_all(std::uint64_t*, int) {}

#endif

}  // namespace sphdisc
