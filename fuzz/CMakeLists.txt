# libFuzzer targets (docs/robustness.md "Fuzzing"), built with -DSPHDISC_FUZZ=ON
# and clang only; scripts/fuzz.sh builds and runs them for a bounded time from
# the committed seed corpora in fuzz/corpus/<target>/.
set(SPHDISC_FUZZ_TARGETS fuzz_scene fuzz_snapshot fuzz_fits fuzz_ascii)
foreach(t ${SPHDISC_FUZZ_TARGETS})
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE sphdisc_sph sphdisc_observe)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
