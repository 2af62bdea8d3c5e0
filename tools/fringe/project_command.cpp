// `fringe project`: the projector loop on its own: patterns from a folder or a test screen,
// one per vsync.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "args.h"
#include "commands.h"
#include "fringe/core/stop_signal.h"
#include "fringe/io/image_io.h"
#include "fringe/render/projector_window.h"

namespace fringe::tools {

int runProject(int argc, char** argv) {
  ArgParser p(
      "project", "--patterns DIR | --test-screen white|black|ramp|focus [options]",
      "Runs the projector loop alone: the patterns of DIR (image files, in name order) fullscreen\n"
      "on a monitor, one per vsync (or --hold N), cycling, with the flip time of each; prints the "
      "flip\n"
      "statistics (interval p50/p99, missed vsyncs, flips faster than the refresh: a display that\n"
      "does not throttle swaps). Test screens: white, black, a 16-band grey ramp (response\n"
      "calibration), a focus chart. Ctrl-C or Esc stops.");
  p.option("patterns", "DIR", "folder of pattern images (8-bit; all the same size)");
  p.option("test-screen", "white|black|ramp|focus", "show a test screen instead");
  p.option("projector-monitor", "N", "monitor index (fringe monitors)", "0");
  p.option("windowed", "WxH", "a window of this size instead of fullscreen");
  p.option("flips", "N", "stop after N flips (0: until stopped)", "0");
  p.option("hold", "N", "show each pattern for N vsyncs (2: a camera at half the display rate)",
           "1");
  p.option("flip-log", "CSV", "write every flip: frame, pattern, time (ns, monotonic), missed");
  p.option("sync-patch", "PX",
           "a square of this side in the top-left corner, white on even flips and black on odd\n"
           "ones, for a photodiode on a sync controller's input (HDMI projectors)",
           "0 (none)");
  if (const auto code = parseCommandLine(p, "project", argc, argv, false)) return *code;
  auto monitor = p.getInt("projector-monitor", 0, 0, 64);
  auto flips = p.getInt("flips", 0, 0, 1 << 30);
  auto hold = p.getInt("hold", 1, 1, 64);
  auto patch = p.getInt("sync-patch", 0, 0, 4096);
  for (const Status* s : {&monitor.status(), &flips.status(), &hold.status(), &patch.status()}) {
    if (!s->isOk()) return reportFailure("project", *s);
  }
  render::ProjectorOptions options;
  options.monitor = *monitor;
  options.hold = *hold;
  options.sync_patch = *patch;
  if (p.has("windowed")) {
    auto size = parseSize(*p.get("windowed"));
    if (!size) return reportFailure("project", size.status());
    options.fullscreen = false;
    options.width = size->first;
    options.height = size->second;
  }
  std::vector<Image<uint8_t>> patterns;
  if (p.has("test-screen")) {
    auto kind = p.getChoice("test-screen", "white", {"white", "black", "ramp", "focus"});
    if (!kind) return reportFailure("project", kind.status());
    int w = options.width, h = options.height;
    if (options.fullscreen) {
      auto monitors = render::listMonitors();
      if (!monitors) return reportFailure("project", monitors.status());
      if (*monitor >= int(monitors->size()))
        return reportFailure("project",
                             invalidArgument("there is no monitor " + std::to_string(*monitor) +
                                             " (see fringe monitors)"));
      w = (*monitors)[std::size_t(*monitor)].width;
      h = (*monitors)[std::size_t(*monitor)].height;
    }
    const render::TestScreen screen = *kind == "white"   ? render::TestScreen::kWhite
                                      : *kind == "black" ? render::TestScreen::kBlack
                                      : *kind == "ramp"  ? render::TestScreen::kGreyRamp
                                                         : render::TestScreen::kFocusChart;
    patterns.push_back(render::testScreen(screen, w, h));
  } else if (p.has("patterns")) {
    std::vector<std::string> files;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(*p.get("patterns"), ec))
      if (e.is_regular_file()) files.push_back(e.path().string());
    if (ec)
      return reportFailure("project",
                           notFound("cannot read " + *p.get("patterns") + ": " + ec.message()));
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      auto img = io::loadImage(f);
      if (!img) return reportFailure("project", img.status());
      if (img->bit_depth != 8)
        return reportFailure("project", badInput(f + " is not an 8-bit image"));
      patterns.push_back(std::move(img->luma8));
    }
    if (patterns.empty())
      return reportFailure("project", badInput(*p.get("patterns") + " holds no images"));
  } else {
    return reportFailure("project", invalidArgument("give --patterns DIR or --test-screen"));
  }
  std::FILE* flip_log = nullptr;
  if (p.has("flip-log")) {
    flip_log = std::fopen(p.get("flip-log")->c_str(), "w");
    if (!flip_log)
      return reportFailure(
          "project", ioError("cannot write " + *p.get("flip-log") + ": " + std::strerror(errno)));
    std::fputs("frame,pattern,time_ns,missed\n", flip_log);
  }
  auto projector = render::ProjectorWindow::open(patterns, options);
  if (!projector) {
    if (flip_log) std::fclose(flip_log);
    return reportFailure("project", projector.status());
  }
  std::printf("project: %zu pattern%s at %dx%d, each for %d vsync%s (%.0f Hz)\n", patterns.size(),
              patterns.size() == 1 ? "" : "s", (*projector)->width(), (*projector)->height(), *hold,
              *hold == 1 ? "" : "s", (*projector)->stats().refresh_hz);
  StopSignals signals;  // Ctrl-C stops the projector after its current flip
  std::vector<double> intervals;
  intervals.reserve(1 << 16);
  MonotonicTime last{};
  bool any = false;
  const Status s = (*projector)->run(uint64_t(*flips), [&](const render::Flip& f) {
    if (any && intervals.size() < intervals.capacity())
      intervals.push_back(std::chrono::duration<double, std::milli>(f.time - last).count());
    last = f.time;
    any = true;
    if (flip_log)
      std::fprintf(flip_log, "%llu,%d,%lld,%d\n", static_cast<unsigned long long>(f.frame),
                   f.pattern, static_cast<long long>(f.time.time_since_epoch().count()),
                   f.missed ? 1 : 0);
    if (signals.stopRequested()) (*projector)->stop();
  });
  if (flip_log && std::fclose(flip_log) != 0)
    return reportFailure(
        "project", ioError("cannot finish " + *p.get("flip-log") + ": " + std::strerror(errno)));
  if (!s.isOk()) return reportFailure("project", s);
  const auto& st = (*projector)->stats();
  std::sort(intervals.begin(), intervals.end());
  const double p50 = intervals.empty() ? 0 : intervals[intervals.size() / 2];
  const double p99 = intervals.empty() ? 0 : intervals[intervals.size() * 99 / 100];
  std::printf(
      "project: %llu flips; interval p50 %.2f ms p99 %.2f ms; %llu missed vsyncs; %llu flips "
      "faster than "
      "the refresh%s\n",
      static_cast<unsigned long long>(st.flips), p50, p99,
      static_cast<unsigned long long>(st.missed_vsyncs),
      static_cast<unsigned long long>(st.early_flips),
      st.early_flips * 2 > st.flips ? " (this display does not wait for vsync: no real sync here)"
                                    : "");
  return signals.stopRequested() ? 130 : 0;
}

}  // namespace fringe::tools
