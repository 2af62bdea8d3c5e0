// The seed's uncalibrated depth model and point packing, in one pass over the frame.
#include "fringe/decode/depth.h"

#include "cloud_packing.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace fringe::decode {

std::vector<std::string> SeedDepthModel::check() const {
  std::vector<std::string> problems;
  if (!std::isfinite(zscale) || zscale == 0.0) problems.push_back("zscale must be finite and non-zero");
  if (!std::isfinite(zskew)) problems.push_back("zskew must be finite (0 disables the plane term)");
  return problems;
}

std::size_t computeSeedDepthReference(ImageView<float> unwrapped, ImageView<const uint8_t> state,
                             ImageView<const uint8_t> texture, const uint8_t* rgb,
                             const SeedDepthModel& model, ImageView<float> depth,
                             CloudPoint* cloud) {
  const int width = unwrapped.width();
  const int height = unwrapped.height();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const detail::SeedPlane plane(model, width, height);
  std::size_t count = 0;
  for (int y = 0; y < height; ++y) {
    float* u = unwrapped.row(y);
    const uint8_t* s = state.row(y);
    const uint8_t* t = texture.row(y);
    const uint8_t* c = rgb ? rgb + std::size_t(y) * std::size_t(width) * 3 : nullptr;
    float* d = depth.row(y);
    const float a = plane.a(y);
    for (int x = 0; x < width; ++x) {
      if (s[x] != pixel_state::kUnwrapped) {
        d[x] = nan;
        u[x] = nan;
        continue;
      }
      d[x] = (u[x] * plane.per_radian - (a + plane.c() * float(x))) * plane.zscale;
    }
    count = detail::packRange(s, d, t, c, width, height, y, 0, width, cloud, count);
  }
  return count;
}

}  // namespace fringe::decode
