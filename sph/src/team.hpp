#pragma once
// Whether a loop over n items opens an OpenMP parallel region. A region costs
// a futex system call at its join barrier even for a team of one (libgomp
// wakes the barrier's waiters unconditionally): about 1.5 us here, more than
// a loop over a few particles costs. A loop the calling thread's team would
// run on one thread (omp_get_max_threads() == 1: OMP_NUM_THREADS=1, or a
// small block substep) or shorter than `from` runs inline instead; the
// iterations and their order are those of one thread either way.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sphdisc {

inline bool team_runs(std::size_t n, std::size_t from = 2) { return n >= from && omp_get_max_threads() > 1; }

namespace team_detail {
// One thread's share of an owned loop: its chunks [front, back), claimed from
// the front by the owner and from the back by a thread that ran out of its
// own, packed in one word so that one compare-and-swap claims a chunk.
struct alignas(64) Share {
  std::atomic<std::uint64_t> ends{0};
};
inline std::uint64_t pack(std::uint32_t front, std::uint32_t back) {
  return static_cast<std::uint64_t>(front) << 32 | back;
}
// The next chunk of `s` from its front (owner) or back (thief); false when none is left.
inline bool claim(Share& s, bool owner, std::uint32_t& chunk) {
  std::uint64_t e = s.ends.load(std::memory_order_relaxed);
  for (;;) {
    const std::uint32_t front = static_cast<std::uint32_t>(e >> 32), back = static_cast<std::uint32_t>(e);
    if (front >= back) return false;
    const std::uint64_t next = owner ? pack(front + 1, back) : pack(front, back - 1);
    if (s.ends.compare_exchange_weak(e, next, std::memory_order_relaxed)) {
      chunk = owner ? front : back - 1;
      return true;
    }
  }
}
// The list a block substep's loops run over, and the particle count that
// fixes the owners (OwnedByIndex); per calling thread.
struct OwnedList {
  const std::vector<std::size_t>* list = nullptr;
  std::size_t particles = 0;
};
inline thread_local OwnedList owned_list;
}  // namespace team_detail

// While alive, a team_for over `list` (ascending particle indices, f(k) on
// list[k]) gives thread t the entries of the particles it owns: indices in
// [N t / T, N (t + 1) / T) of the N particles, the part that a static loop
// over all particles (parallel_filter) gives it. A block substep's loops over
// its particles due, touched or not, then leave each particle's fields in one
// core's cache from one substep to the next, where an equal split of each
// list would move the boundary with the list (a cache line handed between
// the cores costs ~230 ns here, docs/performance.md). A thread done with its
// part takes chunks from the other's, as in any owned loop.
class OwnedByIndex {
 public:
  OwnedByIndex(const std::vector<std::size_t>& list, std::size_t particles) : saved_(team_detail::owned_list) {
    team_detail::owned_list = {&list, particles};
  }
  ~OwnedByIndex() { team_detail::owned_list = saved_; }
  OwnedByIndex(const OwnedByIndex&) = delete;
  OwnedByIndex& operator=(const OwnedByIndex&) = delete;

 private:
  team_detail::OwnedList saved_;
};

// The first index that thread t of T owns among N particles (OwnedByIndex).
inline std::size_t owned_from(std::size_t t, std::size_t threads, std::size_t particles) {
  return particles * t / threads;
}

// f(k) for k in [0, n): inline where team_runs says so, else one parallel
// loop, split statically (chunk == 0) or into owned shares (chunk > 0, for
// passes whose per-item cost varies, as a particle's neighbour count does).
// An owned loop gives thread t the t-th of T equal contiguous parts (about the part
// a static split gives it: the drift's, the kicks'), so that a particle's
// fields and lists stay in the cache of the core that wrote them pass after
// pass; a thread done with its part takes chunks of `chunk` items from the
// far end of another's (the balance of a dynamic schedule where costs differ
// or a core is taken by another process). A dynamic schedule hands chunks out
// in turn, and each pass then reads about half of what the previous one wrote
// from the other core's cache, a cache line at a time.
// No result may depend on which thread runs k.
template <class F>
void team_for(std::size_t n, F&& f, std::size_t chunk = 0, std::size_t from = 2) {
  if (!team_runs(n, from)) {
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else if (chunk == 0 && !(team_detail::owned_list.list && team_detail::owned_list.list->size() == n)) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else {
    const std::size_t threads = static_cast<std::size_t>(omp_get_max_threads());
    std::vector<team_detail::Share> shares(threads);
    std::vector<std::size_t> begin(threads + 1);
    // Chunk c of share t covers [begin[t] + c chunk, min(begin[t + 1], ...)).
    const team_detail::OwnedList& o = team_detail::owned_list;
    if (o.list && o.list->size() == n) {  // OwnedByIndex: the owners' parts of the list
      if (chunk == 0) chunk = 64;
      for (std::size_t t = 0; t <= threads; ++t)
        begin[t] = t == threads ? n
                                : static_cast<std::size_t>(std::lower_bound(o.list->begin(), o.list->end(),
                                                                            owned_from(t, threads, o.particles)) -
                                                           o.list->begin());
    } else {
      for (std::size_t t = 0; t <= threads; ++t) begin[t] = n * t / threads;
    }
    for (std::size_t t = 0; t < threads; ++t)
      shares[t].ends.store(team_detail::pack(0, static_cast<std::uint32_t>((begin[t + 1] - begin[t] + chunk - 1) / chunk)),
                           std::memory_order_relaxed);
#pragma omp parallel num_threads(static_cast<int>(threads))
    {
      const std::size_t me = static_cast<std::size_t>(omp_get_thread_num());
      // A smaller team than asked for (nested, or the runtime's limits): the
      // shares of the missing threads are taken as others'.
      for (std::size_t o = 0; o < threads; ++o) {
        const std::size_t t = (me + o) % threads;
        const bool owner = o == 0 && me < threads;
        std::uint32_t c;
        while (team_detail::claim(shares[t], owner, c)) {
          const std::size_t b = begin[t] + c * chunk, e = std::min(begin[t + 1], b + chunk);
          for (std::size_t k = b; k < e; ++k) f(k);
        }
      }
    }
  }
}

}  // namespace sphdisc
