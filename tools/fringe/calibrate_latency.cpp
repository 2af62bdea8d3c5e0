// `fringe calibrate latency`: the display-to-camera latency that software sync needs (fringe
// run/demo --sync software --sync-latency-ms), measured by flashing the projector black and
// white while the camera runs free (sync/latency.h). On a real rig: the projector window on a
// monitor and a live camera; with --virtual: the free-running virtual rig, whose latency is
// known (the measurement checks itself against it).
#include <atomic>
#include <cmath>
#include <cstdio>
#include <thread>

#include "args.h"
#include "camera_options.h"
#include "commands.h"
#include "fringe/capture/free_run_rig.h"
#include "fringe/decode/calibration.h"
#include "fringe/render/projector_window.h"
#include "fringe/sync/exposure_guidance.h"
#include "fringe/sync/latency.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

constexpr const char* kLatencyScene = "head at=0,0,800";

// Mean grey level of the middle half of the frame (the projected screen's likely place).
double brightness(const Frame& f) {
  const int w = f.width(), h = f.height();
  double sum = 0;
  std::size_t n = 0;
  for (int y = h / 4; y < 3 * h / 4; ++y) {
    for (int x = w / 4; x < 3 * w / 4; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
      sum += f.info.bit_depth == 8 ? double(f.pixels8.data()[i])
                                   : double(f.pixels16.data()[i]) / 257.0;
      ++n;
    }
  }
  return n ? sum / double(n) : 0.0;
}

void report(const sync::LatencyEstimate& e, const sync::ExposurePlan& plan) {
  std::printf(
      "calibrate latency: display-to-camera latency %.2f ms (spread %.2f ms over %d flash edges "
      "seen across an exposure, of %d), fit residual %.3f of the flash contrast; camera black "
      "%.1f, "
      "white %.1f\n",
      e.latency_s * 1e3, e.spread_s * 1e3, e.edges_measured, e.edges, e.rms_residual, e.black,
      e.white);
  std::printf("calibrate latency: use --sync-latency-ms %.2f with --sync software\n",
              e.latency_s * 1e3);
  const sync::ExposureAdvice advice = sync::adviseExposure(plan);
  for (const auto& n : advice.notes) std::printf("calibrate latency: exposure: %s\n", n.c_str());
  for (const auto& w : advice.warnings) std::printf("calibrate latency: WARNING: %s\n", w.c_str());
}

// `fringe calibrate latency`'s options. The virtual rig's (latency_ms, fps, display_hz) are
// checked only with --virtual, the projector's monitor only without.
struct LatencyCommandOptions {
  bool virtual_rig = false;
  int monitor = 0;
  bool windowed = false;
  double exposure_ms = 4.0;  // the camera's; set it on the camera too
  double seconds = 6.0;      // how long to flash
  int flash_flips = 10;      // vsyncs each black and each white screen lasts
  double latency_ms = 30.0;  // the virtual rig's true latency
  double fps = 59.0;         // the virtual camera's: a little off the display's
  double display_hz = 60.0;
  CameraOptions camera;
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "exposure-ms", exposure_ms, 0.01, 1000.0);
    checkRange(problems, "seconds", seconds, 0.5, 600.0);
    checkRange(problems, "flash-flips", flash_flips, 2, 600);
    if (virtual_rig) {
      checkRange(problems, "latency-ms", latency_ms, 0.0, 240.0);
      checkRange(problems, "fps", fps, 1.0, 1000.0);
      checkRange(problems, "display-hz", display_hz, 1.0, 1000.0);
    } else {
      checkRange(problems, "monitor", monitor, 0, 64);
      if (!camera.camera.empty())
        for (auto& problem : camera.check()) problems.push_back(std::move(problem));
    }
    return problems;
  }
};

}  // namespace

int runLatency(int argc, char** argv) {
  LatencyCommandOptions o;
  ArgParser p("calibrate latency", "--virtual [options] | --camera v4l2:PATH --monitor N [options]",
              "Measures the display-to-camera latency for software sync: the projector flashes\n"
              "black and white (--flash-flips vsyncs each) while the camera runs free; every\n"
              "frame's brightness against the flash timeline gives the delay between a flip and\n"
              "the camera seeing it, on the camera's own timestamps. Run the camera at a rate a\n"
              "little off the display's so that some exposures straddle each flash edge.");
  p.bindFlag("virtual", o.virtual_rig,
             "measure the free-running virtual rig instead of real hardware");
  p.bind("monitor", o.monitor, "N", "the projector's monitor (fringe monitors)");
  p.bindFlag("windowed", o.windowed, "a window instead of fullscreen (set-up on a desktop)");
  p.bind("exposure-ms", o.exposure_ms, "MS", "the camera's exposure (set it on the camera too)");
  p.bind("seconds", o.seconds, "S", "how long to flash");
  p.bind("flash-flips", o.flash_flips, "N", "vsyncs each black and each white screen lasts");
  p.bind("latency-ms", o.latency_ms, "MS", "virtual: the rig's true latency");
  p.bind("fps", o.fps, "RATE", "virtual: camera frame rate");
  p.bind("display-hz", o.display_hz, "HZ", "virtual: projector refresh");
  addCameraOptions(p, o.camera);
  if (const auto code = parseCommandLine(p, "calibrate latency", argc, argv, false)) return *code;
  if (Status s = applyCameraConfig(p); !s.isOk()) return reportFailure("calibrate latency", s);
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("calibrate latency", invalidArgument(joinProblems(problems)));
  if (o.virtual_rig == !o.camera.camera.empty()) {
    return reportFailure(
        "calibrate latency",
        invalidArgument("give --virtual, or --camera with the projector's --monitor"));
  }
  std::vector<sync::FlashFrame> frames;
  std::vector<sync::FlashFlip> flips;
  sync::LatencyOptions lo;
  lo.exposure_s = o.exposure_ms * 1e-3;
  sync::ExposurePlan plan;
  plan.exposure_s = lo.exposure_s;
  if (o.virtual_rig) {
    const decode::RigCalibration rig = decode::defaultVirtualRig(320, 240);
    std::vector<Image<float>> screens;
    screens.emplace_back(rig.projector.width, rig.projector.height);
    screens.emplace_back(rig.projector.width, rig.projector.height);
    screens[0].fill(0.0f);
    screens[1].fill(1.0f);
    capture::FreeRunOptions fr;
    fr.display_hz = o.display_hz;
    fr.camera_fps = o.fps;
    fr.exposure_s = lo.exposure_s;
    fr.latency_s = o.latency_ms * 1e-3;
    fr.camera_phase_s = 0.0;
    fr.loop_frames = 1;
    fr.paced = false;
    fr.frame_limit = uint64_t(o.seconds * o.fps);
    for (int i = 0; i < o.flash_flips; ++i) fr.program.push_back(0);
    for (int i = 0; i < o.flash_flips; ++i) fr.program.push_back(1);
    capture::PhotometricOptions ph;
    ph.exposure = 0.6;
    auto made = capture::FreeRunRig::create(rig, capture::parseSceneSpec(kLatencyScene).value(), ph,
                                            std::move(screens), fr,
                                            [&](uint64_t, int pattern, MonotonicTime t, bool) {
                                              flips.push_back({t, pattern == 1});
                                            });
    if (!made) return reportFailure("calibrate latency", made.status());
    Frame frame = makeFrame(rig.camera.width, rig.camera.height, 8);
    for (;;) {
      auto got = (*made)->read(frame);
      if (!got) return reportFailure("calibrate latency", got.status());
      if (*got != capture::ReadOutcome::kFrame) break;
      frames.push_back({frame.info.timestamp, brightness(frame)});
    }
    plan.display_hz = o.display_hz;
    plan.camera_fps = o.fps;
    auto estimate = sync::estimateLatency(frames, flips, lo);
    if (!estimate) return reportFailure("calibrate latency", estimate.status());
    report(*estimate, plan);
    std::printf(
        "calibrate latency: the virtual rig's true latency is %.2f ms: measured %+.3f ms off\n",
        o.latency_ms, (estimate->latency_s - o.latency_ms * 1e-3) * 1e3);
    return 0;
  }

  // Real hardware: the flashes on the projector's monitor, the camera in a thread of its own.
  auto camera = openCamera(o.camera, 1, 0);
  if (!camera) return reportFailure("calibrate latency", camera.status());
  auto monitors = render::listMonitors();
  if (!monitors) return reportFailure("calibrate latency", monitors.status());
  if (o.monitor >= int(monitors->size())) {
    return reportFailure("calibrate latency",
                         invalidArgument("there is no monitor " + std::to_string(o.monitor) +
                                         " (fringe monitors lists them)"));
  }
  const auto& m = (*monitors)[std::size_t(o.monitor)];
  render::ProjectorOptions po;
  po.monitor = o.monitor;
  po.fullscreen = !o.windowed;
  po.hold = o.flash_flips;
  std::vector<Image<uint8_t>> screens;
  screens.push_back(render::testScreen(render::TestScreen::kBlack, m.width, m.height));
  screens.push_back(render::testScreen(render::TestScreen::kWhite, m.width, m.height));
  auto window = render::ProjectorWindow::open(screens, po);
  if (!window) return reportFailure("calibrate latency", window.status());
  const capture::SourceFormat format = (*camera)->format();
  std::atomic<bool> done{false};
  Status camera_error = Status::ok();
  std::thread reader([&] {
    Frame frame = makeFrame(format.width, format.height, format.bit_depth);
    while (!done.load()) {
      auto got = (*camera)->read(frame);
      if (!got) {
        camera_error = got.status();
        return;
      }
      if (*got != capture::ReadOutcome::kFrame) return;
      frames.push_back({frame.info.timestamp, brightness(frame)});
    }
  });
  const double refresh = m.refresh_hz > 0 ? m.refresh_hz : 60.0;
  const Status shown = (*window)->run(uint64_t(o.seconds * refresh), [&](const render::Flip& f) {
    flips.push_back({f.time, f.pattern == 1});
  });
  done.store(true);
  (*camera)->stop();
  reader.join();
  if (!shown.isOk()) return reportFailure("calibrate latency", shown);
  if (!camera_error.isOk()) return reportFailure("calibrate latency", camera_error);
  if ((*window)->stats().early_flips > 0) {
    std::printf(
        "calibrate latency: WARNING: this display does not wait for vsync (%llu flips came "
        "early): the flip times are not the screen's\n",
        static_cast<unsigned long long>((*window)->stats().early_flips));
  }
  plan.display_hz = refresh;
  plan.camera_fps = format.frames_per_second > 0 ? format.frames_per_second : refresh;
  auto estimate = sync::estimateLatency(frames, flips, lo);
  if (!estimate) return reportFailure("calibrate latency", estimate.status());
  report(*estimate, plan);
  return 0;
}

}  // namespace fringe::tools
