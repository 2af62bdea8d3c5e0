// Recorded fringe video as a frame source: a folder of numbered images (sorted by name) or a
// video file (OpenCV's FFmpeg reader), decoded later through the same pipeline.
//
// The seed decode app's camera rate and offset: the projector shows each pattern for
// `frames_per_pattern` camera frames and the pattern cycle starts at file frame
// `first_phase_frame`; the first frame of each pattern's dwell is used, the others are
// skipped (they repeat it). Frame k used shows pattern k mod 3 and gets sequence number k.
// Not live: the pipeline waits for it, nothing is dropped.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "fringe/capture/frame_source.h"

namespace fringe::io::codecs {
class VideoReader;
}

namespace fringe::capture {

struct ImageSequenceOptions {
  int frames_per_pattern = 1;
  int first_phase_frame = 0;
  std::vector<std::string> check() const;
};

class ImageSequenceSource : public FrameSource {
 public:
  // `path`: a folder of .png/.jpg/.tif/.bmp frames, or a video file. Reads the first frame to
  // learn the format; fails with a one-line reason when nothing readable is there.
  static Result<std::unique_ptr<ImageSequenceSource>> open(const std::string& path,
                                                           const ImageSequenceOptions& options);
  ~ImageSequenceSource() override;

  SourceFormat format() const override { return format_; }
  bool live() const override { return false; }
  Result<ReadOutcome> read(Frame& frame) override;
  Result<ReadOutcome> skip() override { return ReadOutcome::kFrame; }
  void stop() override { stopped_ = true; }
  std::string describe() const override;

 private:
  ImageSequenceSource() = default;
  Result<bool> readFileFrame(int index,
                             Frame* frame);  // false at the end; frame null: read and discard

  std::string path_;
  ImageSequenceOptions options_;
  std::vector<std::string> files_;                  // folder mode
  std::unique_ptr<io::codecs::VideoReader> video_;  // video mode
  SourceFormat format_;
  int next_file_frame_ = 0;
  uint64_t next_sequence_ = 0;
  bool stopped_ = false;
};

}  // namespace fringe::capture
