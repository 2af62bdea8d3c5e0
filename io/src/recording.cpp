// Reading Fringe recordings back; see recording.h.
#include "fringe/io/recording.h"

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "fringe/io/calibration_file.h"

namespace fringe::io {

bool parseImage(const std::vector<uint8_t>& m, ImageMessage& out) {
  // CDR alignment counts from after the 4-byte encapsulation header.
  std::size_t i = 4;
  auto align = [&](std::size_t n) { i = 4 + ((i - 4 + n - 1) / n) * n; };
  auto u32 = [&](uint32_t& v) {
    align(4);
    if (i > m.size() || m.size() - i < 4) return false;
    v = uint32_t(m[i]) | uint32_t(m[i + 1]) << 8 | uint32_t(m[i + 2]) << 16 |
        uint32_t(m[i + 3]) << 24;
    i += 4;
    return true;
  };
  auto str = [&](std::string& s) {
    uint32_t n = 0;
    if (!u32(n) || m.size() - i < n) return false;
    s.assign(reinterpret_cast<const char*>(m.data() + i), n ? n - 1 : 0);
    i += n;
    return true;
  };
  if (m.size() < 4 || m[1] != 0x01) return false;  // little-endian CDR only
  uint32_t sec = 0, nsec = 0, length = 0;
  if (!u32(sec) || !u32(nsec) || !str(out.frame_id) || !u32(out.height) || !u32(out.width) ||
      !str(out.encoding))
    return false;
  if (i >= m.size()) return false;
  ++i;  // is_bigendian
  if (!u32(out.step) || !u32(length) || m.size() - i < length) return false;
  out.stamp_ns = uint64_t(sec) * 1000000000ull + nsec;
  out.data = m.data() + i;
  out.size = length;
  return true;
}

Status depthMillimetres(const ImageMessage& image, const mcap::ChannelRecord& channel,
                        Image<float>& out) {
  const std::size_t pixels = std::size_t(image.width) * image.height;
  if (image.width == 0 || image.height == 0 || image.width > 65536 || image.height > 65536)
    return badInput("a depth image of " + std::to_string(image.width) + "x" +
                    std::to_string(image.height) + " pixels");
  if (image.encoding == "32FC1") {
    if (image.size != pixels * 4) return badInput("a 32FC1 depth image of the wrong size");
    out.reset(int(image.width), int(image.height));
    std::memcpy(out.data(), image.data, image.size);
    for (std::size_t i = 0; i < pixels; ++i) out.data()[i] *= 1000.0f;  // metres -> mm
    return Status::ok();
  }
  if (image.encoding == "16UC1") {
    if (image.size != pixels * 2) return badInput("a 16UC1 depth image of the wrong size");
    double scale = 1.0;
    if (const auto it = channel.metadata.find("scale_mm"); it != channel.metadata.end()) {
      scale = std::strtod(it->second.c_str(), nullptr);
      if (!(scale > 0.0) || !std::isfinite(scale))
        return badInput("the depth channel's scale_mm is not a positive number");
    }
    out.reset(int(image.width), int(image.height));
    for (std::size_t i = 0; i < pixels; ++i) {
      uint16_t c;
      std::memcpy(&c, image.data + 2 * i, 2);
      out.data()[i] = c == 0 ? NAN : float(double(c) * scale);
    }
    return Status::ok();
  }
  return badInput("depth stored as " + image.encoding + " (expected 32FC1 or 16UC1)");
}

std::string topicOf(const mcap::Contents& contents, uint16_t channel) {
  const auto it = contents.channels.find(channel);
  return it == contents.channels.end() ? std::string() : it->second.topic;
}

Result<decode::RigCalibration> recordingCalibration(const mcap::Contents& contents) {
  for (const auto& [name, data] : contents.attachments) {
    if (name == "calibration.yml") return parseCalibration(data, "the recording's calibration.yml");
  }
  return badInput("the recording has no calibration attachment");
}

Result<RawFrames> rawFrames(const mcap::Contents& contents) {
  RawFrames out;
  // /fringe/raw_info says which pattern each frame shows; matched by sequence number.
  std::vector<std::pair<uint64_t, FrameInfo>> infos;
  for (const mcap::Message& m : contents.messages) {
    if (topicOf(contents, m.channel) != "/fringe/raw_info") continue;
    const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
    if (!j.is_object()) continue;
    FrameInfo info;
    info.sequence = j.value("sequence", uint64_t(0));
    info.pattern_index = j.value("pattern_index", -1);
    info.pattern_count = j.value("pattern_count", 3);
    info.bit_depth = j.value("bit_depth", 8);
    info.timestamp = MonotonicTime(std::chrono::nanoseconds(j.value("timestamp_ns", uint64_t(0))));
    infos.emplace_back(info.sequence, info);
  }
  std::size_t next_info = 0;
  for (std::size_t i = 0; i < contents.messages.size(); ++i) {
    const mcap::Message& m = contents.messages[i];
    if (topicOf(contents, m.channel) != "/fringe/raw") continue;
    ImageMessage image;
    if (!parseImage(m.data, image))
      return badInput("raw frame " + std::to_string(m.sequence) + " is not an Image message");
    const int depth = image.encoding == "mono8" ? 8 : image.encoding == "mono16" ? 16 : 0;
    if (depth == 0) return badInput("raw frames stored as " + image.encoding);
    const std::size_t bytes = std::size_t(image.width) * image.height * std::size_t(depth / 8);
    if (image.size != bytes || image.width == 0 || image.height == 0)
      return badInput("raw frame " + std::to_string(m.sequence) + " has the wrong size");
    if (out.frames.empty()) {
      out.width = int(image.width);
      out.height = int(image.height);
    } else if (out.width != int(image.width) || out.height != int(image.height)) {
      return badInput("raw frames of different sizes in one recording");
    }
    RawFrameRef ref;
    ref.message = i;
    while (next_info < infos.size() && infos[next_info].first < m.sequence) ++next_info;
    if (next_info < infos.size() && infos[next_info].first == m.sequence) {
      ref.info = infos[next_info].second;
    } else {
      ref.info.sequence = m.sequence;  // no info: the pattern is unknown, the window restarts
      ref.info.timestamp = MonotonicTime(std::chrono::nanoseconds(image.stamp_ns));
    }
    if (depth == 8)
      ref.info.bit_depth = 8;
    else if (ref.info.bit_depth <= 8 || ref.info.bit_depth > 16)
      ref.info.bit_depth = 16;
    if (out.frames.empty())
      out.bit_depth = ref.info.bit_depth;
    else if (out.bit_depth != ref.info.bit_depth)
      return badInput("raw frames of different bit depths in one recording");
    out.frames.push_back(ref);
  }
  if (out.frames.empty())
    return badInput("the recording has no raw camera frames (record with --record-raw)");
  return out;
}

Status copyRawFrame(const mcap::Contents& contents, const RawFrameRef& ref, Frame& frame) {
  ImageMessage image;
  if (!parseImage(contents.messages[ref.message].data, image))
    return badInput("raw frame is not an Image message");
  if (frame.width() != int(image.width) || frame.height() != int(image.height) ||
      frame.info.bit_depth != ref.info.bit_depth)
    return invalidArgument("the frame buffer does not match the recording's raw frames");
  if (ref.info.bit_depth == 8) {
    std::memcpy(frame.pixels8.data(), image.data, frame.pixels8.pixelCount());
  } else {
    std::memcpy(frame.pixels16.data(), image.data, frame.pixels16.pixelCount() * 2);
  }
  frame.info = ref.info;
  return Status::ok();
}

}  // namespace fringe::io
