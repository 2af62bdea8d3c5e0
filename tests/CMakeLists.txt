# Tests, labelled by what they need: unit (nothing), integration (the built fringe binary),
# realdata (../shared/data/real beside the clone; skipped with a reason when absent).
find_package(GTest REQUIRED)
include(GoogleTest)

get_filename_component(FRINGE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

add_library(fringe_test_support STATIC support/test_support.cpp)
target_include_directories(fringe_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(fringe_test_support PUBLIC fringe::core fringe::decode fringe::capture GTest::gtest)
target_compile_definitions(fringe_test_support PUBLIC
  FRINGE_SHARED_DIR="${FRINGE_SHARED_DIR}"
  FRINGE_BINARY="$<TARGET_FILE:fringe>")

function(fringe_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fringe_test_support fringe::build_settings GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

fringe_test(test_core unit unit/test_core.cpp)
fringe_test(test_pipeline_core unit unit/test_pipeline_core.cpp)
fringe_test(test_sliding_window unit unit/test_sliding_window.cpp)
fringe_test(test_pattern_check unit unit/test_pattern_check.cpp)
fringe_test(test_wrapped_phase unit unit/test_wrapped_phase.cpp)
fringe_test(test_patterns unit unit/test_patterns.cpp)
fringe_test(test_unwrap unit unit/test_unwrap.cpp)
fringe_test(test_decoder unit unit/test_decoder.cpp)
fringe_test(test_no_allocation unit unit/test_no_allocation.cpp)
fringe_test(test_io unit unit/test_io.cpp)
fringe_test(test_mcap unit unit/test_mcap.cpp)
target_link_libraries(test_mcap PRIVATE fringe::io)
target_link_libraries(test_io PRIVATE fringe::io OpenEXR::OpenEXR PkgConfig::PNG)
fringe_test(test_jpeg_decoder unit unit/test_jpeg_decoder.cpp)
target_link_libraries(test_jpeg_decoder PRIVATE opencv_core opencv_imgcodecs)
fringe_test(test_v4l2_format unit unit/test_v4l2_format.cpp)
target_link_libraries(test_v4l2_format PRIVATE opencv_core opencv_imgcodecs)
fringe_test(test_sync_protocol unit unit/test_sync_protocol.cpp)
target_link_libraries(test_sync_protocol PRIVATE fringe::sync)
target_compile_definitions(test_sync_protocol PRIVATE FRINGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fringe_test(test_sync unit unit/test_sync.cpp)
target_link_libraries(test_sync PRIVATE fringe::sync)
fringe_test(test_model_file unit unit/test_model_file.cpp)
target_link_libraries(test_model_file PRIVATE fringe::io)
fringe_test(test_response unit unit/test_response.cpp)
fringe_test(test_geometric_depth unit unit/test_geometric_depth.cpp)
fringe_test(test_calibration unit unit/test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE fringe::io)
fringe_test(test_yaml_subset unit unit/test_yaml_subset.cpp)
target_link_libraries(test_yaml_subset PRIVATE fringe::io opencv_core)
fringe_test(test_args unit unit/test_args.cpp ${PROJECT_SOURCE_DIR}/tools/fringe/args.cpp)
target_include_directories(test_args PRIVATE ${PROJECT_SOURCE_DIR}/tools/fringe)

# The sync firmware in simavr: the cross-compiled ELF, unmodified (firmware/).
if(TARGET fringe_firmware)
  pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)
  pkg_check_modules(LIBELF REQUIRED IMPORTED_TARGET libelf)
  add_executable(test_firmware_simavr integration/test_firmware_simavr.cpp)
  target_link_libraries(test_firmware_simavr PRIVATE fringe_test_support fringe::build_settings
    GTest::gtest_main PkgConfig::SIMAVR PkgConfig::LIBELF fringe::sync_protocol)
  gtest_discover_tests(test_firmware_simavr DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan-simavr.supp")
  target_compile_definitions(test_firmware_simavr PRIVATE FRINGE_FIRMWARE_ELF="${FRINGE_FIRMWARE_ELF}")
  add_dependencies(test_firmware_simavr fringe_firmware)
endif()

fringe_test(test_cli integration integration/test_cli.cpp)
target_link_libraries(test_cli PRIVATE fringe::io nlohmann_json::nlohmann_json)
add_dependencies(test_cli fringe)

fringe_test(test_cli_metric integration integration/test_cli_metric.cpp)
target_link_libraries(test_cli_metric PRIVATE fringe::io nlohmann_json::nlohmann_json)
add_dependencies(test_cli_metric fringe)

fringe_test(test_realdata realdata realdata/test_realdata.cpp)
target_link_libraries(test_realdata PRIVATE fringe::io nlohmann_json::nlohmann_json)
add_dependencies(test_realdata fringe)

fringe_test(test_metric_accuracy integration integration/test_metric_accuracy.cpp)

# The calibration workflow on rendered sessions. The two that render full projector sessions
# take a minute or more each: labelled slow (alone: gtest_discover_tests cannot pass a list of
# labels), they run on the release build only.
fringe_test(test_calibration_workflow integration integration/test_calibration_workflow.cpp)
target_link_libraries(test_calibration_workflow PRIVATE fringe_calibration fringe::io)
# Mesa's driver leaks at exit under LeakSanitizer (see test_preview below): the live window's
# child process runs without the leak check.
add_executable(test_cli_calibration integration/test_cli_calibration.cpp)
target_link_libraries(test_cli_calibration PRIVATE fringe_test_support fringe::build_settings GTest::gtest_main
  fringe::io nlohmann_json::nlohmann_json)
gtest_discover_tests(test_cli_calibration DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
add_dependencies(test_cli_calibration fringe)
add_executable(test_calibration_session integration/test_calibration_session.cpp)
target_link_libraries(test_calibration_session PRIVATE fringe_test_support fringe::build_settings GTest::gtest_main
  fringe_calibration fringe::io)
gtest_discover_tests(test_calibration_session DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 900)

fringe_test(test_hardware_flips unit unit/test_hardware_flips.cpp)
target_link_libraries(test_hardware_flips PRIVATE fringe_pipeline)

fringe_test(test_pipeline integration integration/test_pipeline.cpp)
target_link_libraries(test_pipeline PRIVATE fringe_pipeline)

fringe_test(test_cli_sync integration integration/test_cli_sync.cpp)
target_link_libraries(test_cli_sync PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli_sync fringe)

fringe_test(test_cli_live integration integration/test_cli_live.cpp)
target_link_libraries(test_cli_live PRIVATE fringe::io nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs opencv_videoio)
add_dependencies(test_cli_live fringe)

fringe_test(test_recording integration integration/test_recording.cpp)
target_link_libraries(test_recording PRIVATE fringe::io nlohmann_json::nlohmann_json)
target_compile_definitions(test_recording PRIVATE FRINGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_recording fringe)

# The fuzz corpus replayed through each libFuzzer harness (see tests/fuzz/, scripts/fuzz).
foreach(harness mcap calibration mesh sync_protocol)
  fringe_test(test_fuzz_corpus_${harness} unit unit/test_fuzz_corpus.cpp fuzz/fuzz_${harness}.cpp)
  target_link_libraries(test_fuzz_corpus_${harness} PRIVATE fringe::io fringe::sync)
  target_compile_definitions(test_fuzz_corpus_${harness} PRIVATE
    FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${harness}")
endforeach()

# The OpenGL preview and projector windows, rendered under Xvfb + Mesa (started by the test
# when there is no display).
# Leak checking is off for these: Mesa's DRI driver is unloaded (dlclose) before LeakSanitizer
# runs, so its own allocations show up as leaks with no module to suppress them by; ASan still
# checks every memory access, ours and the driver's.
add_executable(test_preview integration/test_preview.cpp)
target_link_libraries(test_preview PRIVATE fringe_test_support fringe::build_settings GTest::gtest_main)
gtest_discover_tests(test_preview PROPERTIES LABELS integration ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
                     DISCOVERY_TIMEOUT 60)
target_link_libraries(test_preview PRIVATE fringe::render fringe::io nlohmann_json::nlohmann_json)
target_compile_definitions(test_preview PRIVATE FRINGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The VM suite (label vm): tests/vm/run-vm-tests boots Debian's kernel in qemu and runs
# test_vm_capture inside it against the kernel's own drivers. test_vm_capture is built here but
# not run on the host: it needs the drivers the guest loads.
add_executable(test_vm_capture vm/test_vm_capture.cpp)
target_link_libraries(test_vm_capture PRIVATE fringe_test_support fringe::build_settings fringe::capture fringe::io
  nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs GTest::gtest_main)
add_test(NAME VmSuite.KernelDrivers
  COMMAND ${PROJECT_SOURCE_DIR}/tests/vm/run-vm-tests --build ${CMAKE_BINARY_DIR})
add_executable(test_vm_sync vm/test_vm_sync.cpp)
target_link_libraries(test_vm_sync PRIVATE fringe::sync fringe::build_settings GTest::gtest_main)
target_compile_definitions(test_vm_sync PRIVATE FRINGE_SYNC_GADGET="$<TARGET_FILE:fringe-sync-gadget>"
  FRINGE_BINARY="$<TARGET_FILE:fringe>")
add_dependencies(test_vm_sync fringe-sync-gadget fringe)
set_tests_properties(VmSuite.KernelDrivers PROPERTIES LABELS vm TIMEOUT 900 RUN_SERIAL TRUE)
