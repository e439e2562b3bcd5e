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
