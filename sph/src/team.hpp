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
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <thread>
#include <type_traits>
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

namespace team_detail {
// One loop handed to a team: f(k) for the items of its shares.
struct Job {
  void (*run)(void* f, std::size_t b, std::size_t e) = nullptr;
  void* f = nullptr;
  Share* shares = nullptr;
  const std::size_t* begin = nullptr;
  std::size_t chunk = 0, threads = 0;
};
// Thread `me`'s part of a job: its own share from the front, then the others'
// from their backs. A thread that never comes leaves its share to the others
// (a smaller team than asked for, nested, or a held team's thread asleep).
inline void work(const Job& j, std::size_t me) {
  for (std::size_t o = 0; o < j.threads; ++o) {
    const std::size_t t = (me + o) % j.threads;
    const bool owner = o == 0 && me < j.threads;
    std::uint32_t c;
    while (claim(j.shares[t], owner, c)) {
      const std::size_t b = j.begin[t] + c * j.chunk, e = std::min(j.begin[t + 1], b + j.chunk);
      j.run(j.f, b, e);
    }
  }
}
inline void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}
}  // namespace team_detail

// A team held across many short loops (hold_team): the calling thread runs
// the control flow and hands each loop to the others, which wait for it
// spinning, for at most kSpin, then asleep. A parallel region per loop costs
// ~3 us here, and the first one after a serial stretch longer than libgomp's
// spin (GOMP_SPINCOUNT) waits ~70 us for the sleeping thread to wake
// (docs/performance.md); a loop handed to a held team costs a few cache lines,
// and the caller starts on its share at once: a thread that is asleep, or
// late, joins when it comes or not at all, its share taken by the others (no
// result may depend on which thread runs an item). The spin is bounded so that
// a thread whose caller went serial for long, or whose core another process
// wants, gives the core up.
class HeldTeam {
 public:
  static constexpr std::chrono::microseconds kSpin{500}, kTaken{300};
  explicit HeldTeam(std::size_t threads) : threads_(threads) {}
  std::size_t size() const { return threads_; }

  // The calling thread's part of `j`, with the others that come.
  void run(const team_detail::Job& j) {
    job_ = &j;
    const std::uint64_t gen = (state_.load(std::memory_order_relaxed) >> kGenShift) + 1;
    state_.store(gen << kGenShift | kOpen, std::memory_order_seq_cst);
    ring();
    // A throw from an item (an allocation) is passed on only once the joined
    // threads are done with the job, whose loop body is on this stack.
    std::exception_ptr failed;
    try {
      team_detail::work(j, 0);
    } catch (...) {
      failed = std::current_exception();
    }
    // Close the job to latecomers, then wait for those that joined.
    const std::uint64_t s = state_.fetch_and(~kOpen, std::memory_order_acq_rel);
    expected_ += (s & kJoinedMask) >> 1;
    for (unsigned spins = 0; done_.load(std::memory_order_acquire) != expected_; ++spins) {
      if (spins < 4096) team_detail::relax();
      else std::this_thread::yield();  // a joined thread's core was taken
    }
    if (failed) std::rethrow_exception(failed);
  }
  // The loop of a thread other than the caller's, until release().
  void serve(std::size_t me) {
    std::uint64_t seen = 0;
    for (;;) {
      std::uint64_t s = state_.load(std::memory_order_acquire);
      auto last = std::chrono::steady_clock::now();
      const auto waited = last;
      for (unsigned spins = 0; (s >> kGenShift) == seen && !stop_.load(std::memory_order_relaxed); ++spins) {
        team_detail::relax();
        if (spins % 64 == 63) {
          // Asleep after kSpin. Where this thread was off its core for
          // longer than kTaken, another process wants the core: then it
          // sleeps until release(), so that the caller does not share a
          // core with a thread spinning for loops it comes too late for.
          const auto at = std::chrono::steady_clock::now();
          if (at - last > kTaken) retired_.store(true, std::memory_order_seq_cst);
          last = at;
          if (at - waited > kSpin || retired_.load(std::memory_order_relaxed)) {
            sleepers_.fetch_add(1, std::memory_order_seq_cst);
            const std::uint32_t b = bell_.load(std::memory_order_seq_cst);
            if ((retired_.load() || (state_.load(std::memory_order_seq_cst) >> kGenShift) == seen) && !stop_.load())
              bell_.wait(b);
            sleepers_.fetch_sub(1, std::memory_order_relaxed);
            last = std::chrono::steady_clock::now();
          }
        }
        s = state_.load(std::memory_order_acquire);
      }
      if ((s >> kGenShift) == seen) return;  // released
      seen = s >> kGenShift;
      // Join while the job is open: the caller then waits for this thread.
      while ((s & kOpen) && (s >> kGenShift) == seen &&
             !state_.compare_exchange_weak(s, s + 2, std::memory_order_acq_rel, std::memory_order_acquire)) {
      }
      if (!(s & kOpen) || (s >> kGenShift) != seen) continue;  // closed before this thread came
      // (A loop for fewer threads than are held, as a team_for under a
      // smaller omp_set_num_threads: its per-thread slots stop at its count.)
      if (me < job_->threads) team_detail::work(*job_, me);
      done_.fetch_add(1, std::memory_order_release);
    }
  }
  void release() {
    stop_.store(true, std::memory_order_seq_cst);
    bell_.fetch_add(1, std::memory_order_seq_cst);
    bell_.notify_all();
  }

 private:
  static constexpr std::uint64_t kOpen = 1, kJoinedMask = 0xfffe;
  static constexpr int kGenShift = 16;
  void ring() {
    bell_.fetch_add(1, std::memory_order_seq_cst);
    if (sleepers_.load(std::memory_order_seq_cst) > 0 && !retired_.load(std::memory_order_relaxed)) bell_.notify_all();
  }
  const std::size_t threads_;
  const team_detail::Job* job_ = nullptr;
  std::uint64_t expected_ = 0;  // the caller's count of joins
  alignas(64) std::atomic<std::uint64_t> state_{0};  // generation, joined threads, open
  alignas(64) std::atomic<std::uint64_t> done_{0};
  alignas(64) std::atomic<std::uint32_t> bell_{0};
  std::atomic<int> sleepers_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> retired_{false};  // a thread found its core taken: no more rings
};

namespace team_detail {
inline thread_local HeldTeam* held = nullptr;  // the calling thread's held team
}

// body() on the calling thread with the team held for its loops (team_for,
// parallel_filter and those written on them): one parallel region for all of
// them. A loop in body() that opens a region of its own runs on one thread.
template <class Body>
void hold_team(Body&& body) {
  const int threads = omp_get_max_threads();
  if (threads < 2 || team_detail::held || omp_in_parallel()) {
    body();
    return;
  }
  HeldTeam team(static_cast<std::size_t>(threads));
  std::exception_ptr failed;
#pragma omp parallel num_threads(threads)
  {
    if (omp_get_thread_num() == 0) {
      team_detail::held = &team;
      try {
        body();
      } catch (...) {
        failed = std::current_exception();
      }
      team_detail::held = nullptr;
      team.release();
    } else {
      team.serve(static_cast<std::size_t>(omp_get_thread_num()));
    }
  }
  if (failed) std::rethrow_exception(failed);
}

// Whether the calling thread's loops go to a held team (hold_team).
inline bool team_held() { return team_detail::held != nullptr; }

// Each thread's partial result of a team_for (counts, minima, maxima), on
// cache lines of its own, so that a thread adding to its part does not take
// the line from the others; the caller combines the parts after the loop.
// For the same result on any number of threads the combination must not
// depend on the order of the parts (sums of integers, minima, maxima).
template <class T>
class PerThread {
 public:
  explicit PerThread(const T& first = T{})
      : parts_(static_cast<std::size_t>(omp_get_max_threads()), Padded{first}) {}
  // The calling thread's part (inside the loop).
  T& mine() { return parts_[static_cast<std::size_t>(omp_get_thread_num())].value; }
  // f(part) for each thread's part (after the loop).
  template <class F>
  void each(F&& f) const {
    for (const Padded& p : parts_) f(p.value);
  }

 private:
  struct alignas(64) Padded {
    T value;
  };
  std::vector<Padded> parts_;
};

// f(k) for k in [0, n): inline where team_runs says so, else one parallel
// loop (or a loop handed to the held team), split statically (chunk == 0) or
// into owned shares (chunk > 0, for
// passes whose per-item cost varies, as a particle's neighbour count does).
// An owned loop gives thread t the t-th of T equal contiguous parts (about the part
// a static split gives it: the drift's, the kicks'), so that a particle's
// fields and lists stay in the cache of the core that wrote them pass after
// pass; a thread done with its part takes chunks of `chunk` items from the
// far end of another's (the balance of a dynamic schedule where costs differ
// or a core is taken by another process). A dynamic schedule hands chunks out
// in turn, and each pass then reads about half of what the previous one wrote
// from the other core's cache, a cache line at a time. On a held team a
// static split is one chunk per thread.
// No result may depend on which thread runs k.
template <class F>
void team_for(std::size_t n, F&& f, std::size_t chunk = 0, std::size_t from = 2) {
  HeldTeam* const held = team_detail::held;
  if (!team_runs(n, from)) {
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else if (!held && chunk == 0 && !(team_detail::owned_list.list && team_detail::owned_list.list->size() == n)) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else {
    const std::size_t threads =
        held ? std::min(static_cast<std::size_t>(omp_get_max_threads()), held->size())
             : static_cast<std::size_t>(omp_get_max_threads());
    // A held team's threads past `threads` take the others' shares.
    team_detail::Share shares_here[4];
    std::vector<team_detail::Share> shares_far(threads > 4 ? threads : 0);
    team_detail::Share* const shares = threads > 4 ? shares_far.data() : shares_here;
    std::size_t begin_here[5];
    std::vector<std::size_t> begin_far(threads > 4 ? threads + 1 : 0);
    std::size_t* const begin = threads > 4 ? begin_far.data() : begin_here;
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
      if (chunk == 0) chunk = (n + threads - 1) / threads;
    }
    for (std::size_t t = 0; t < threads; ++t)
      shares[t].ends.store(team_detail::pack(0, static_cast<std::uint32_t>((begin[t + 1] - begin[t] + chunk - 1) / chunk)),
                           std::memory_order_relaxed);
    using Fn = std::remove_reference_t<F>;
    team_detail::Job job;
    job.run = [](void* g, std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) (*static_cast<Fn*>(g))(k);
    };
    job.f = const_cast<void*>(static_cast<const void*>(&f));
    job.shares = shares;
    job.begin = begin;
    job.chunk = chunk;
    job.threads = threads;
    if (held) {
      held->run(job);
    } else {
#pragma omp parallel num_threads(static_cast<int>(threads))
      team_detail::work(job, static_cast<std::size_t>(omp_get_thread_num()));
    }
  }
}

}  // namespace sphdisc
