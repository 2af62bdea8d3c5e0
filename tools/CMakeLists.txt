# The fringe executable: subcommands in fringe/, benchmarks and their baselines in bench/.
add_library(fringe_bench STATIC
  bench/seed_baseline.cpp
  bench/opencv_baseline.cpp
)
target_link_libraries(fringe_bench
  PUBLIC fringe::core
  PRIVATE fringe::build_settings opencv_core opencv_structured_light opencv_phase_unwrapping)

# The real-time pipeline: the stages of capture/, decode/ and io/ wired into threads.
add_library(fringe_pipeline STATIC pipeline/pipeline.cpp pipeline/recording_source.cpp
  pipeline/timeline_assigner.cpp pipeline/hardware_flips.cpp)
target_include_directories(fringe_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pipeline)
target_link_libraries(fringe_pipeline PUBLIC fringe::core fringe::decode fringe::io fringe::capture fringe::sync PRIVATE fringe::build_settings)

# Calibration: boards, lens and stereo fits with their diagnostics, projector correspondences
# (local homographies, inverse camera), session folders, rendered sessions for the tests.
add_library(fringe_calibration STATIC calibration/board.cpp calibration/lens_calibration.cpp
  calibration/projector_corners.cpp calibration/session.cpp calibration/virtual_session.cpp
  calibration/plane_check.cpp)
target_include_directories(fringe_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/calibration)
target_link_libraries(fringe_calibration
  PUBLIC fringe::core fringe::decode fringe::capture opencv_core
  PRIVATE fringe::io fringe::build_settings opencv_imgproc opencv_calib3d opencv_aruco nlohmann_json::nlohmann_json)

add_library(fringe_cli STATIC
  fringe/args.cpp
  fringe/decode_command.cpp
  fringe/patterns_command.cpp
  fringe/demo_command.cpp
  fringe/metric_commands.cpp
  fringe/calibrate_command.cpp
  fringe/live_commands.cpp
  fringe/recording_commands.cpp
  fringe/play_command.cpp
  fringe/preview_options.cpp
  fringe/camera_commands.cpp
  fringe/render_commands.cpp
  fringe/sync_commands.cpp
  fringe/sync_options.cpp
  fringe/latency_command.cpp
  fringe/geometry_calibration.cpp
  fringe/interactive_calibration.cpp
  bench/bench_command.cpp
  bench/bench_sync.cpp
  bench/bench_calibration.cpp
  bench/bench_startup.cpp
)
target_include_directories(fringe_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fringe)
target_link_libraries(fringe_cli
  PUBLIC fringe::core fringe::decode fringe::io fringe::capture fringe::sync fringe::render fringe_pipeline
    fringe_calibration
  PRIVATE fringe_bench opencv_core opencv_imgproc opencv_calib3d nlohmann_json::nlohmann_json)

add_executable(fringe fringe/main.cpp bench/allocation_counter.cpp)
target_link_libraries(fringe PRIVATE fringe_cli)

# The Linux USB-gadget sync controller (FunctionFS + GPIO lines), a program of its own: it runs
# on the controller board, not beside fringe.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
add_executable(fringe-sync-gadget sync_gadget/fringe_sync_gadget.cpp)
target_link_libraries(fringe-sync-gadget PRIVATE fringe::sync_protocol PkgConfig::GPIOD
  Threads::Threads fringe::build_settings)
