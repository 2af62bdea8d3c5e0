// One decoded depth frame as the pipeline hands it to its sinks: metric depth, confidence,
// texture and the point cloud of one sliding window, with the newest camera frame's sequence
// number and timestamp. Allocated once per pool slot (DepthFramePool) and recycled; the
// decode stage fills one by exchanging buffers with its decoder (MetricDecoder::swapOutputs),
// so nothing is copied or allocated per frame.
#pragma once

#include <cstdint>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/core/image.h"
#include "fringe/core/pool.h"
#include "fringe/decode/depth.h"

namespace fringe::decode {

struct DepthFrame {
  uint64_t sequence = 0;     // the newest camera frame of the window
  MonotonicTime captured{};  // its timestamp
  MonotonicTime decoded{};   // when the depth frame was complete
  double decode_ms = 0.0;
  Image<float> depth;       // Z, mm, camera frame; NaN = none
  Image<float> confidence;  // 0..1 (fringe amplitude, scaled down by the motion rule)
  Image<uint8_t> texture;
  std::vector<CloudPoint> cloud;  // camera frame, mm; the first `points` are valid
  std::size_t points = 0;
  uint64_t rejected_motion = 0;  // pixels the motion rule removed
  int tracked_regions = 0;       // tracked method: regions the previous frame gave or confirmed
};

using DepthFramePool = ObjectPool<DepthFrame>;
using DepthFrameHandle = PoolHandle<DepthFrame>;
using SharedDepthFrame = SharedRef<DepthFrame>;

inline DepthFrame makeDepthFrame(int width, int height) {
  DepthFrame f;
  f.depth.reset(width, height);
  f.confidence.reset(width, height);
  f.texture.reset(width, height);
  f.cloud.resize(std::size_t(width) * std::size_t(height));
  return f;
}

}  // namespace fringe::decode
