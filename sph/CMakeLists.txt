# The SPH library: scene -> particles -> HDF5 snapshots.
file(GLOB SPH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sphdisc_sph STATIC ${SPH_SOURCES})
target_include_directories(sphdisc_sph PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated)
target_include_directories(sphdisc_sph PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(sphdisc_sph PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
target_compile_options(sphdisc_sph PRIVATE -Wall -Wextra)
