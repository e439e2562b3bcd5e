// What two threads cost each other on this machine (docs/performance.md,
// "1 to 2 threads"): the one-way time of a cache line handed between two
// threads (a flag bounced 2e6 times), and the time of one parallel-for
// region over n doubles (default 1000) on 1 and 2 threads, best of 5 runs
// of 40,000 regions. Run it as the benchmarks are run (same OMP_* and
// GOMP_SPINCOUNT settings): `build/bench/omp_costs [n]`. The same loop handed
// to a team held across the loops (team.hpp's hold_team and team_for, as the
// block substeps of small runs use it), back to back and with 50 us of serial
// work between loops (where a region's second thread has gone to sleep under
// GOMP_SPINCOUNT=10000).
// Then what a busy second core costs the first: each thread's rate, in its
// own CPU clock (time its core was taken by another process is not counted),
// of a compute-bound loop (dependent multiply-adds on registers) and of a
// memory-bound one (a 64 MiB array per thread written and read back, as the
// density pass writes its pair buffer and the force pass reads it), first on
// one thread alone, then on two at once. Two at once below one alone is the
// host's (a shared clock or memory bus), not the program's: no code can split
// work across the two cores faster than that.
#include <omp.h>

#include <time.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "team.hpp"

namespace {
alignas(64) std::atomic<long> flag{0};

double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Giga multiply-adds per CPU second: eight independent chains, no memory.
double compute_rate() {
  double v[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  const long reps = 100000000;
  const double t0 = thread_cpu();
  for (long r = 0; r < reps; ++r)
    for (double& x : v) x = x * 0.9999999 + 1e-7;
  const double dt = thread_cpu() - t0;
  volatile double sink = v[0] + v[7];
  (void)sink;
  return 8e-9 * static_cast<double>(reps) / dt;
}

// GB per CPU second through memory: write then read a 64 MiB array, 4 times.
double memory_rate(std::vector<double>& a) {
  const std::size_t n = a.size();
  double s = 0;
  const double t0 = thread_cpu();
  for (int r = 0; r < 4; ++r) {
    for (std::size_t i = 0; i < n; ++i) a[i] = static_cast<double>(i + r);
    for (std::size_t i = 0; i < n; ++i) s += a[i];
  }
  const double dt = thread_cpu() - t0;
  volatile double sink = s;
  (void)sink;
  return 8.0 * 8.0 * static_cast<double>(n) / dt * 1e-9;
}

// Each thread's rate of `f` (one thread, or two at once).
template <class F>
void alone_and_together(const char* what, const char* unit, F f) {
  double alone = 0, both[2] = {0, 0};
#pragma omp parallel num_threads(1)
  alone = f();
#pragma omp parallel num_threads(2)
  both[omp_get_thread_num()] = f();
  std::printf("%s per thread: %.2f %s alone, %.2f and %.2f two at once (%.2f of alone)\n", what, alone, unit, both[0],
              both[1], 0.5 * (both[0] + both[1]) / alone);
}
}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1000;
  if (n < 1) {
    std::fprintf(stderr, "omp_costs: n must be a positive integer (got %s)\n", argv[1]);
    return 1;
  }
  const long bounces = 2000000;
  double t0 = omp_get_wtime();
#pragma omp parallel num_threads(2)
  if (omp_get_num_threads() == 2) {
    const long me = omp_get_thread_num();
    for (long i = me; i < bounces; i += 2) {
      while (flag.load(std::memory_order_acquire) != i) {
      }
      flag.store(i + 1, std::memory_order_release);
    }
  }
  std::printf("cache line handed between 2 threads: %.0f ns one way\n", 1e9 * (omp_get_wtime() - t0) / bounces);
  std::vector<double> a(static_cast<std::size_t>(n)), b(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) a[i] = b[i] = i;
  for (int t = 1; t <= 2; ++t) {
    double best = 1e30;
    for (int trial = 0; trial < 5; ++trial) {
      const int reps = 40000;
      t0 = omp_get_wtime();
      for (int r = 0; r < reps; ++r) {
#pragma omp parallel for schedule(static) num_threads(t)
        for (int i = 0; i < n; ++i) a[i] = a[i] * 1.000001 + b[i];
      }
      const double dt = (omp_get_wtime() - t0) / reps;
      if (dt < best) best = dt;
    }
    std::printf("parallel-for region over %d doubles, %d thread%s: %.2f us\n", n, t, t > 1 ? "s" : "", 1e6 * best);
  }
  // The loops on a held team, and the share of them that the second thread
  // joined in time (a loop its thread missed runs on the caller alone).
  for (const double gap_us : {0.0, 50.0}) {
    double best = 1e30;
    for (int trial = 0; trial < 5; ++trial) {
      const int reps = 20000;
      double spent = 0;
      sphdisc::hold_team([&] {
        for (int r = 0; r < reps; ++r) {
          const double g0 = omp_get_wtime();
          while (omp_get_wtime() - g0 < 1e-6 * gap_us) {
          }
          const double l0 = omp_get_wtime();
          sphdisc::team_for(static_cast<std::size_t>(n), [&](std::size_t i) { a[i] = a[i] * 1.000001 + b[i]; });
          spent += omp_get_wtime() - l0;
        }
      });
      if (spent / reps < best) best = spent / reps;
    }
    std::printf("loop over %d doubles on a held team of %d, %.0f us serial between loops: %.2f us\n", n,
                omp_get_max_threads(), gap_us, 1e6 * best);
  }
  alone_and_together("multiply-adds", "G/CPU s", compute_rate);
  alone_and_together("memory, 64 MiB written and read", "GB/CPU s", [] {
    std::vector<double> big(std::size_t{8} << 20, 0.0);  // touched by its own thread
    return memory_rate(big);
  });
  return static_cast<int>(a[n / 2]) & 1;
}
