// One snapshot of N particles spread over the processes of an MPI job, written
// as a serial run writes it: the snapshot's fields gathered to rank 0
// (MPI_Gatherv, one field at a time) and written there by sph's own writer
// (write_snapshot: the GADGET-4 layout, built in memory, then one write,
// fsync and rename).
// Compare with write_parallel_hdf5.cpp (every process writes its slice of the
// same datasets with parallel HDF5); docs/performance.md has the commands and
// the times.
//
//   mpirun -np P build/bench/write_gathered N OUT.h5 [REPEATS]
#include <mpi.h>

#include <algorithm>
#include <type_traits>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "../disc_fixture.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/simulation.hpp"

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A barrier whose waiting processes sleep (MPI_Barrier spins, and on a
// machine with as many processes as cores the spinning ones would slow rank
// 0's write): as the waiting processes of sphdisc's commands do.
void barrier() {
  MPI_Request r;
  MPI_Ibarrier(MPI_COMM_WORLD, &r);
  for (int done = 0;;) {
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 3) {
    if (rank == 0) std::fprintf(stderr, "usage: mpirun -np P write_gathered N OUT.h5 [REPEATS]\n");
    MPI_Finalize();
    return 2;
  }
  const std::size_t n = std::strtoull(argv[1], nullptr, 10);
  const std::string out = argv[2];
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  using namespace sphdisc;
  const Scene scene = bench::disc_scene(bench::disc_h(n));
  // Every process makes the whole disc and keeps its contiguous share of the
  // particle order (what a decomposed run owns along its curve).
  Particles all = bench::disc_particles(n, scene);
  for (std::size_t i = 0; i < n; ++i) {
    all.density[i] = 1.0 + 1e-6 * static_cast<double>(i);
    all.pressure[i] = all.sound_speed[i] = all.heating[i] = all.density[i];
  }
  std::vector<int> counts(size), offsets(size);
  for (int r = 0; r < size; ++r) {
    offsets[r] = static_cast<int>(n * r / size);
    counts[r] = static_cast<int>(n * (r + 1) / size) - offsets[r];
  }
  const std::size_t first = offsets[rank], mine = counts[rank];
  // Rank 0's Simulation holds the gathered particles (the checkpoint
  // constructor: no hydro pass).
  Simulation sim(scene, rank == 0 ? all : Particles{}, SimulationState{});
  std::vector<double> gather_s, write_s;
  for (int rep = 0; rep < repeats; ++rep) {
    barrier();
    const double t0 = now();
    Particles& p = sim.particles();
    auto gather = [&](const auto& src, auto& dst, MPI_Datatype type) {
      MPI_Gatherv(src.data() + first, static_cast<int>(mine), type, rank == 0 ? dst.data() : nullptr, counts.data(),
                  offsets.data(), type, 0, MPI_COMM_WORLD);
    };
#define SPHDISC_GATHER(type, name, what, snapshot, column)                                 \
  if (layout::GasDataset::k##snapshot != layout::GasDataset::kNone)                        \
    gather(all.name, p.name, sizeof(type) == 8 && std::is_integral_v<type> ? MPI_UINT64_T : MPI_DOUBLE);
    SPHDISC_PARTICLE_FIELDS(SPHDISC_GATHER)
#undef SPHDISC_GATHER
    const double t1 = now();
    if (rank == 0) write_snapshot(out, sim);
    barrier();
    const double t2 = now();
    gather_s.push_back(t1 - t0);
    write_s.push_back(t2 - t1);
  }
  if (rank == 0) {
    std::printf("gathered write: N = %zu, %d processes, file %.1f MB\n", n, size,
                std::filesystem::file_size(out) / 1e6);
    for (int rep = 0; rep < repeats; ++rep)
      std::printf("  repeat %d: gather %.3f s, write %.3f s, total %.3f s\n", rep, gather_s[rep], write_s[rep],
                  gather_s[rep] + write_s[rep]);
  }
  MPI_Finalize();
  return 0;
}
