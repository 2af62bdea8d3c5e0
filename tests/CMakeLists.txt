# The tests, one folder per library (core/, decode/, io/, capture/, sync/, render/, calibrate/,
# pipeline/, firmware/, cli/ for the fringe command line), plus realdata/, vm/ and fuzz/.
#
# Tiers are ctest labels, one per test case:
#   unit         no device, no binary; the whole tier runs in under a minute
#   integration  runs the fringe binary, a GL window under Xvfb, simavr, threads end to end
#   slow         the numerical suites on rendered sessions and the long fault runs (release only)
#   realdata     ../shared/data/real beside the clone (skipped with a reason when absent)
#   vm           the VM suite: Debian's kernel in qemu with its virtual camera and USB drivers
#   fuzz         the fuzz corpus replayed through each libFuzzer harness's entry point
#
# The sanitizer builds choose their tests by tier, not by lists: FRINGE_TEST_SET=sanitize (the
# ASan/UBSan preset) builds and registers the unit, integration and fuzz tiers; FRINGE_TEST_SET=
# threads (the TSan preset) only the executables declared THREADS (they run threads of their own).
# Nothing else is built there, so no *_NOT_BUILT placeholders appear.
find_package(GTest REQUIRED)
include(GoogleTest)

set(FRINGE_TEST_SET "all" CACHE STRING "Which tests to build: all, sanitize (unit, integration, fuzz) or threads")
set_property(CACHE FRINGE_TEST_SET PROPERTY STRINGS all sanitize threads)

get_filename_component(FRINGE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

add_library(fringe_test_support STATIC support/test_support.cpp)
target_include_directories(fringe_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(fringe_test_support PUBLIC fringe::core fringe::decode GTest::gtest)
if(TARGET fringe_capture)  # every configuration but FRINGE_DECODE_ONLY: the renderers and the rig
  target_link_libraries(fringe_test_support PUBLIC fringe::capture)
endif()
target_compile_definitions(fringe_test_support PUBLIC
  FRINGE_SHARED_DIR="${FRINGE_SHARED_DIR}"
  FRINGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET fringe)  # every configuration but FRINGE_DECODE_ONLY
  target_compile_definitions(fringe_test_support PUBLIC FRINGE_BINARY="$<TARGET_FILE:fringe>")
else()
  target_compile_definitions(fringe_test_support PUBLIC FRINGE_BINARY="")
endif()

# `fringe_tests` builds every test this configuration registers (and what they run): the
# sanitizer presets build that target.
add_custom_target(fringe_tests)

# fringe_test(NAME LABEL tier SOURCES ... [LIBS ...] [INCLUDES dirs...] [ENVIRONMENT VAR=value]
#             [SLOW_CASES gtest-filter] [TIMEOUT s] [NEEDS_FRINGE] [THREADS])
#   SLOW_CASES: the cases matching the filter are labelled slow, the rest LABEL.
#   NEEDS_FRINGE: the cases run the built fringe binary. THREADS: in the TSan set.
function(fringe_test name)
  cmake_parse_arguments(ARG "NEEDS_FRINGE;THREADS" "LABEL;SLOW_CASES;TIMEOUT;ENVIRONMENT"
                        "SOURCES;LIBS;INCLUDES" ${ARGN})
  if(FRINGE_TEST_SET STREQUAL "sanitize" AND ARG_LABEL MATCHES "^(slow|realdata|vm)$")
    return()
  endif()
  if(FRINGE_TEST_SET STREQUAL "threads" AND NOT ARG_THREADS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  add_dependencies(fringe_tests ${name})
  target_link_libraries(${name} PRIVATE fringe_test_support fringe::build_settings GTest::gtest_main
    ${ARG_LIBS})
  if(ARG_INCLUDES)
    target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
  endif()
  if(ARG_NEEDS_FRINGE)
    add_dependencies(${name} fringe)
  endif()
  set(props TIMEOUT ${ARG_TIMEOUT})
  if(NOT ARG_TIMEOUT)
    set(props TIMEOUT 1500)
  endif()
  if(ARG_ENVIRONMENT)
    list(APPEND props ENVIRONMENT ${ARG_ENVIRONMENT})
  endif()
  if(ARG_SLOW_CASES)
    gtest_discover_tests(${name} TEST_FILTER "-${ARG_SLOW_CASES}" DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${ARG_LABEL} ${props})
    if(FRINGE_TEST_SET STREQUAL "all")  # the sanitizer sets leave the slow tier out
      gtest_discover_tests(${name} TEST_FILTER "${ARG_SLOW_CASES}" DISCOVERY_TIMEOUT 60
        PROPERTIES LABELS slow ${props})
    endif()
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${ARG_LABEL} ${props})
  endif()
endfunction()

# --- core and decode: all a decode-only configuration (FRINGE_DECODE_ONLY) has --------------
fringe_test(test_core LABEL unit SOURCES core/test_core.cpp THREADS)
fringe_test(test_pools_and_queues LABEL unit SOURCES core/test_pools_and_queues.cpp THREADS)
fringe_test(test_sliding_window LABEL unit SOURCES decode/test_sliding_window.cpp)
fringe_test(test_pattern_check LABEL unit SOURCES decode/test_pattern_check.cpp)
fringe_test(test_wrapped_phase LABEL unit SOURCES decode/test_wrapped_phase.cpp)
fringe_test(test_patterns LABEL unit SOURCES decode/test_patterns.cpp)
fringe_test(test_unwrap LABEL unit SOURCES decode/test_unwrap.cpp)
fringe_test(test_response LABEL unit SOURCES decode/test_response.cpp)
fringe_test(test_geometric_depth LABEL unit SOURCES decode/test_geometric_depth.cpp)
fringe_test(test_motion_kernels LABEL unit SOURCES decode/test_motion_kernels.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/decode/src)
fringe_test(test_step_kernels LABEL unit SOURCES decode/test_step_kernels.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/decode/src)
if(FRINGE_DECODE_ONLY)
  return()
endif()

# decode against the synthetic renderer and the virtual rig of capture/.
fringe_test(test_decoder LABEL unit SOURCES decode/test_decoder.cpp LIBS fringe::capture)
fringe_test(test_no_allocation LABEL unit SOURCES decode/test_no_allocation.cpp LIBS fringe::capture)
fringe_test(test_calibration LABEL unit SOURCES decode/test_calibration.cpp LIBS fringe::capture fringe::io)
fringe_test(test_row_bands LABEL integration SOURCES decode/test_row_bands.cpp LIBS fringe::capture)
fringe_test(test_metric_accuracy LABEL slow SOURCES decode/test_metric_accuracy.cpp LIBS fringe::capture)

# --- io ---------------------------------------------------------------------------------------
fringe_test(test_io LABEL unit SOURCES io/test_io.cpp LIBS fringe::io OpenEXR::OpenEXR PkgConfig::PNG)
fringe_test(test_mcap LABEL unit SOURCES io/test_mcap.cpp LIBS fringe::io)
fringe_test(test_model_file LABEL unit SOURCES io/test_model_file.cpp LIBS fringe::io)
fringe_test(test_yaml_subset LABEL unit SOURCES io/test_yaml_subset.cpp LIBS fringe::io opencv_core
  INCLUDES ${PROJECT_SOURCE_DIR}/io/src)

# --- capture: the private helpers are tested through capture/src ------------------------------
fringe_test(test_driver_sequence LABEL unit SOURCES capture/test_driver_sequence.cpp
  LIBS fringe::capture INCLUDES ${PROJECT_SOURCE_DIR}/capture/src)
fringe_test(test_jpeg_decoder LABEL unit SOURCES capture/test_jpeg_decoder.cpp THREADS
  LIBS fringe::capture fringe::io_codecs opencv_core opencv_imgcodecs INCLUDES ${PROJECT_SOURCE_DIR}/capture/src)
fringe_test(test_scene_rays LABEL unit SOURCES capture/test_scene_rays.cpp LIBS fringe::capture)
fringe_test(test_v4l2_format LABEL unit SOURCES capture/test_v4l2_format.cpp
  LIBS fringe::capture opencv_core opencv_imgcodecs)

# --- sync -------------------------------------------------------------------------------------
fringe_test(test_sync_protocol LABEL unit SOURCES sync/test_sync_protocol.cpp LIBS fringe::sync)
fringe_test(test_sync LABEL unit SOURCES sync/test_sync.cpp LIBS fringe::sync THREADS)
fringe_test(test_hardware_flips LABEL unit SOURCES sync/test_hardware_flips.cpp LIBS fringe::sync fringe::pipeline)

fringe_test(test_order_chain LABEL unit SOURCES pipeline/test_order_chain.cpp LIBS fringe::pipeline
  INCLUDES ${PROJECT_SOURCE_DIR}/pipeline/src THREADS)

# --- pipeline: threads end to end on the virtual rig; the moving-scene run only renders more --
fringe_test(test_pipeline LABEL integration SOURCES pipeline/test_pipeline.cpp LIBS fringe::pipeline
  THREADS SLOW_CASES "Pipeline.MovingScene*:Pipeline.TrackedMethodCarries*")

# --- render: the OpenGL preview and projector windows under Xvfb + Mesa -----------------------
# Leak checking is off here: Mesa's DRI driver is unloaded (dlclose) before LeakSanitizer runs,
# so its own allocations show up as leaks with no module to suppress them by; ASan still checks
# every memory access, ours and the driver's.
fringe_test(test_preview LABEL integration SOURCES render/test_preview.cpp
  LIBS fringe::render fringe::io nlohmann_json::nlohmann_json ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

# --- calibrate: the workflow on rendered sessions ---------------------------------------------
fringe_test(test_calibration_workflow LABEL slow SOURCES calibrate/test_calibration_workflow.cpp
  LIBS fringe::calibrate fringe::io)
fringe_test(test_calibration_session LABEL slow SOURCES calibrate/test_calibration_session.cpp
  LIBS fringe::calibrate fringe::io TIMEOUT 900)

# --- firmware: the sync controller's cross-compiled ELF, unmodified, in simavr -----------------
if(TARGET fringe_firmware)
  pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)
  pkg_check_modules(LIBELF REQUIRED IMPORTED_TARGET libelf)
  fringe_test(test_firmware_simavr LABEL integration SOURCES firmware/test_firmware_simavr.cpp
    LIBS PkgConfig::SIMAVR PkgConfig::LIBELF fringe::sync_protocol
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan-simavr.supp")
  if(TARGET test_firmware_simavr)
    target_compile_definitions(test_firmware_simavr PRIVATE FRINGE_FIRMWARE_ELF="${FRINGE_FIRMWARE_ELF}")
    add_dependencies(test_firmware_simavr fringe_firmware)
  endif()
endif()

# --- cli: the fringe command line, run as a user runs it --------------------------------------
fringe_test(test_args LABEL unit SOURCES cli/test_args.cpp ${PROJECT_SOURCE_DIR}/tools/fringe/args.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/tools/fringe)
fringe_test(test_cli LABEL integration SOURCES cli/test_cli.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json)
fringe_test(test_cli_live LABEL integration SOURCES cli/test_cli_live.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs opencv_videoio
  SLOW_CASES "CliLive.PatternsLive*")
fringe_test(test_cli_sync LABEL integration SOURCES cli/test_cli_sync.cpp NEEDS_FRINGE
  LIBS nlohmann_json::nlohmann_json)
fringe_test(test_recording LABEL integration SOURCES cli/test_recording.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json SLOW_CASES "Recording.KillNine*")
# Metric decoding and calibration through the command line: numerical, on rendered sessions.
fringe_test(test_cli_metric LABEL slow SOURCES cli/test_cli_metric.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json)
# Mesa's driver leaks at exit under LeakSanitizer (see test_preview): the live window's child
# process runs without the leak check.
fringe_test(test_cli_calibration LABEL slow SOURCES cli/test_cli_calibration.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

# --- realdata: the seed project's captures in ../shared/data/real -----------------------------
fringe_test(test_realdata LABEL realdata SOURCES realdata/test_realdata.cpp NEEDS_FRINGE
  LIBS fringe::io nlohmann_json::nlohmann_json)

# --- fuzz: each harness's corpus replayed through its entry point (tests/fuzz, scripts/fuzz) ---
foreach(harness mcap calibration mesh sync_protocol)
  fringe_test(test_fuzz_corpus_${harness} LABEL fuzz SOURCES fuzz/test_fuzz_corpus.cpp fuzz/fuzz_${harness}.cpp
    LIBS fringe::io fringe::sync)
  if(TARGET test_fuzz_corpus_${harness})
    target_compile_definitions(test_fuzz_corpus_${harness} PRIVATE
      FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${harness}")
  endif()
endforeach()

# --- vm: tests/vm/run-vm-tests boots Debian's kernel in qemu and runs these inside it against
# the kernel's own drivers; built here, never run on the host. One ctest case, label vm.
if(FRINGE_TEST_SET STREQUAL "all" AND TARGET fringe-sync-gadget)
  add_executable(test_vm_capture vm/test_vm_capture.cpp)
  target_link_libraries(test_vm_capture PRIVATE fringe_test_support fringe::build_settings fringe::capture
    fringe::io nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs GTest::gtest_main)
  add_executable(test_vm_sync vm/test_vm_sync.cpp)
  target_link_libraries(test_vm_sync PRIVATE fringe::sync fringe::build_settings GTest::gtest_main)
  target_compile_definitions(test_vm_sync PRIVATE FRINGE_SYNC_GADGET="$<TARGET_FILE:fringe-sync-gadget>"
    FRINGE_BINARY="$<TARGET_FILE:fringe>")
  add_dependencies(test_vm_sync fringe-sync-gadget fringe)
  add_dependencies(fringe_tests test_vm_capture test_vm_sync)
  add_test(NAME VmSuite.KernelDrivers
    COMMAND ${PROJECT_SOURCE_DIR}/tests/vm/run-vm-tests --build ${CMAKE_BINARY_DIR})
  set_tests_properties(VmSuite.KernelDrivers PROPERTIES LABELS vm TIMEOUT 900 RUN_SERIAL TRUE)
elseif(FRINGE_TEST_SET STREQUAL "all")
  message(STATUS "libgpiod not found: the VM suite (it runs the gadget controller) left out")
endif()
