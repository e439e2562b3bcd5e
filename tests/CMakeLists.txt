# Every tests/<area>/test_*.cpp becomes one GoogleTest executable.
find_package(GTest REQUIRED)
find_package(PNG REQUIRED)  # tests/common/png.hpp reads the figures
include(GoogleTest)
file(GLOB_RECURSE TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE sphdisc_sph sphdisc_observe sphdisc_studies sphdisc_internal GTest::gtest_main
    ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus PkgConfig::CFITSIO PNG::PNG)
  target_compile_definitions(${name} PRIVATE
    SPHDISC_SOURCE_DIR="${SPHDISC_SOURCE_DIR}"
    SPHDISC_BINARY="$<TARGET_FILE:sphdisc>")
  add_dependencies(${name} sphdisc)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROPERTIES TIMEOUT 600)
endforeach()

# The neighbour searches and kept lists again as on a CPU without AVX-512
# (SPHDISC_NO_AVX512: the loops without its compresses, and the scan without
# the test of the binned copies), held to the same pairs.
add_test(NAME NeighbourGrid.WithoutAVX512 COMMAND test_kernel --gtest_filter=NeighbourGrid.*)
add_test(NAME KeptLists.WithoutAVX512 COMMAND test_kept_lists)
set_tests_properties(NeighbourGrid.WithoutAVX512 KeptLists.WithoutAVX512 PROPERTIES
  ENVIRONMENT SPHDISC_NO_AVX512=1 TIMEOUT 600 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
