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
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "args.h"
#include "commands.h"
#include "fringe/core/stop_signal.h"
#include "fringe/io/image_io.h"
#include "fringe/render/projector_window.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

// What `fringe project` shows and how; ranges in check().
struct ProjectOptions {
  render::ProjectorOptions projector;  // monitor, window, hold and sync patch
  std::optional<std::string> patterns_dir;
  std::optional<render::TestScreen> test_screen;  // shown instead of the patterns
  int flips = 0;                                  // stop after this many; 0: until stopped
  std::optional<std::string> flip_log;            // CSV of every flip
  std::vector<std::string> check() const;
};

std::vector<std::string> ProjectOptions::check() const {
  std::vector<std::string> problems;
  checkRange(problems, "projector-monitor", projector.monitor, 0, 64);
  checkRange(problems, "flips", flips, 0, 1 << 30);
  checkRange(problems, "hold", projector.hold, 1, 64);
  checkRange(problems, "sync-patch", projector.sync_patch, 0, 4096);
  return problems;
}

// An option whose absence means something: the typed text, whatever it is, goes to `field`.
std::function<Status(const std::string&)> storeText(std::optional<std::string>& field) {
  return [&field](const std::string& text) {
    field = text;
    return Status::ok();
  };
}

}  // namespace

int runProject(int argc, char** argv) {
  ArgParser p(
      "project", "--patterns DIR | --test-screen white|black|ramp|focus [options]",
      "Runs the projector loop alone: the patterns of DIR (image files, in name order) fullscreen\n"
      "on a monitor, one per vsync (or --hold N), cycling, with the flip time of each; prints the "
      "flip\n"
      "statistics (interval p50/p99, missed vsyncs, flips faster than the refresh: a display that\n"
      "does not throttle swaps). Test screens: white, black, a 16-band grey ramp (response\n"
      "calibration), a focus chart. Ctrl-C or Esc stops.");
  ProjectOptions o;
  render::ProjectorOptions& options = o.projector;
  p.bindWith("patterns", "DIR", "folder of pattern images (8-bit; all the same size)", "",
             storeText(o.patterns_dir));
  p.bindChoice<std::optional<render::TestScreen>>("test-screen", o.test_screen,
                                                  {{"white", render::TestScreen::kWhite},
                                                   {"black", render::TestScreen::kBlack},
                                                   {"ramp", render::TestScreen::kGreyRamp},
                                                   {"focus", render::TestScreen::kFocusChart}},
                                                  "show a test screen instead");
  p.bind("projector-monitor", options.monitor, "N", "monitor index (fringe monitors)");
  p.bindWith("windowed", "WxH", "a window of this size instead of fullscreen", "",
             [&options](const std::string& text) {
               auto size = parseSize(text);
               if (!size) return invalidArgument("--windowed: " + size.status().message());
               options.fullscreen = false;
               options.width = size->first;
               options.height = size->second;
               return Status::ok();
             });
  p.bind("flips", o.flips, "N", "stop after N flips (0: until stopped)");
  p.bind("hold", options.hold, "N",
         "show each pattern for N vsyncs (2: a camera at half the display rate)");
  p.bindWith("flip-log", "CSV", "write every flip: frame, pattern, time (ns, monotonic), missed",
             "", storeText(o.flip_log));
  p.bind("sync-patch", options.sync_patch, "PX",
         "a square of this side (0: none) in the top-left corner, white on even flips and black\n"
         "on odd ones, for a photodiode on a sync controller's input (HDMI projectors)");
  if (const auto code = parseCommandLine(p, "project", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("project", invalidArgument(joinProblems(problems)));
  std::vector<Image<uint8_t>> patterns;
  if (o.test_screen) {
    int w = options.width, h = options.height;
    if (options.fullscreen) {
      auto monitors = render::listMonitors();
      if (!monitors) return reportFailure("project", monitors.status());
      if (options.monitor >= int(monitors->size()))
        return reportFailure(
            "project", invalidArgument("there is no monitor " + std::to_string(options.monitor) +
                                       " (see fringe monitors)"));
      w = (*monitors)[std::size_t(options.monitor)].width;
      h = (*monitors)[std::size_t(options.monitor)].height;
    }
    patterns.push_back(render::testScreen(*o.test_screen, w, h));
  } else if (o.patterns_dir) {
    const std::string& dir = *o.patterns_dir;
    std::vector<std::string> files;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec))
      if (e.is_regular_file()) files.push_back(e.path().string());
    if (ec) return reportFailure("project", notFound("cannot read " + dir + ": " + ec.message()));
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      auto img = io::loadImage(f);
      if (!img) return reportFailure("project", img.status());
      if (img->bit_depth != 8)
        return reportFailure("project", badInput(f + " is not an 8-bit image"));
      patterns.push_back(std::move(img->luma8));
    }
    if (patterns.empty()) return reportFailure("project", badInput(dir + " holds no images"));
  } else {
    return reportFailure("project", invalidArgument("give --patterns DIR or --test-screen"));
  }
  std::FILE* flip_log = nullptr;
  if (o.flip_log) {
    flip_log = std::fopen(o.flip_log->c_str(), "w");
    if (!flip_log)
      return reportFailure("project",
                           ioError("cannot write " + *o.flip_log + ": " + std::strerror(errno)));
    std::fputs("frame,pattern,time_ns,missed\n", flip_log);
  }
  auto projector = render::ProjectorWindow::open(patterns, options);
  if (!projector) {
    if (flip_log) std::fclose(flip_log);
    return reportFailure("project", projector.status());
  }
  std::printf("project: %zu pattern%s at %dx%d, each for %d vsync%s (%.0f Hz)\n", patterns.size(),
              patterns.size() == 1 ? "" : "s", (*projector)->width(), (*projector)->height(),
              options.hold, options.hold == 1 ? "" : "s", (*projector)->stats().refresh_hz);
  StopSignals signals;  // Ctrl-C stops the projector after its current flip
  std::vector<double> intervals;
  intervals.reserve(1 << 16);
  MonotonicTime last{};
  bool any = false;
  const Status s = (*projector)->run(uint64_t(o.flips), [&](const render::Flip& f) {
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
    return reportFailure("project",
                         ioError("cannot finish " + *o.flip_log + ": " + std::strerror(errno)));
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
