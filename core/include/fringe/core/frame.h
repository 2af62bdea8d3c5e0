// Camera frames as the pipeline carries them: a pooled pixel buffer plus what is known about
// the frame. Buffers are allocated once by FramePool (ObjectPool<Frame>) and recycled: a
// FrameHandle (move-only) returns its buffer when dropped; SharedFrame shares it read-only.
#pragma once

#include <cstdint>

#include "fringe/core/clock.h"
#include "fringe/core/image.h"
#include "fringe/core/pool.h"

namespace fringe {

// What a frame's timestamp marks. Drivers differ: V4L2 says start of exposure or end of frame
// (and an end-of-frame stamp can be later than the moment the frame was dequeued); sources
// without a device clock stamp the moment the frame reached the host.
enum class TimestampSource : uint8_t {
  kUnknown,
  kStartOfExposure,
  kEndOfFrame,
  kHostArrival,  // CLOCK_MONOTONIC when the frame was received (no device timestamp)
  kSimulated,    // a simulator's ideal frame time
};

struct FrameInfo {
  uint64_t sequence = 0;      // the source's frame counter (a camera driver's sequence number)
  int pattern_index = -1;     // which pattern of the projected cycle it shows; -1 unknown
  int pattern_count = 3;      // patterns in the cycle
  MonotonicTime timestamp{};  // on the monotonic clock; what it marks: timestamp_source
  TimestampSource timestamp_source = TimestampSource::kUnknown;
  int bit_depth = 8;  // 8: pixels8 holds the frame; 9-16: pixels16, MSB-aligned
};

struct Frame {
  FrameInfo info;
  Image<uint8_t> pixels8;
  Image<uint16_t> pixels16;
  int width() const { return info.bit_depth == 8 ? pixels8.width() : pixels16.width(); }
  int height() const { return info.bit_depth == 8 ? pixels8.height() : pixels16.height(); }
};

using FramePool = ObjectPool<Frame>;
using FrameHandle = PoolHandle<Frame>;
using SharedFrame = SharedRef<Frame>;

// A frame of width x height at bit_depth (8, or 9-16 in 16-bit words), pixels allocated.
inline Frame makeFrame(int width, int height, int bit_depth) {
  Frame f;
  f.info.bit_depth = bit_depth;
  if (bit_depth == 8) {
    f.pixels8.reset(width, height);
  } else {
    f.pixels16.reset(width, height);
  }
  return f;
}

// A pool of `count` such frames.
inline FramePool makeFramePool(std::size_t count, int width, int height, int bit_depth) {
  return FramePool(count, [&](std::size_t) { return makeFrame(width, height, bit_depth); });
}

}  // namespace fringe
