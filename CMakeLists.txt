cmake_minimum_required(VERSION 3.25)
project(sphdisc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")

option(SPHDISC_BUILD_TESTS "Build the test suite" ON)
option(SPHDISC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SPHDISC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

option(SPHDISC_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)
option(SPHDISC_MPI "Run one simulation across processes with MPI when CMake finds it (Debian: libopenmpi-dev)" ON)
# The pair loops at this CPU's vector width (AVX2, AVX-512): a binary that
# runs only on CPUs with the same extensions (docs/performance.md).
option(SPHDISC_NATIVE "Build for this machine's CPU (-march=native)" OFF)
if(SPHDISC_NATIVE)
  add_compile_options(-march=native)
  add_compile_definitions(SPHDISC_NATIVE_BUILD=1)
endif()

if(SPHDISC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SPHDISC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SPHDISC_FUZZ needs clang (CXX=clang++; Debian: clang libclang-rt-14-dev libomp-dev)")
  endif()
  # Everything instrumented for coverage and checked by ASan/UBSan; only the
  # fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++ plplot)
# MPI is optional: without it (or with -DSPHDISC_MPI=OFF) every run is one process.
if(SPHDISC_MPI AND NOT SPHDISC_FUZZ)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  message(STATUS "sphdisc: MPI found (MPI ${MPI_CXX_VERSION}): runs may span processes")
else()
  message(STATUS "sphdisc: building without MPI: every run is one process")
endif()

# Version and git revision, recorded in every snapshot and FITS header.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE SPHDISC_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT SPHDISC_GIT_REVISION)
  set(SPHDISC_GIT_REVISION "unknown")
endif()
configure_file(${CMAKE_SOURCE_DIR}/sph/include/sphdisc/version.hpp.in
               ${CMAKE_BINARY_DIR}/generated/sphdisc/version.hpp @ONLY)

set(SPHDISC_SOURCE_DIR ${CMAKE_SOURCE_DIR})

add_subdirectory(sph)
add_subdirectory(observe)
add_subdirectory(apps)
if(SPHDISC_FUZZ)
  add_subdirectory(fuzz)
endif()
if(SPHDISC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPHDISC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
