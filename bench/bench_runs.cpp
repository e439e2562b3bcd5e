// Whole-run timings of scenes: Simulation stepped from t = 0, counting the
// particle-updates (the particles of every step: all of them with global
// time-steps) and the wall time of the stepping alone (no output).
//   BM_DefaultSceneOneOrbit   data/scenes/default.toml to t = 2 pi, global (0) and block (1) steps
//   BM_Scene                  any scene: SPHDISC_BENCH_SCENE=path,
//                             SPHDISC_BENCH_END=t, SPHDISC_BENCH_SET="k=v;k=v"
//                             (skipped when SPHDISC_BENCH_SCENE is unset)
// Each runs once (a run is its own repetition); scripts/bench.sh calls it.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

#ifndef SPHDISC_SOURCE_DIR
#define SPHDISC_SOURCE_DIR "."
#endif

using namespace sphdisc;

namespace {

void run(benchmark::State& st, const std::string& path, double end, const std::vector<std::string>& set) {
  std::vector<std::string> ov = set;
  ov.push_back("time.checkpoint_wall_s=0");
  if (end > 0) ov.push_back("time.end=" + std::to_string(end));
  const Scene s = load_scene(path, ov);
  for (auto _ : st) {
    Simulation sim(s);
    const std::uint64_t u0 = sim.particle_updates();  // the constructor's first forces
    std::size_t n_max = 0;
    while (sim.time() < s.end_time) {
      sim.step(s.end_time);
      n_max = std::max(n_max, sim.particles().size());
    }
    const double updates = static_cast<double>(sim.particle_updates() - u0);
    st.counters["steps"] = static_cast<double>(sim.steps());
    st.counters["N_end"] = static_cast<double>(sim.particles().size());
    st.counters["N_max"] = static_cast<double>(n_max);
    // Simulation counts the particles whose density and force were evaluated:
    // all of them per global step, those due in each block substep.
    st.counters["updates"] = updates;
    st.counters["updates_per_s"] = benchmark::Counter(updates, benchmark::Counter::kIsRate);
    st.counters["ns_per_update"] = benchmark::Counter(updates * 1e-9,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    st.counters["block"] = s.block_steps ? 1 : 0;
    st.counters["sim_time"] = s.end_time;
    st.counters["threads"] = omp_get_max_threads();
  }
}

// Arg 0: global steps, 1: block steps (whatever the scene file says); second
// arg: 0 the paper's fixed h, N > 0 adaptive h with N target neighbours.
void BM_DefaultSceneOneOrbit(benchmark::State& st) {
  std::vector<std::string> set = {st.range(0) ? "time.stepping=\"block\"" : "time.stepping=\"global\""};
  if (st.range(1) > 0) {
    set.push_back("sph.smoothing=\"adaptive\"");
    set.push_back("sph.target_neighbours=" + std::to_string(st.range(1)));
  }
  run(st, std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/default.toml", 2.0 * M_PI, set);
  st.SetLabel(std::string(st.range(0) ? "block" : "global") +
              (st.range(1) > 0 ? ", adaptive h " + std::to_string(st.range(1)) : ", fixed h"));
}

void BM_Scene(benchmark::State& st) {
  const char* path = std::getenv("SPHDISC_BENCH_SCENE");
  if (!path || !*path) {
    st.SkipWithError("SPHDISC_BENCH_SCENE unset (not an error: nothing to run)");
    for (auto _ : st) {
    }
    return;
  }
  const char* end = std::getenv("SPHDISC_BENCH_END");
  std::vector<std::string> set;
  if (const char* s = std::getenv("SPHDISC_BENCH_SET")) {
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ';'))
      if (!item.empty()) set.push_back(item);
  }
  run(st, path, end ? std::atof(end) : -1.0, set);
  st.SetLabel(path);
}

}  // namespace

BENCHMARK(BM_DefaultSceneOneOrbit)->Args({0, 0})->Args({1, 0})->Args({1, 12})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_Scene)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_MAIN();
