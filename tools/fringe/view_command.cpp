// `fringe view`: a recording (looping), a PLY cloud or an OBJ mesh in the preview window.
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

namespace {

// MCAP files start with these eight bytes (the spec's magic); anything else is a model file.
bool startsLikeMcap(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[8] = {};
  const bool mcap = std::fread(magic, 1, 8, f) == 8 && std::memcmp(magic, "\x89MCAP0\r\n", 8) == 0;
  std::fclose(f);
  return mcap;
}

// `fringe view FILE.ply|obj`'s --size.
struct WindowSize {
  int width = 1280, height = 800;
  std::string text() const { return std::to_string(width) + "x" + std::to_string(height); }
  std::vector<std::string> check() const {
    if (width >= 16 && height >= 16 && width <= 8192 && height <= 8192) return {};
    return {"--size takes WxH, 16 to 8192 each (got \"" + text() + "\")"};
  }
};

// `fringe view FILE.ply|obj`: the model in the preview until the window closes or Ctrl-C;
// --screenshot alone renders it once off-screen and exits.
int runViewModel(int argc, char** argv) {
  ArgParser p("view", "FILE.ply|FILE.obj [options]",
              "Shows a point cloud or mesh (PLY: ascii or binary; OBJ, with its texture) in the "
              "preview window.\nFringe's own clouds are in camera coordinates and first appear as "
              "the camera saw them;\nother models are centred in view. Units are the file's.");
  PreviewChoice preview_choice;
  addPreviewOptions(p, preview_choice);
  WindowSize size;
  p.bindWith("size", "WxH", "window size", size.text(), [&size](const std::string& text) {
    auto parsed = parseSize(text);
    if (!parsed) return invalidArgument("--size: " + parsed.status().message());
    size.width = parsed->first;
    size.height = parsed->second;
    return Status::ok();
  });
  if (const auto code = parseCommandLine(p, "view", argc, argv, true)) return *code;
  if (p.positionals().size() != 1) return reportFailure("view", invalidArgument("give one file"));
  if (auto problems = size.check(); !problems.empty())
    return reportFailure("view", invalidArgument(joinProblems(problems)));
  const int width = size.width, height = size.height;
  const std::string path = p.positionals()[0];
  auto model = io::readModel(path);
  if (!model) return reportFailure("view", model.status());
  const render::ModelFraming framing = render::frameModel(model->positions, width, height);
  if (preview_choice.off)
    return reportFailure("view",
                         invalidArgument("fringe view needs its window (drop --no-preview)"));
  auto preview = openPreview(preview_choice, framing.lens, framing.z_min, framing.z_max,
                             "Fringe view: " + path);
  if (!preview) return reportFailure("view", preview.status());
  if (!*preview)
    return reportFailure("view", ioError("no display to open the window on (set DISPLAY, or "
                                         "give --screenshot PNG to render off-screen)"));
  char line[256];
  std::snprintf(line, sizeof(line), "%s: %zu points, %zu triangles%s", path.c_str(),
                model->positions.size(), model->triangles.size(),
                model->colours.empty() ? ", no colours" : "");
  std::vector<std::string> hud = {line};
  if (!model->note.empty()) hud.push_back(model->note);
  std::printf("view: %s\n", line);
  if (!model->note.empty()) std::printf("view: %s\n", model->note.c_str());
  (*preview)->showModel(std::make_shared<const io::Model>(std::move(model.value())), framing);
  int caught = 0;
  if (preview_choice.force || preview_choice.screenshot.empty()) {
    StopSignals signals;
    while (!signals.stopRequested() && !(*preview)->closeRequested()) {
      (*preview)->show(decode::SharedDepthFrame(), hud);
      std::this_thread::sleep_for(std::chrono::milliseconds(16));
    }
    caught = signals.caught();
  } else {
    (*preview)->show(decode::SharedDepthFrame(), hud);
  }
  if (Status s = saveScreenshot(preview_choice, preview->get()); !s.isOk())
    return reportFailure("view", s);
  if (!preview_choice.screenshot.empty())
    std::printf("view: screenshot %s\n", preview_choice.screenshot.c_str());
  return caught > 0 ? 128 + caught : 0;
}

}  // namespace

int runView(int argc, char** argv) {
  if (argc < 1 || (argv[0][0] == '-' && std::strcmp(argv[0], "--help") != 0 &&
                   std::strcmp(argv[0], "-h") != 0)) {
    std::fprintf(stderr, "Usage: fringe view FILE.mcap|FILE.ply|FILE.obj [options]\n");
    return 2;
  }
  if (std::strcmp(argv[0], "--help") == 0 || std::strcmp(argv[0], "-h") == 0) {
    std::printf(
        "Usage: fringe view FILE.mcap|FILE.ply|FILE.obj [options]\n\n"
        "A recording: its depth video in the preview window, looping until the window is "
        "closed\n(fringe play --preview --loop; play's options apply).\n"
        "A PLY or OBJ file: the cloud or mesh in the preview (fringe view FILE.ply --help).\n");
    return 0;
  }
  if (!startsLikeMcap(argv[0])) return runViewModel(argc, argv);
  std::vector<std::string> args(argv, argv + argc);
  args.insert(args.end(), {"--preview", "--loop", "--quiet"});
  std::vector<char*> forwarded;
  for (std::string& a : args) forwarded.push_back(a.data());
  return runPlay(int(forwarded.size()), forwarded.data());
}

}  // namespace fringe::tools
