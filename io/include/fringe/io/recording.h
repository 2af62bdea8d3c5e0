// Reading Fringe's recordings (depth_recorder.h wrote them) back as frames: the CDR images,
// depth in millimetres whichever encoding it was stored in, the raw camera frames with the
// pattern each shows, the calibration attachment. Used by export, play and by the pipeline's
// recording source (a take decoded again).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/frame.h"
#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/io/mcap.h"

namespace fringe::io {

// A CDR sensor_msgs/msg/Image as serializeImage (and ROS 2) writes it; `data` points into the
// message it was parsed from.
struct ImageMessage {
  uint64_t stamp_ns = 0;
  uint32_t width = 0, height = 0, step = 0;
  std::string encoding, frame_id;
  const uint8_t* data = nullptr;
  std::size_t size = 0;
};
// False when the bytes are not a little-endian CDR Image or are cut short.
bool parseImage(const std::vector<uint8_t>& message, ImageMessage& out);

// The depth image in millimetres (NaN = no depth) from a /fringe/depth message on `channel`:
// 32FC1 metres, or 16UC1 counts of the channel's scale_mm (1 mm when the channel does not say,
// as ROS reads 16UC1). Resizes `out`.
Status depthMillimetres(const ImageMessage& image, const mcap::ChannelRecord& channel,
                        Image<float>& out);

// The topic of each channel id.
std::string topicOf(const mcap::Contents& contents, uint16_t channel);
// The recording's calibration.yml attachment parsed; an error when it has none or it is bad.
Result<decode::RigCalibration> recordingCalibration(const mcap::Contents& contents);

// The raw camera frames of a recording (/fringe/raw with /fringe/raw_info), in order.
struct RawFrameRef {
  std::size_t message = 0;  // index into Contents::messages
  FrameInfo info;
};
struct RawFrames {
  int width = 0, height = 0, bit_depth = 8;
  std::vector<RawFrameRef> frames;
};
// Errors when the recording has no raw frames or they disagree in size or depth.
Result<RawFrames> rawFrames(const mcap::Contents& contents);
// Copies raw frame `ref` into `frame` (which must have the recording's size and depth).
Status copyRawFrame(const mcap::Contents& contents, const RawFrameRef& ref, Frame& frame);

}  // namespace fringe::io
