# Google Benchmark programs: every bench/bench_*.cpp is one executable.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sphdisc_sph sphdisc_observe benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SPHDISC_SOURCE_DIR="${SPHDISC_SOURCE_DIR}")
endforeach()

# The time in and between OpenMP parallel regions of any program, preloaded
# (bench/omp_regions/omp_regions.c, docs/performance.md "1 to 2 threads"):
# `--target omp_regions`, then LD_PRELOAD=build/bench/libomp_regions.so.
add_library(omp_regions MODULE EXCLUDE_FROM_ALL omp_regions/omp_regions.c)
target_link_libraries(omp_regions PRIVATE ${CMAKE_DL_LIBS})
# A cache line between two threads and one region's cost: `--target omp_costs`.
add_executable(omp_costs EXCLUDE_FROM_ALL omp_regions/omp_costs.cpp)
target_link_libraries(omp_costs PRIVATE OpenMP::OpenMP_CXX)
target_include_directories(omp_costs PRIVATE ${CMAKE_SOURCE_DIR}/sph/src)  # team.hpp

# The snapshot write under MPI, gathered to rank 0 against parallel HDF5
# (bench/parallel_write/, docs/performance.md). Not built by default: `cmake
# --build build --target write_gathered write_parallel_hdf5`. The second links
# Debian's parallel HDF5 (libhdf5-openmpi-dev, beside the serial library) by
# its own path, so the serial HDF5 sphdisc links is found as before.
if(MPI_CXX_FOUND)
  # Strong scaling of a spread run (docs/performance.md): `--target strong_scaling`.
  add_executable(strong_scaling EXCLUDE_FROM_ALL strong_scaling/strong_scaling.cpp)
  target_include_directories(strong_scaling PRIVATE ${CMAKE_SOURCE_DIR}/sph/src)
  target_link_libraries(strong_scaling PRIVATE sphdisc_sph MPI::MPI_CXX)
  add_executable(write_gathered EXCLUDE_FROM_ALL parallel_write/write_gathered.cpp)
  target_link_libraries(write_gathered PRIVATE sphdisc_sph MPI::MPI_CXX)
  find_library(SPHDISC_PARALLEL_HDF5 NAMES hdf5 PATHS /usr/lib/x86_64-linux-gnu/hdf5/openmpi NO_DEFAULT_PATH)
  find_path(SPHDISC_PARALLEL_HDF5_INCLUDE NAMES hdf5.h PATHS /usr/include/hdf5/openmpi NO_DEFAULT_PATH)
  if(SPHDISC_PARALLEL_HDF5 AND SPHDISC_PARALLEL_HDF5_INCLUDE)
    add_executable(write_parallel_hdf5 EXCLUDE_FROM_ALL parallel_write/write_parallel_hdf5.cpp)
    target_include_directories(write_parallel_hdf5 PRIVATE ${SPHDISC_PARALLEL_HDF5_INCLUDE}
      ${CMAKE_SOURCE_DIR}/sph/include)
    target_link_libraries(write_parallel_hdf5 PRIVATE ${SPHDISC_PARALLEL_HDF5} MPI::MPI_CXX)
  endif()
endif()
