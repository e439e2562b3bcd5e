// Throughput of the observables: line profiles (particles x phases per second)
// and the model Doppler map, on a constructed Keplerian disc at 1e4 K; and the time of the
// maximum-entropy map of the U Gem set as `sphdisc tomogram ... --method mem` makes it.
//   OMP_NUM_THREADS=1 build/bench/bench_observe --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/mem.hpp"
#include "sphdisc/observe/observed_tomogram.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/tomography.hpp"

using namespace sphdisc::observe;

namespace {
// A Keplerian disc (q = 1, 0.05 < r < 0.3) of n emitters, velocities in km/s.
Emitters disc(std::size_t n) {
  Emitters e;
  e.q = 1;
  e.v0_kms = 515.2;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 0.05 + 0.25 * u(rng), a = 2 * M_PI * u(rng), vk = std::sqrt(0.5 / r);
    e.vx.push_back(-vk * std::sin(a) * 515.2);
    e.vy.push_back((-0.5 + vk * std::cos(a)) * 515.2);
    e.vz.push_back(0);
    e.weight.push_back(1.0 / n);
    e.sigma_kms.push_back(9.08);
  }
  return e;
}
const Emitters& million() {
  static const Emitters e = disc(1000000);
  return e;
}
}  // namespace

// Args: number of phases, number of velocity bins (over +-2000 km/s).
void BM_LineProfiles(benchmark::State& st) {
  const auto& e = million();
  const auto phases = orbit_phases(static_cast<int>(st.range(0)));
  const auto axis = VelocityAxis::symmetric(2000, static_cast<int>(st.range(1)));
  for (auto _ : st) benchmark::DoNotOptimize(line_profiles(e, Observer{60, 0}, phases, axis));
  st.counters["particle_phases_per_s"] = benchmark::Counter(
      static_cast<double>(e.size()) * phases.size(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LineProfiles)->Args({3, 256})->Args({3, 1024})->Args({50, 256})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ModelMap(benchmark::State& st) {
  const auto& e = million();
  const MapGrid g{static_cast<int>(st.range(0)), 2000};
  for (auto _ : st) benchmark::DoNotOptimize(model_doppler_map(e, Observer{60, 0}, g));
  st.counters["particles_per_s"] =
      benchmark::Counter(static_cast<double>(e.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ModelMap)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Fbp(benchmark::State& st) {
  const auto axis = VelocityAxis::symmetric(2000, 256);
  TrailedSpectra s(axis, orbit_phases(static_cast<int>(st.range(0))), 0);
  for (std::size_t i = 0; i < s.flux.size(); ++i) s.flux[i] = std::sin(0.01 * i);
  for (auto _ : st) benchmark::DoNotOptimize(filtered_back_projection(s, MapGrid{256, 2000}));
}
BENCHMARK(BM_Fbp)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();
// U Gem's 28 H-alpha spectra (data/observed/ugem99) on the command's default map: 100 x 100
// pixels over +-1200 km/s, spectra rebinned to the 24 km/s pixel, floating default, chi^2/N = 1;
// the settings of docs/observed-data.md. Loading the spectra is outside the timed loop.
void BM_MemUGem(benchmark::State& st) {
  ObservedTomogramOptions o;
  o.observed.rest_wavelength_A = 6562.8;
  o.gamma_kms = 36;
  const MapGrid grid{100, o.observed.v_max_kms};
  const TomogramData d = load_tomogram_data(
      std::string(SPHDISC_SOURCE_DIR) + "/data/observed/ugem99/ugem0all.fas", o, grid.pixel_kms());
  MemResult r;
  for (auto _ : st) r = mem_reconstruct(d.spectra, d.sigma, d.phase_width, grid, o.mem);
  st.counters["chi2_reduced"] = r.chi2_reduced;
  st.counters["bfgs_iterations"] = r.bfgs_iterations;
  st.counters["evaluations"] = r.evaluations;
}
BENCHMARK(BM_MemUGem)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

BENCHMARK_MAIN();
