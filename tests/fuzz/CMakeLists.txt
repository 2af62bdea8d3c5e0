# libFuzzer harnesses (the `fuzz` preset: clang with -fsanitize=fuzzer-no-link,address,undefined
# on every target, so the libraries are instrumented too). scripts/fuzz replays the corpus in
# corpus/<name>/ and fuzzes each harness for a while.
foreach(harness mcap calibration mesh sync_protocol)
  add_executable(fuzz_${harness} fuzz_${harness}.cpp)
  target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${harness} PRIVATE fringe::build_settings)
endforeach()
target_link_libraries(fuzz_mcap PRIVATE fringe::io)
target_link_libraries(fuzz_calibration PRIVATE fringe::io)
target_link_libraries(fuzz_mesh PRIVATE fringe::io)
target_link_libraries(fuzz_sync_protocol PRIVATE fringe::sync)
