// `fringe record`: the live pipeline (the virtual rig, or --source) with the recorder as its sink.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "args.h"
#include "commands.h"
#include "fringe/core/clock.h"
#include "fringe/core/stop_signal.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/io/depth_recorder.h"
#include "fringe/io/depth_sequence_writer.h"
#include "fringe/io/mcap.h"
#include "fringe/io/model_file.h"
#include "fringe/io/recording.h"
#include "fringe/render/preview_window.h"
#include "fringe/render/view_math.h"
#include "preview_options.h"

namespace fringe::tools {

int runRecord(int argc, char** argv) {
  if (argc < 1 || argv[0][0] == '-') {
    const bool help =
        argc >= 1 && (std::strcmp(argv[0], "--help") == 0 || std::strcmp(argv[0], "-h") == 0);
    std::fprintf(
        help ? stdout : stderr,
        "Usage: fringe record FILE [--source images:DIR|video:FILE|recording:FILE --calib F] "
        "[options]\n"
        "\n"
        "Records depth video into FILE (MCAP): the live pipeline with the recorder as its sink.\n"
        "Without --source it records the virtual rig (fringe demo); with one, fringe run. Every\n"
        "option of those commands applies, including --record-raw, --record-points, "
        "--record-depth,\n"
        "--record-compression, --record-segment-mb/-s and --record-memory-mb; summary.json goes\n"
        "next to FILE (or into -o DIR). See fringe demo --help and fringe run --help.\n");
    return help ? 0 : 2;
  }
  const std::string file = argv[0];
  bool has_source = false, has_output = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    has_source = has_source || a == "--source" || a.rfind("--source=", 0) == 0;
    has_output = has_output || a == "-o" || a == "--output" || a.rfind("--output=", 0) == 0;
  }
  std::vector<std::string> args(argv + 1, argv + argc);
  args.insert(args.end(), {"--record", file, "--no-write"});
  if (!has_output) {
    const std::filesystem::path parent = std::filesystem::path(file).parent_path();
    args.insert(args.end(), {"-o", parent.empty() ? std::string(".") : parent.string()});
  }
  std::vector<char*> forwarded;
  for (std::string& a : args) forwarded.push_back(a.data());
  return has_source ? runRun(int(forwarded.size()), forwarded.data())
                    : runDemo(int(forwarded.size()), forwarded.data());
}

}  // namespace fringe::tools
