// Where a run's time goes between OpenMP parallel regions and the code
// between them (docs/performance.md, "1 to 2 threads"). Preloaded into any
// program built with GCC's OpenMP (every region enters libgomp's
// GOMP_parallel):
//   LD_PRELOAD=build/bench/libomp_regions.so OMP_NUM_THREADS=1|2 PROGRAM ...
// At exit it writes to stderr (or appends to $OMP_REGIONS_OUT):
// - the number of regions, and the calling thread's CPU time outside any
//   region (serial), inside the regions' work, and inside GOMP_parallel
//   besides the work (fork, join, the waits at the join barrier);
// - each thread's CPU time in the regions' work;
// - a load-free estimate of the wall time: the serial CPU time plus, for each
//   region, the CPU time of its slowest thread (a thread's CPU clock does not
//   run while another process has its core);
// - from a 1-thread run, Amdahl's bound for 2 threads: the serial time plus
//   the regions' work, against the serial time plus, per region, the lesser
//   of its work and half its work plus a cost c for the region itself, for
//   c = 0, 1, 2, 5 and 10 us (c = 0: Amdahl's law with the serial fraction);
// - the regions by how long their work took, and per outlined function
//   (offsets into the program: `addr2line -f -C -e PROGRAM OFFSET` names them)
//   the calling thread's work, all threads' work and the slowest thread's
//   (against one thread's work there: what the team added, and its imbalance).
// Each region costs four reads of a thread's CPU clock (system calls, about
// 1.5 us each here): the figures are for fractions and comparisons between
// runs under it, not absolute times. Nested regions are counted in their outer one.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef void (*outlined)(void*);
extern int omp_get_thread_num(void);

enum { kThreads = 64, kSites = 256, kBins = 7 };
static void (*real_parallel)(outlined, void*, unsigned, unsigned);
static double work[kThreads], region_work[kThreads];
static double serial0, in_calls, in_work, slowest, amdahl[5];
static const double kCost[5] = {0, 1e-6, 2e-6, 5e-6, 10e-6};
static const double kBinTop[kBins - 1] = {1e-6, 2e-6, 5e-6, 20e-6, 100e-6, 1e-3};
static long regions, bin_count[kBins];
static double bin_work[kBins];
static void* site[kSites];
static long site_count[kSites];
static double site_work[kSites], site_all[kSites], site_slowest[kSites];
static int inside;

static double cpu(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

struct call {
  outlined fn;
  void* data;
};

static void timed(void* a) {
  const struct call* c = a;
  const double t0 = cpu();
  c->fn(c->data);
  const double w = cpu() - t0;
  const int t = omp_get_thread_num() & (kThreads - 1);
  work[t] += w;
  region_work[t] = w;
}

void GOMP_parallel(outlined fn, void* data, unsigned threads, unsigned flags) {
  if (!real_parallel) *(void**)&real_parallel = dlsym(RTLD_NEXT, "GOMP_parallel");
  if (inside) {
    real_parallel(fn, data, threads, flags);
    return;
  }
  inside = 1;
  struct call c = {fn, data};
  for (int t = 0; t < kThreads; ++t) region_work[t] = 0;
  const double t0 = cpu();
  real_parallel(timed, &c, threads, flags);
  in_calls += cpu() - t0;
  double most = 0, all = 0;
  for (int t = 0; t < kThreads; ++t) {
    all += region_work[t];
    if (region_work[t] > most) most = region_work[t];
  }
  slowest += most;
  const double w = region_work[0];
  in_work += w;
  for (int k = 0; k < 5; ++k) amdahl[k] += w < 0.5 * w + kCost[k] ? w : 0.5 * w + kCost[k];
  int b = 0;
  while (b < kBins - 1 && w >= kBinTop[b]) ++b;
  ++bin_count[b];
  bin_work[b] += w;
  unsigned h = (unsigned)(((unsigned long)fn >> 4) % kSites);
  while (site[h] && site[h] != (void*)fn) h = (h + 1) % kSites;
  site[h] = (void*)fn;
  ++site_count[h];
  site_work[h] += w;
  site_all[h] += all;
  site_slowest[h] += most;
  ++regions;
  inside = 0;
}

__attribute__((constructor)) static void begin(void) { serial0 = cpu(); }

__attribute__((destructor)) static void end(void) {
  const double total = cpu() - serial0, serial = total - in_calls;
  const char* path = getenv("OMP_REGIONS_OUT");
  FILE* f = path ? fopen(path, "a") : stderr;
  if (!f) return;
  fprintf(f, "omp_regions: %ld regions; calling thread CPU %.3f s: serial %.3f, regions' work %.3f, "
             "fork/join/waits %.3f\n", regions, total, serial, in_work, in_calls - in_work);
  fprintf(f, "omp_regions: work CPU per thread:");
  for (int t = 0; t < kThreads; ++t)
    if (work[t] > 0) fprintf(f, " %.3f", work[t]);
  fprintf(f, " s\nomp_regions: load-free wall estimate (serial + slowest thread per region) %.3f s\n",
          serial + slowest);
  fprintf(f, "omp_regions: 2-thread bound from a 1-thread run, c = 0/1/2/5/10 us per region:");
  for (int k = 0; k < 5; ++k) fprintf(f, " %.3f", (serial + in_work) / (serial + amdahl[k]));
  fprintf(f, "\nomp_regions: regions by work (<1us <2 <5 <20 <100 <1ms more):");
  for (int b = 0; b < kBins; ++b) fprintf(f, " %ld", bin_count[b]);
  fprintf(f, " (CPU s:");
  for (int b = 0; b < kBins; ++b) fprintf(f, " %.3f", bin_work[b]);
  fprintf(f, ")\n");
  for (int h = 0; h < kSites; ++h)
    if (site[h]) {
      Dl_info d;
      if (!dladdr(site[h], &d)) continue;
      fprintf(f, "omp_regions: site %s 0x%lx: %ld regions, %.3f s (all threads %.3f, slowest %.3f)\n",
              d.dli_fname, (unsigned long)((char*)site[h] - (char*)d.dli_fbase), site_count[h], site_work[h],
              site_all[h], site_slowest[h]);
    }
  if (path) fclose(f);
}
