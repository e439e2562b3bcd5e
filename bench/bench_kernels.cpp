// SPH throughput on a representative disc (bench/disc_fixture.hpp): density,
// density + force, one whole leapfrog step, for N from 1e4 to 1e6 at a fixed
// mean neighbour count (flat cost per particle-update = O(N)); the physical
// viscosity off / on with alpha_ss = 0 / on with alpha_ss = 1 (
// the off switch costs nothing); the two kernels; the neighbour grid.
//   OMP_NUM_THREADS=1 build-perf/bench/bench_kernels --benchmark_counters_tabular=true
// scripts/bench.sh runs it with 1 and 2 threads. A "particle-update" is one
// particle's density and force evaluated once (one step of one particle with
// global time-steps).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <map>
#include <memory>

#include "disc_fixture.hpp"
#include "sphdisc/hydro.hpp"
#include "sphdisc/kernel.hpp"
#include "sphdisc/simulation.hpp"

using namespace sphdisc;
using namespace sphdisc::bench;

namespace {

struct Fixture {
  Scene scene;
  Particles p;
  NeighbourGrid grid;
  double mean_neighbours = 0;
};

// Built once per (N, variant) and kept: the 1e6 disc takes a while to lay down.
const Fixture& fixture(std::size_t n) {
  static std::map<std::size_t, std::unique_ptr<Fixture>> cache;
  auto& f = cache[n];
  if (!f) {
    f = std::make_unique<Fixture>();
    f->scene = disc_scene(disc_h(n));
    f->p = disc_particles(n, f->scene);
    f->grid.build(f->p, 2.0 * f->scene.h, Domain{});
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < n; i += 97)
      f->grid.for_each_neighbour(f->p, f->p.x[i], f->p.y[i], f->p.z[i], i,
                                 [&](std::size_t, double, double, double, double) { ++pairs; });
    f->mean_neighbours = static_cast<double>(pairs) / static_cast<double>((n + 96) / 97);
  }
  return *f;
}

void common_counters(benchmark::State& st, std::size_t n, double nb) {
  st.counters["N"] = static_cast<double>(n);
  st.counters["neighbours"] = nb;
  st.counters["threads"] = omp_get_max_threads();
  // Rate per wall second (UseRealTime), and its inverse per particle-update.
  st.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["ns_per_update"] = benchmark::Counter(
      static_cast<double>(n) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // The same per neighbour pair visited (neighbour counts differ a little with N
  // where the disc is only a few h thick).
  st.counters["ns_per_pair"] = benchmark::Counter(
      static_cast<double>(n) * nb * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Density(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  Particles p = f.p;
  Hydro hydro(HydroConfig::from_scene(f.scene));
  for (auto _ : st) {
    hydro.compute_density(p, f.grid);
    benchmark::DoNotOptimize(p.density.data());
  }
  common_counters(st, n, f.mean_neighbours);
}

// Density + force (artificial viscosity, the default scene's terms): the
// particle-update of the paper's runs.
void BM_DensityForce(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  Particles p = f.p;
  Scene s = f.scene;
  s.kernel = st.range(1) == 0 ? KernelKind::kM4CubicSpline : KernelKind::kWendlandC2;
  Hydro hydro(HydroConfig::from_scene(s));
  for (auto _ : st) {
    hydro.compute(p, f.grid);
    benchmark::DoNotOptimize(p.ax.data());
  }
  common_counters(st, n, f.mean_neighbours);
  st.SetLabel(kernel_name(s.kernel));
}

// Density + force with variable h ([sph] smoothing =
// "adaptive", 57.9 target neighbours: the fixture's h = 1.2 (V/N)^(1/3) is
// about the converged h inside the disc). Arg 1 = 0: h as the previous call
// left it (converged: one density sum per particle); 1: every h moved by +2%
// before each call (untimed), as a step moves them, so the Newton iteration
// works as in a run.
void BM_DensityForceAdaptive(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  Particles p = f.p;
  Scene s = f.scene;
  s.adaptive_h = true;
  s.target_neighbours = 57.9;
  s.h_max_h = 8.0;
  Hydro hydro(HydroConfig::from_scene(s));
  hydro.compute(p, f.grid);  // converge h once
  const bool perturb = st.range(1) != 0;
  for (auto _ : st) {
    if (perturb) {
      st.PauseTiming();
      for (double& h : p.smoothing_length) h *= 1.02;
      st.ResumeTiming();
    }
    hydro.compute(p, f.grid);
    benchmark::DoNotOptimize(p.ax.data());
  }
  // Neighbours inside 2 h_i, sampled as the fixed-h count is.
  std::size_t pairs = 0, sampled = 0;
  for (std::size_t i = 0; i < n; i += 97, ++sampled) {
    const double r2 = 4.0 * p.smoothing_length[i] * p.smoothing_length[i];
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      if (dx * dx + dy * dy + dz * dz < r2) ++pairs;
    }
    if (sampled >= 200) break;
  }
  common_counters(st, n, static_cast<double>(pairs) / static_cast<double>(sampled + 1));
  st.SetLabel(perturb ? "adaptive h, h moved 2% per call" : "adaptive h, converged h");
}

// Part 8: physical viscosity [viscosity] enabled = false (0), enabled with
// alpha_ss = 0 (1), enabled with alpha_ss = 1 (2); and (3) [physics]
// artificial_viscosity = false with the physical viscosity off.
void BM_Viscosity(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  Particles p = f.p;
  Scene s = f.scene;
  const int mode = static_cast<int>(st.range(1));
  s.physical_viscosity = mode == 1 || mode == 2;
  s.alpha_ss = mode == 2 ? 1.0 : 0.0;
  s.artificial_viscosity = mode != 3;
  Hydro hydro(HydroConfig::from_scene(s));
  for (auto _ : st) {
    hydro.compute(p, f.grid);
    benchmark::DoNotOptimize(p.ax.data());
  }
  common_counters(st, n, f.mean_neighbours);
  st.SetLabel(mode == 0 ? "viscosity off" : mode == 1 ? "on, alpha_ss=0" : mode == 2 ? "on, alpha_ss=1"
                                                                         : "no artificial viscosity either");
}

// One whole step of Simulation (two half kicks, drift, boundaries, grid,
// hydro, frame forces, time-step), global time-steps.
void BM_Step(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  Simulation sim(f.scene, f.p);
  std::size_t updates = 0;
  for (auto _ : st) {
    updates += sim.particles().size();
    sim.step(1e9);
  }
  st.counters["N"] = static_cast<double>(n);
  st.counters["threads"] = omp_get_max_threads();
  st.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  st.counters["ns_per_update"] = benchmark::Counter(static_cast<double>(updates) * 1e-9,
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  st.counters["neighbours"] = f.mean_neighbours;
  st.counters["ns_per_pair"] = benchmark::Counter(static_cast<double>(updates) * f.mean_neighbours * 1e-9,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_GridBuild(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  const Fixture& f = fixture(n);
  NeighbourGrid g;
  for (auto _ : st) {
    g.build(f.p, 2.0 * f.scene.h, Domain{});
    benchmark::DoNotOptimize(g.cell_order().data());
  }
  common_counters(st, n, f.mean_neighbours);
}

template <class K>
void BM_KernelEval(benchmark::State& st) {
  const Kernel<K> W(0.01, 3);
  double acc = 0, r = 0;
  for (auto _ : st) {
    for (int k = 0; k < 1024; ++k) {
      r = (k & 1023) * (0.02 / 1024);
      acc += W.W(r) + W.dW_dr(r);
    }
    benchmark::DoNotOptimize(acc);
  }
  st.counters["evals_per_s"] = benchmark::Counter(1024.0, benchmark::Counter::kIsIterationInvariantRate);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (long n : {10000L, 30000L, 100000L, 300000L, 1000000L}) b->Args({n, 0});
}

}  // namespace

BENCHMARK(BM_Density)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DensityForce)->Apply(sizes)->Args({100000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DensityForceAdaptive)->Args({10000, 1})->Args({100000, 0})->Args({100000, 1})->Args({1000000, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Viscosity)->Args({100000, 0})->Args({100000, 1})->Args({100000, 2})->Args({100000, 3})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Step)->Apply(sizes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GridBuild)->Args({100000, 0})->Args({1000000, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_KernelEval, M4CubicSpline);
BENCHMARK_TEMPLATE(BM_KernelEval, WendlandC2);

int main(int argc, char** argv) {
  benchmark::AddCustomContext("bytes_per_particle", std::to_string(Particles::bytes_per_particle()));
  benchmark::AddCustomContext("omp_max_threads", std::to_string(omp_get_max_threads()));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
