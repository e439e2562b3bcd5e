# The observables library: snapshot (HDF5) -> line profiles, trailed spectra,
# Doppler maps, disc-structure measurements (FITS / CSV / PNG).
file(GLOB OBSERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sphdisc_observe STATIC ${OBSERVE_SOURCES})
target_include_directories(sphdisc_observe PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# LBFGS++ (header-only, Debian liblbfgspp-dev): the bounded optimiser of `sphdisc fit`.
find_path(LBFGSPP_INCLUDE_DIR LBFGSB.h REQUIRED)
target_include_directories(sphdisc_observe PRIVATE ${LBFGSPP_INCLUDE_DIR})
# observe uses only the pure geometry of sph (units, Roche, errors); it reads
# snapshots from files, never the simulation's memory.
target_link_libraries(sphdisc_observe PUBLIC sphdisc_sph tomlplusplus::tomlplusplus
  PRIVATE sphdisc_internal PkgConfig::FFTW3 PkgConfig::CFITSIO PkgConfig::PLPLOT
  OpenMP::OpenMP_CXX)
target_compile_options(sphdisc_observe PRIVATE -Wall -Wextra)
