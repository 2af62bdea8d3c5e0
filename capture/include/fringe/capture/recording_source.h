// A recording's raw camera frames (/fringe/raw, recorded with --record-raw) as a frame
// source: a take decoded again, later, with other settings. Offline (the pipeline waits for
// it); frames keep their recorded sequence numbers, timestamps and pattern indexes, so gaps
// in the recording restart the window exactly as they did live.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "fringe/capture/frame_source.h"
#include "fringe/io/recording.h"

namespace fringe::capture {

class RecordingSource : public capture::FrameSource {
 public:
  // Reads the whole recording (as the MCAP reader does); errors name the file.
  static Result<std::unique_ptr<RecordingSource>> open(const std::string& path);

  capture::SourceFormat format() const override { return format_; }
  bool live() const override { return false; }
  Result<capture::ReadOutcome> read(Frame& frame) override;
  Result<capture::ReadOutcome> skip() override;
  void stop() override { stopped_.store(true); }
  std::string describe() const override;
  // The recording's calibration attachment (what it was decoded with live).
  const io::mcap::Contents& contents() const { return contents_; }

 private:
  RecordingSource() = default;
  std::string path_;
  io::mcap::Contents contents_;
  io::RawFrames raw_;
  capture::SourceFormat format_;
  std::size_t next_ = 0;
  std::atomic<bool> stopped_{false};
};

}  // namespace fringe::capture
