// What two threads cost each other on this machine (docs/performance.md,
// "1 to 2 threads"): the one-way time of a cache line handed between two
// threads (a flag bounced 2e6 times), and the time of one parallel-for
// region over n doubles (default 1000) on 1 and 2 threads, best of 5 runs
// of 40,000 regions. Run it as the benchmarks are run (same OMP_* and
// GOMP_SPINCOUNT settings): `build/bench/omp_costs [n]`.
#include <omp.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {
alignas(64) std::atomic<long> flag{0};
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
  return static_cast<int>(a[n / 2]) & 1;
}
