# One executable, `sphdisc`, whose subcommands each live in a thin cmd_*.cpp file
# that registers itself (see command.hpp).
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sphdisc ${APP_SOURCES})
target_link_libraries(sphdisc PRIVATE sphdisc_sph sphdisc_observe CLI11::CLI11 tomlplusplus::tomlplusplus)
target_compile_options(sphdisc PRIVATE -Wall -Wextra)
