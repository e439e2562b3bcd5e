// One snapshot of N particles spread over the processes of an MPI job, written
// with parallel HDF5 (MPI-IO, collective writes): every process writes its
// contiguous slice of each /PartType0 dataset of the GADGET-4 layout (the
// names, shapes and types of sphdisc's snapshots, sphdisc/snapshot_layout.hpp;
// the /Header counts, no /Parameters record). Built against Debian's
// libhdf5-openmpi-dev only (target write_parallel_hdf5, bench/CMakeLists.txt),
// never the serial library sphdisc links. Compare with write_gathered.cpp;
// docs/performance.md has the commands and the times.
//
//   mpirun -np P build/bench/write_parallel_hdf5 N OUT.h5 [REPEATS]
#include <fcntl.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "sphdisc/snapshot_layout.hpp"

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

void check(herr_t e, const char* what) {
  if (e < 0) {
    std::fprintf(stderr, "write_parallel_hdf5: %s failed\n", what);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 3) {
    if (rank == 0) std::fprintf(stderr, "usage: mpirun -np P write_parallel_hdf5 N OUT.h5 [REPEATS]\n");
    MPI_Finalize();
    return 2;
  }
  const std::size_t n = std::strtoull(argv[1], nullptr, 10);
  const std::string out = argv[2];
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  const std::size_t first = n * rank / size, mine = n * (rank + 1) / size - first;
  // This process's slice of every dataset, row-major (values do not matter
  // to the write: no filter or compression).
  std::vector<std::vector<double>> real(std::size(sphdisc::layout::kGasDatasets));
  std::vector<std::uint64_t> ids(mine);
  for (std::size_t i = 0; i < mine; ++i) ids[i] = first + i;
  for (std::size_t d = 0; d < real.size(); ++d) {
    const auto& info = sphdisc::layout::kGasDatasets[d];
    if (info.id == sphdisc::layout::GasDataset::kParticleIDs) continue;
    real[d].resize(mine * info.columns);
    for (std::size_t i = 0; i < real[d].size(); ++i) real[d][i] = 1.0 + 1e-7 * static_cast<double>(first * info.columns + i);
  }
  std::vector<double> write_s, sync_s;
  for (int rep = 0; rep < repeats; ++rep) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = now();
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    check(H5Pset_fapl_mpio(fapl, MPI_COMM_WORLD, MPI_INFO_NULL), "H5Pset_fapl_mpio");
    const hid_t f = H5Fcreate(out.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    check(f, "H5Fcreate");
    H5Pclose(fapl);
    {
      // The header counts (attributes are written collectively, same values everywhere).
      const hid_t hdr = H5Gcreate2(f, sphdisc::layout::kHeader, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      std::vector<unsigned int> npart(6, 0);
      npart[0] = static_cast<unsigned int>(n);
      const hsize_t six = 6;
      const hid_t sp = H5Screate_simple(1, &six, nullptr);
      for (const char* name : {sphdisc::layout::kNumPartThisFile, sphdisc::layout::kNumPartTotal}) {
        const hid_t a = H5Acreate2(hdr, name, H5T_NATIVE_UINT, sp, H5P_DEFAULT, H5P_DEFAULT);
        check(H5Awrite(a, H5T_NATIVE_UINT, npart.data()), name);
        H5Aclose(a);
      }
      H5Sclose(sp);
      H5Gclose(hdr);
    }
    const hid_t gas = H5Gcreate2(f, sphdisc::layout::kGas, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
    check(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
    for (std::size_t d = 0; d < real.size(); ++d) {
      const auto& info = sphdisc::layout::kGasDatasets[d];
      const bool integer = info.id == sphdisc::layout::GasDataset::kParticleIDs;
      const hsize_t dims[2] = {n, info.columns}, start[2] = {first, 0}, count[2] = {mine, info.columns};
      const int rank_of = info.columns == 1 ? 1 : 2;
      const hid_t fs = H5Screate_simple(rank_of, dims, nullptr);
      const hid_t type = integer ? H5T_NATIVE_UINT64 : H5T_NATIVE_DOUBLE;
      const hid_t ds = H5Dcreate2(gas, info.name, type, fs, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(ds, info.name);
      check(H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr), "H5Sselect_hyperslab");
      const hid_t ms = H5Screate_simple(rank_of, count, nullptr);
      check(H5Dwrite(ds, type, ms, fs, xfer, integer ? static_cast<const void*>(ids.data()) : real[d].data()), info.name);
      H5Sclose(ms);
      H5Dclose(ds);
      H5Sclose(fs);
    }
    H5Pclose(xfer);
    H5Gclose(gas);
    check(H5Fclose(f), "H5Fclose");
    MPI_Barrier(MPI_COMM_WORLD);
    const double t1 = now();
    // On disk, as sphdisc's writer leaves its files (fsync before the rename,
    // docs/robustness.md): one fsync of the file flushes what every process wrote.
    if (rank == 0) {
      const int fd = ::open(out.c_str(), O_RDONLY);
      if (fd < 0 || ::fsync(fd) != 0) check(-1, "fsync");
      ::close(fd);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    write_s.push_back(t1 - t0);
    sync_s.push_back(now() - t1);
  }
  if (rank == 0) {
    std::printf("parallel HDF5 write: N = %zu, %d processes, file %.1f MB\n", n, size,
                std::filesystem::file_size(out) / 1e6);
    for (int rep = 0; rep < repeats; ++rep)
      std::printf("  repeat %d: write %.3f s, fsync %.3f s, total %.3f s\n", rep, write_s[rep], sync_s[rep],
                  write_s[rep] + sync_s[rep]);
  }
  MPI_Finalize();
  return 0;
}
