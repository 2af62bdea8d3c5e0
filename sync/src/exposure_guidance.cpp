// See exposure_guidance.h.
#include "fringe/sync/exposure_guidance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fringe::sync {
namespace {

std::string format(const char* f, double a, double b = 0, double c = 0) {
  char text[512];
  std::snprintf(text, sizeof text, f, a, b, c);
  return text;
}

}  // namespace

ExposureAdvice adviseExposure(const ExposurePlan& plan) {
  ExposureAdvice a;
  const double period = 1.0 / plan.display_hz;
  a.pattern_s = period * plan.hold;
  const double guard = 3.1 * plan.timing_sigma_s;  // each side, for a 0.999 confidence
  a.notes.push_back(format("each pattern is on screen %.2f ms (%.0f vsyncs at %.2f Hz)",
                           a.pattern_s * 1e3, double(plan.hold), plan.display_hz));
  if (plan.free_running) {
    a.clean_share = std::clamp((a.pattern_s - plan.exposure_s - 2 * guard) / a.pattern_s, 0.0, 1.0);
    a.notes.push_back(
        format("a free-running camera exposing %.2f ms sees one pattern only, with the timing "
               "uncertainty's margin, in about %.0f%% of its frames; the rest are excluded",
               plan.exposure_s * 1e3, 100.0 * a.clean_share));
    if (a.clean_share < 0.5) {
      a.warnings.push_back(format(
          "most frames will be excluded: shorten the exposure below %.2f ms, hold each pattern "
          "for more vsyncs (--hold 2 and a camera at %.1f fps), or trigger the camera from the "
          "sync controller (--sync usb)",
          std::max(0.0, a.pattern_s / 2 - 2 * guard) * 1e3, plan.display_hz / 2));
    }
    const double frames_per_pattern = plan.camera_fps * a.pattern_s;
    if (frames_per_pattern > 1.01) {
      a.notes.push_back(format(
          "the camera (%.2f fps) is faster than the patterns change (%.2f per second): frames "
          "that see a pattern already seen are duplicates and are excluded",
          plan.camera_fps, 1.0 / a.pattern_s));
    } else if (frames_per_pattern < 0.99) {
      a.warnings.push_back(
          format("the camera (%.2f fps) is slower than the patterns change (%.2f per second): it "
                 "misses patterns, and the sliding window needs three in a row",
                 plan.camera_fps, 1.0 / a.pattern_s));
    }
  } else if (plan.camera_fps * a.pattern_s < 0.99) {
    a.warnings.push_back(
        format("the camera (%.2f fps) is slower than the patterns change (%.2f "
               "per second): trigger it on every pattern (--trigger-divider)",
               plan.camera_fps, 1.0 / a.pattern_s));
  }
  const double periods = plan.exposure_s / period;
  if (std::fabs(periods - std::round(periods)) > 0.05 || periods < 0.95) {
    a.notes.push_back(format(
        "on a DLP projector (colour wheel) expose a whole number of display periods (%.2f ms): "
        "%.2f ms sees part of each frame's colour sequence, so grey levels flicker from frame "
        "to frame (the seed's advice: at least 1/60 s). With one pattern per vsync that leaves "
        "no margin: hold patterns for 2 vsyncs and expose one period with a camera triggered "
        "from VSYNC (--sync usb), or 3 vsyncs free running; or use an LCD/LCoS projector",
        period * 1e3, plan.exposure_s * 1e3));
  }
  if (plan.exposure_s > a.pattern_s) {
    a.warnings.push_back(
        format("the exposure (%.2f ms) is longer than a pattern is shown "
               "(%.2f ms): every frame mixes patterns",
               plan.exposure_s * 1e3, a.pattern_s * 1e3));
  }
  return a;
}

}  // namespace fringe::sync
