# The studies: commands that run scenes (sph) and measure what comes out
# (observe), above both libraries: the speed/accuracy trade (tradeoff) and the
# runs at the extremes (stability). Linked by the sphdisc app and the tests.
file(GLOB STUDIES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sphdisc_studies STATIC ${STUDIES_SOURCES})
target_include_directories(sphdisc_studies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sphdisc_studies PUBLIC sphdisc_sph sphdisc_observe
  PRIVATE tomlplusplus::tomlplusplus OpenMP::OpenMP_CXX)
target_compile_options(sphdisc_studies PRIVATE -Wall -Wextra)
