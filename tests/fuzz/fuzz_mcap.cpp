// libFuzzer harness: the recording reader in both modes (through the index, and the linear
// recovery scan), then what export, play and `run --source recording:` do with what it
// returned. Any crash, sanitizer report, or a message returned from a chunk that failed its
// CRC is a finding.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  for (auto mode : {fringe::io::mcap::ReadMode::kIndexed, fringe::io::mcap::ReadMode::kLinear}) {
    auto contents = fringe::io::mcap::readBuffer(bytes, mode);
    if (!contents) continue;
    fringe::Image<float> depth;
    for (const auto& m : contents->messages) {
      fringe::io::ImageMessage image;
      if (!fringe::io::parseImage(m.data, image)) continue;
      const auto channel = contents->channels.find(m.channel);
      if (channel != contents->channels.end())
        (void)fringe::io::depthMillimetres(image, channel->second, depth);
    }
    if (auto raw = fringe::io::rawFrames(*contents); raw && raw->width * raw->height <= (1 << 22)) {
      fringe::Frame frame = fringe::makeFrame(raw->width, raw->height, raw->bit_depth);
      for (const auto& ref : raw->frames) (void)fringe::io::copyRawFrame(*contents, ref, frame);
    }
    (void)fringe::io::recordingCalibration(*contents);
  }
  return 0;
}
