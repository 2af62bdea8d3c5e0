// OpenCV contrib structured_light + phase_unwrapping, as the library baseline.
#include <opencv2/core.hpp>
#include <opencv2/phase_unwrapping.hpp>
#include <opencv2/structured_light.hpp>

#include "baselines.h"
#include "fringe/core/clock.h"

namespace fringe::bench {

OpenCvTimings runOpenCvBaseline(const uint8_t* i1, const uint8_t* i2, const uint8_t* i3, int width,
                                int height, int periods_across, bool horizontal_fringes) {
  OpenCvTimings t;
  try {
    Stopwatch total, lap;
    std::vector<cv::Mat> frames = {
        cv::Mat(height, width, CV_8UC1, const_cast<uint8_t*>(i1)),
        cv::Mat(height, width, CV_8UC1, const_cast<uint8_t*>(i2)),
        cv::Mat(height, width, CV_8UC1, const_cast<uint8_t*>(i3))};
    auto params = cv::makePtr<cv::structured_light::SinusoidalPattern::Params>();
    params->width = width;
    params->height = height;
    params->nbrOfPeriods = periods_across;
    params->setMarkers = false;
    params->horizontal = horizontal_fringes;
    params->methodId = cv::structured_light::PSP;
    params->shiftValue = float(2.0 * CV_PI / 3.0);
    auto pattern = cv::structured_light::SinusoidalPattern::create(params);
    cv::Mat wrapped, shadow_mask, unwrapped;
    pattern->computePhaseMap(frames, wrapped, shadow_mask);
    t.phase_ms = lap.lapMs();
    cv::phase_unwrapping::HistogramPhaseUnwrapping::Params unwrap_params;
    unwrap_params.width = width;
    unwrap_params.height = height;
    auto unwrapper = cv::phase_unwrapping::HistogramPhaseUnwrapping::create(unwrap_params);
    unwrapper->unwrapPhaseMap(wrapped, unwrapped, shadow_mask);
    t.unwrap_ms = lap.lapMs();
    t.total_ms = total.elapsedMs();
  } catch (const cv::Exception& e) {
    t.ok = false;
    t.error = e.what();
  }
  return t;
}

}  // namespace fringe::bench
