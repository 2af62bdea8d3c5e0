// See truth_comparison.h.
#include "fringe/capture/truth_comparison.h"

#include <algorithm>
#include <cmath>

namespace fringe::capture {

DepthError compareWithTruth(ImageView<const float> depth_mm, const GroundTruth& truth,
                            const TruthComparisonOptions& options) {
  DepthError e;
  const std::size_t n = std::min(depth_mm.pixelCount(), truth.depth.pixelCount());
  const bool with_confidence = options.confidence.pixelCount() == n && n > 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool lit = truth.visibility.data()[i] == GroundTruth::kLit;
    e.lit += lit;
    const float z = depth_mm.data()[i];
    if (!std::isfinite(z)) continue;
    ++e.decoded;
    const float t = truth.depth.data()[i];
    const double error = std::isfinite(t) ? double(z) - double(t) : HUGE_VAL;
    const bool sure = with_confidence && options.confidence.data()[i] >= options.confident_at;
    e.confident += sure;
    if (!(std::fabs(error) <= options.outlier_mm)) {
      ++e.outliers;
      e.confident_outliers += sure;
    } else if (lit) {
      ++e.inliers;
      sum2 += error * error;
    }
  }
  e.rmse_mm = e.inliers ? std::sqrt(sum2 / double(e.inliers)) : 0.0;
  return e;
}

std::pair<double, double> litDepthRange(const GroundTruth& truth) {
  double lo = HUGE_VAL, hi = 0;
  for (std::size_t i = 0; i < truth.depth.pixelCount(); ++i) {
    if (truth.visibility.data()[i] != GroundTruth::kLit) continue;
    lo = std::min(lo, double(truth.depth.data()[i]));
    hi = std::max(hi, double(truth.depth.data()[i]));
  }
  if (hi <= 0) return {0.0, 0.0};
  return {lo, hi};
}

}  // namespace fringe::capture
