add_subdirectory(studies)

# One executable, `sphdisc`, whose subcommands each live in a thin cmd_*.cpp file
# that registers itself (see command.hpp).
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sphdisc ${APP_SOURCES})
target_link_libraries(sphdisc PRIVATE sphdisc_sph sphdisc_observe sphdisc_studies CLI11::CLI11 tomlplusplus::tomlplusplus)
target_compile_options(sphdisc PRIVATE -Wall -Wextra)

# The built-in default scene, compiled into the binary so that `sphdisc pipeline`
# needs no file.
file(READ ${CMAKE_SOURCE_DIR}/data/scenes/default.toml SPHDISC_DEFAULT_SCENE)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/default_scene.hpp.in
               ${CMAKE_BINARY_DIR}/generated/sphdisc/default_scene.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/data/scenes/default.toml)
