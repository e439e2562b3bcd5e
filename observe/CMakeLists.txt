# The observables library: snapshot (HDF5) -> line profiles, trailed spectra,
# Doppler maps, disc-structure measurements (FITS / CSV / PNG).
file(GLOB OBSERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sphdisc_observe STATIC ${OBSERVE_SOURCES})
target_include_directories(sphdisc_observe PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# LBFGS++ (header-only, Debian liblbfgspp-dev): the bounded optimiser of `sphdisc fit`.
find_path(LBFGSPP_INCLUDE_DIR LBFGSB.h REQUIRED)
target_include_directories(sphdisc_observe PRIVATE ${LBFGSPP_INCLUDE_DIR})
# observe takes from sph only its geometry and conventions (units, Roche lobe
# and stream, kernel, the snapshot layout and particle field list, errors) and
# its file helpers (atomic writes, CSV, output claims); it reads snapshots from
# files and never runs a scene (tests/repo/test_layers.cpp checks the includes).
# Studies that run scenes and measure them are in apps/studies.
target_link_libraries(sphdisc_observe PUBLIC sphdisc_sph tomlplusplus::tomlplusplus
  PRIVATE sphdisc_internal PkgConfig::FFTW3 PkgConfig::CFITSIO PkgConfig::PLPLOT
  OpenMP::OpenMP_CXX)
target_compile_options(sphdisc_observe PRIVATE -Wall -Wextra)
