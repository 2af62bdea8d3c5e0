// The fringe command line: one table of commands, which both dispatches and writes
// `fringe --help`.
#include <csignal>
#include <cstdio>
#include <cstring>

#include "command_table.h"

namespace {

using fringe::tools::Command;

const Command kCommands[] = {
    {"demo", "the virtual rig as a live 60 fps camera -> real-time depth video -> an MCAP take",
     fringe::tools::runDemo},
    {"run", "recorded fringe frames (images, video, a recording) through the same pipeline",
     fringe::tools::runRun},
    {"record", "depth video into an MCAP recording (the virtual rig, or --source)",
     fringe::tools::runRecord},
    {"play", "a recording's depth video through the sinks again, at its own pace",
     fringe::tools::runPlay},
    {"view", "a recording (looping), a PLY cloud or an OBJ mesh in the preview window",
     fringe::tools::runView},
    {"info", "what a recording (MCAP) holds: frames, gaps, drops, stop reason",
     fringe::tools::runInfo},
    {"project", "the projector loop alone: patterns (or a test screen) fullscreen, one per vsync",
     fringe::tools::runProject},
    {"monitors", "the monitors a projector window can use", fringe::tools::runMonitors},
    {"cameras", "the V4L2 cameras: formats, sizes, frame rates, controls",
     fringe::tools::runCameras},
    {"sync", "the USB sync controller: `fringe sync status`, `fringe sync test`",
     fringe::tools::runSync},
    {"recover", "rebuild a recording that was not closed (crash, kill, full disk)",
     fringe::tools::runRecover},
    {"export", "a recording's depth frames as EXR, 16-bit PNG, PLY or OBJ files",
     fringe::tools::runExport},
    {"decode",
     "fringe images -> point cloud, mesh, depth and phase maps, report (uncalibrated seed model, "
     "or metric with --calib)",
     fringe::tools::runDecode},
    {"patterns", "write the fringe patterns to project (three-phase, or an absolute set)",
     fringe::tools::runPatterns},
    {"simulate", "render pattern captures on the virtual rig, with ground truth",
     fringe::tools::runSimulate},
    {"calibrate",
     "measure the rig: `fringe calibrate response` (projector gamma), `fringe calibrate latency` "
     "(display-to-camera latency for software sync), `fringe calibrate "
     "board|camera|projector|system|check` (the geometry: print a board, calibrate the lenses "
     "and the pose, check a scan)",
     fringe::tools::runCalibrate},
    {"bench",
     "benchmarks: `fringe bench decode [--calib]`, `fringe bench pipeline`, `fringe bench "
     "record`, `fringe bench preview`, `fringe bench capture`, `fringe bench sync`, `fringe "
     "bench calibrate`, `fringe bench startup`",
     fringe::tools::runBench},
};

constexpr const char* kHeader =
    "Fringe — real-time structured-light 3D capture.\n"
    "\n"
    "Usage: fringe <command> [options]     (fringe <command> --help for its options)\n"
    "\n"
    "Commands:\n";
constexpr const char* kFooter =
    "\n"
    "Environment:\n"
    "  FRINGE_LOG=decode=debug,...   log levels per category (core capture sync decode io render "
    "tool)\n"
    "  FRINGE_SIMD=avx2              restrict the SIMD kernels to one target (see fringe bench)\n"
    "  FRINGE_CODECS_PLUGIN=FILE     OpenCV's image codecs plugin, when not where the build put "
    "it\n"
    "\n"
    "Exit codes: 0 success, 2 usage or bad input, 1 runtime failure.\n";

}  // namespace

int main(int argc, char** argv) {
  // Past a file-size limit, write() should fail with EFBIG (reported like a full disk) rather
  // than kill the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  if (argc >= 2 && std::strcmp(argv[1], "--version") == 0) {
    std::puts("fringe 0.1.0");
    return 0;
  }
  const fringe::tools::CommandTable table{"fringe", kHeader, kFooter, "command", kCommands};
  return fringe::tools::dispatch(table, argc - 1, argv + 1);
}
