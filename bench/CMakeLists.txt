# Google Benchmark programs: every bench/bench_*.cpp is one executable.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sphdisc_sph sphdisc_observe benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SPHDISC_SOURCE_DIR="${SPHDISC_SOURCE_DIR}")
endforeach()
