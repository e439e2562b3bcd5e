# The SPH library: scene -> particles -> HDF5 snapshots.
# Headers sph and observe share that are no part of either public API (the
# RAII HDF5 wrapper, sphdisc/internal/h5.hpp; the JSON file writer,
# sphdisc/internal/json_file.hpp): each library links it privately.
add_library(sphdisc_internal INTERFACE)
target_include_directories(sphdisc_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal
  ${HDF5_INCLUDE_DIRS})
target_link_libraries(sphdisc_internal INTERFACE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)

file(GLOB SPH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sphdisc_sph STATIC ${SPH_SOURCES})
target_include_directories(sphdisc_sph PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(sphdisc_sph PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE sphdisc_internal tomlplusplus::tomlplusplus)
target_compile_options(sphdisc_sph PRIVATE -Wall -Wextra)
# The pair loops' blocks vectorise only if sqrt need not set errno and a
# selected-away branch may be evaluated (no trap is observed): neither changes
# any result.
target_compile_options(sphdisc_sph PRIVATE -fno-math-errno -fno-trapping-math)
# The pair loops' AVX2 and AVX-512 clones (src/vector_clones.hpp) give the
# baseline build's bits only if no a*b+c is fused into an FMA (GCC fuses by
# default where the target has one). The native build keeps its FMAs.
if(NOT SPHDISC_NATIVE)
  target_compile_options(sphdisc_sph PRIVATE -ffp-contract=off)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(sphdisc_sph PUBLIC MPI::MPI_CXX)
  target_compile_definitions(sphdisc_sph PUBLIC SPHDISC_HAVE_MPI=1)
endif()
