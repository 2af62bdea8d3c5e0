# tools/: the fringe executable — one file per command in fringe/, the benchmarks and their
# baselines in bench/. Everything a command does beyond reading its options and printing lives
# in a library (pipeline/, calibrate/, capture/, ...).
add_library(fringe_bench STATIC
  bench/seed_baseline.cpp
  $<IF:$<BOOL:${FRINGE_HAVE_OPENCV_CONTRIB}>,bench/opencv_baseline.cpp,bench/opencv_baseline_absent.cpp>
)
target_link_libraries(fringe_bench
  PUBLIC fringe::core
  PRIVATE fringe::build_settings opencv_core
    $<$<BOOL:${FRINGE_HAVE_OPENCV_CONTRIB}>:opencv_structured_light opencv_phase_unwrapping>)

# The commands, one file each (fringe/NAME_command.cpp; calibrate's subcommands calibrate_*.cpp),
# the option helpers several commands share (*_options.cpp), and the benchmarks (bench/).
add_library(fringe_cli STATIC
  fringe/args.cpp
  fringe/command_table.cpp
  fringe/preview_options.cpp
  fringe/camera_options.cpp
  fringe/sync_options.cpp
  fringe/live_options.cpp
  fringe/metric_options.cpp
  fringe/recording_summary.cpp
  fringe/decode_command.cpp
  fringe/patterns_command.cpp
  fringe/simulate_command.cpp
  fringe/demo_command.cpp
  fringe/run_command.cpp
  fringe/record_command.cpp
  fringe/play_command.cpp
  fringe/view_command.cpp
  fringe/info_command.cpp
  fringe/export_command.cpp
  fringe/recover_command.cpp
  fringe/cameras_command.cpp
  fringe/monitors_command.cpp
  fringe/project_command.cpp
  fringe/sync_command.cpp
  fringe/calibrate_command.cpp
  fringe/calibrate_latency.cpp
  fringe/calibrate_check.cpp
  fringe/calibrate_geometry.cpp
  fringe/calibrate_interactive.cpp
  bench/bench_support.cpp
  bench/bench_decode.cpp
  bench/bench_pipeline.cpp
  bench/bench_preview.cpp
  bench/bench_capture.cpp
  bench/bench_sync.cpp
  bench/bench_calibration.cpp
  bench/bench_startup.cpp
)
target_include_directories(fringe_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fringe)
target_link_libraries(fringe_cli
  PUBLIC fringe::core fringe::decode fringe::io fringe::capture fringe::sync fringe::render
    fringe::pipeline fringe::calibrate
  PRIVATE fringe_bench fringe::io_codecs opencv_core opencv_imgproc opencv_calib3d
    nlohmann_json::nlohmann_json)

add_executable(fringe fringe/main.cpp bench/allocation_counter.cpp)
target_link_libraries(fringe PRIVATE fringe_cli)
