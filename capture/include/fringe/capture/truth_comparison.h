// A depth map against the virtual rig's ground truth, measured one way everywhere (the demo's
// summary, the pipeline, accuracy and calibration tests): RMSE over the decoded pixels the
// projector lights that are within `outlier_mm` of the truth; every decoded pixel further off
// (or where the truth has no surface) is an outlier; coverage is inliers over lit pixels.
#pragma once

#include <cstdint>
#include <utility>

#include "fringe/capture/virtual_rig.h"
#include "fringe/core/image.h"

namespace fringe::capture {

struct DepthError {
  uint64_t lit = 0;       // pixels the projector lights that the camera sees
  uint64_t decoded = 0;   // pixels with a depth
  uint64_t inliers = 0;   // decoded lit pixels within outlier_mm of the truth
  uint64_t outliers = 0;  // decoded pixels further off, or with no surface in the truth
  double rmse_mm = 0;     // over the inliers; 0 when there are none
  // With a confidence map: decoded pixels of at least the confidence asked for, and the
  // outliers among them.
  uint64_t confident = 0, confident_outliers = 0;

  double coverageOfLit() const { return lit ? double(inliers) / double(lit) : 0.0; }
  double outlierFraction() const { return decoded ? double(outliers) / double(decoded) : 0.0; }
};

struct TruthComparisonOptions {
  double outlier_mm = 5.0;
  // When set (camera-sized), pixels of confidence >= confident_at are counted apart.
  ImageView<const float> confidence{};
  float confident_at = 0.25f;
};

// `depth_mm` is camera-sized Z in mm, NaN where nothing was decoded.
DepthError compareWithTruth(ImageView<const float> depth_mm, const GroundTruth& truth,
                            const TruthComparisonOptions& options = {});

// The nearest and furthest lit depth (mm) in the truth; {0, 0} when nothing is lit.
std::pair<double, double> litDepthRange(const GroundTruth& truth);

}  // namespace fringe::capture
