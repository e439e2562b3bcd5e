// Whole-run timings of scenes: Simulation stepped from t = 0, counting the
// particle-updates (the particles of every step: all of them with global
// time-steps) and the wall time of the stepping alone (no output).
//   BM_DefaultSceneOneOrbit   data/scenes/default.toml to t = 2 pi, global (0) and block (1) steps
//   BM_Scene                  any scene: SPHDISC_BENCH_SCENE=path,
//                             SPHDISC_BENCH_END=t, SPHDISC_BENCH_SET="k=v;k=v"
//                             (skipped when SPHDISC_BENCH_SCENE is unset)
//   BM_Disc                   the Keplerian disc of bench/disc_fixture.hpp (N particles, binary
//                             frame, no injection) to t = 0.1, global (0) or block (1) steps:
//                             a deep step hierarchy (orbital periods 0.05 to 1.5) at any N
//   BM_Box                    bench/box.toml (the uniform periodic box, 58 neighbours) with n^3
//                             particles to t = 0.45: fixed h (0) or adaptive h (1)
// SPHDISC_BENCH_LIST_SKIN=x sets [sph] list_skin (global steps) in each.
// Each runs once (a run is its own repetition); scripts/bench.sh calls it.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "disc_fixture.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/simulation.hpp"

#ifndef SPHDISC_SOURCE_DIR
#define SPHDISC_SOURCE_DIR "."
#endif

using namespace sphdisc;

namespace {

// Process CPU seconds: on a shared machine the CPU time, not the wall time,
// is what a run cost (one thread: the thread's time).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A 48-bit digest of the final positions, velocities, energies and densities
// (exact in a double counter): two builds or thread counts whose runs end
// bitwise alike print the same value.
double state_hash(const Particles& p) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::vector<double>& v) {
    for (double x : v) {
      std::uint64_t b;
      std::memcpy(&b, &x, sizeof b);
      h = (h ^ b) * 1099511628211ull;
    }
  };
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.internal_energy, &p.density}) mix(*v);
  return static_cast<double>(h >> 16);
}

// `initial`: the particles to start from (empty: the scene's own setup).
// SPHDISC_BENCH_LIST_SKIN=x: [sph] list_skin = x (units of h) where it applies.
void run_scene(benchmark::State& st, const Scene& scene, const Particles* initial = nullptr) {
  Scene s = scene;
  if (const char* skin = std::getenv("SPHDISC_BENCH_LIST_SKIN"); skin && !s.block_steps)
    s.list_skin = std::strtod(skin, nullptr);
  for (auto _ : st) {
    Simulation sim = initial ? Simulation(s, *initial) : Simulation(s);
    // The stepping alone: the constructor's first forces are neither counted
    // nor timed.
    const double cpu0 = cpu_seconds();
    const auto wall0 = std::chrono::steady_clock::now();
    const std::uint64_t u0 = sim.particle_updates(), d0 = sim.particle_drifts();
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
    st.counters["drifts"] = static_cast<double>(sim.particle_drifts() - d0);
    st.counters["grid_builds"] = static_cast<double>(sim.substep_grid_builds());
    st.counters["team_steps"] = static_cast<double>(sim.team_choice().held_steps());
    st.counters["chosen_steps"] = static_cast<double>(sim.team_choice().steps());
    // Kept pair lists (fixed h, global steps): their builds, and the
    // candidates of the last build per pair the last evaluation took.
    const Hydro& hy = sim.hydro();
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < sim.particles().size(); ++i) pairs += hy.neighbour_count(i);
    st.counters["list_builds"] = static_cast<double>(hy.list_builds());
    st.counters["candidates_per_pair"] = pairs ? static_cast<double>(hy.list_candidates()) / pairs : 0.0;
    st.counters["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    st.counters["updates_per_s"] = benchmark::Counter(updates, benchmark::Counter::kIsRate);
    st.counters["ns_per_update"] = benchmark::Counter(updates * 1e-9,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    st.counters["block"] = s.block_steps ? 1 : 0;
    st.counters["sim_time"] = s.end_time;
    st.counters["threads"] = omp_get_max_threads();
    st.counters["state_hash"] = state_hash(sim.particles());
    st.counters["cpu_s"] = cpu_seconds() - cpu0;
    st.counters["updates_per_cpu_s"] = updates / (cpu_seconds() - cpu0);
    st.counters["ns_per_update_cpu"] = 1e9 * (cpu_seconds() - cpu0) / updates;
  }
}

void run(benchmark::State& st, const std::string& path, double end, const std::vector<std::string>& set) {
  std::vector<std::string> ov = set;
  ov.push_back("time.checkpoint_wall_s=0");
  if (end > 0) ov.push_back("time.end=" + std::to_string(end));
  run_scene(st, load_scene(path, ov));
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

// Arg 0: particles; arg 1: 0 global, 1 block steps. The fixture's disc about
// the primary (0.03 < r < 0.3, 37-53 neighbours), default scene physics.
void BM_Disc(benchmark::State& st) {
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  Scene s = sphdisc::bench::disc_scene(sphdisc::bench::disc_h(n));
  s.block_steps = st.range(1) != 0;
  s.end_time = 0.1;
  const Particles p = sphdisc::bench::disc_particles(n, s);
  run_scene(st, s, &p);
  st.SetLabel("disc " + std::to_string(n) + (s.block_steps ? ", block" : ", global"));
}

// Arg 0: particles per side (32: the box file's 32^3), the spacing and h
// scaled with it; arg 1: 0 fixed h, 1 adaptive h at 57.9 target neighbours
// (h = 1.2 spacing, the fixed run's h).
void BM_Box(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const double spacing = 1.0 / n;
  std::ostringstream sp, h;
  sp.precision(17);
  h.precision(17);
  sp << "initial.spacing=" << spacing;
  h << "sph.h=" << 1.2 * spacing;
  std::vector<std::string> set = {sp.str(), h.str()};
  if (st.range(1)) {
    set.push_back("sph.smoothing=\"adaptive\"");
    set.push_back("sph.target_neighbours=57.9");
  }
  run(st, std::string(SPHDISC_SOURCE_DIR) + "/bench/box.toml", -1.0, set);
  st.SetLabel(std::to_string(n) + "^3 box, " + (st.range(1) ? "adaptive h" : "fixed h"));
}

}  // namespace

BENCHMARK(BM_Box)->ArgsProduct({{22, 32, 46}, {0, 1}})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_DefaultSceneOneOrbit)->Args({0, 0})->Args({1, 0})->Args({1, 12})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_Disc)->ArgsProduct({{10000, 20000, 100000}, {0, 1}})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_Scene)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_MAIN();
