// The fringe command line: dispatches to the subcommands.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#include "commands.h"

namespace {

constexpr const char* kUsage =
    "Fringe — real-time structured-light 3D capture.\n"
    "\n"
    "Usage: fringe <command> [options]     (fringe <command> --help for its options)\n"
    "\n"
    "Commands:\n"
    "  demo       the virtual rig as a live 60 fps camera -> real-time depth video -> disk\n"
    "  run        recorded fringe frames (images, video, a recording) through the same pipeline\n"
    "  record     depth video into an MCAP recording (the virtual rig, or --source)\n"
    "  play       a recording's depth video through the sinks again, at its own pace\n"
    "  view       a recording (looping), a PLY cloud or an OBJ mesh in the preview window\n"
    "  info       what a recording (MCAP) holds: frames, gaps, drops, stop reason\n"
    "  project    the projector loop alone: patterns (or a test screen) fullscreen, one per vsync\n"
    "  monitors   the monitors a projector window can use\n"
    "  cameras    the V4L2 cameras: formats, sizes, frame rates, controls\n"
    "  sync       the USB sync controller: `fringe sync status`, `fringe sync test`\n"
    "  recover    rebuild a recording that was not closed (crash, kill, full disk)\n"
    "  export     a recording's depth frames as EXR, 16-bit PNG, PLY or OBJ files\n"
    "  decode     fringe images -> point cloud, mesh, depth and phase maps, report\n"
    "             (uncalibrated seed model, or metric with --calib)\n"
    "  patterns   write the fringe patterns to project (three-phase, or an absolute set)\n"
    "  simulate   render pattern captures on the virtual rig, with ground truth\n"
    "  calibrate  measure the rig: `fringe calibrate response` (projector gamma),\n"
    "             `fringe calibrate latency` (display-to-camera latency for software sync),\n"
    "             `fringe calibrate board|camera|projector|system|check` (the geometry:\n"
    "             print a board, calibrate the lenses and the pose, check a scan)\n"
    "  bench      benchmarks: `fringe bench decode [--calib]`, `fringe bench pipeline`,\n"
    "             `fringe bench record`, `fringe bench preview`, `fringe bench capture`,\n"
    "             `fringe bench sync`, `fringe bench calibrate`, `fringe bench startup`\n"
    "\n"
    "Environment:\n"
    "  FRINGE_LOG=decode=debug,...   log levels per category (core capture sync decode io render tool)\n"
    "  FRINGE_SIMD=avx2              restrict the SIMD kernels to one target (see fringe bench)\n"
    "  FRINGE_CODECS_PLUGIN=FILE     OpenCV's image codecs plugin, when not where the build put it\n"
    "\n"
    "Exit codes: 0 success, 2 usage or bad input, 1 runtime failure.\n";

}  // namespace

int main(int argc, char** argv) {
  // Past a file-size limit, write() should fail with EFBIG (reported like a full disk) rather
  // than kill the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (command == "--version") {
    std::puts("fringe 0.1.0");
    return 0;
  }
  if (command == "decode") return fringe::tools::runDecode(argc - 2, argv + 2);
  if (command == "patterns") return fringe::tools::runPatterns(argc - 2, argv + 2);
  if (command == "demo") return fringe::tools::runDemo(argc - 2, argv + 2);
  if (command == "run") return fringe::tools::runRun(argc - 2, argv + 2);
  if (command == "info") return fringe::tools::runInfo(argc - 2, argv + 2);
  if (command == "recover") return fringe::tools::runRecover(argc - 2, argv + 2);
  if (command == "export") return fringe::tools::runExport(argc - 2, argv + 2);
  if (command == "play") return fringe::tools::runPlay(argc - 2, argv + 2);
  if (command == "view") return fringe::tools::runView(argc - 2, argv + 2);
  if (command == "record") return fringe::tools::runRecord(argc - 2, argv + 2);
  if (command == "cameras") return fringe::tools::runCameras(argc - 2, argv + 2);
  if (command == "monitors") return fringe::tools::runMonitors(argc - 2, argv + 2);
  if (command == "project") return fringe::tools::runProject(argc - 2, argv + 2);
  if (command == "simulate") return fringe::tools::runSimulate(argc - 2, argv + 2);
  if (command == "calibrate") return fringe::tools::runCalibrate(argc - 2, argv + 2);
  if (command == "sync") return fringe::tools::runSync(argc - 2, argv + 2);
  if (command == "bench") return fringe::tools::runBench(argc - 2, argv + 2);
  std::fprintf(stderr, "fringe: unknown command '%s' (see fringe --help)\n", command.c_str());
  return 2;
}
