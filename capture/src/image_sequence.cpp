// Folder or video file frame source; see image_sequence.h.
#include "fringe/capture/image_sequence.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only; the codecs are io::codecs
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>  // the CAP_ constants only

#include "fringe/io/image_io.h"
#include "fringe/io/opencv_codecs.h"

namespace fringe::capture {
namespace {

// To one channel of 8 or 16 bits.
Status toGrey(const cv::Mat& in, cv::Mat& out, const std::string& what) {
  if (in.empty()) return badInput(what + ": not a readable image");
  cv::Mat grey;
  if (in.channels() == 3)
    cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
  else if (in.channels() == 4)
    cv::cvtColor(in, grey, cv::COLOR_BGRA2GRAY);
  else
    grey = in;
  if (grey.depth() != CV_8U && grey.depth() != CV_16U)
    return badInput(what + ": only 8- and 16-bit frames are supported");
  out = grey;
  return Status::ok();
}

}  // namespace

std::vector<std::string> ImageSequenceOptions::check() const {
  std::vector<std::string> problems;
  if (frames_per_pattern < 1 || frames_per_pattern > 1000)
    problems.push_back("camera frames per pattern must be 1..1000");
  if (first_phase_frame < 0) problems.push_back("the first phase frame index must be 0 or more");
  return problems;
}

ImageSequenceSource::~ImageSequenceSource() = default;

Result<std::unique_ptr<ImageSequenceSource>> ImageSequenceSource::open(
    const std::string& path, const ImageSequenceOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  std::unique_ptr<ImageSequenceSource> source(new ImageSequenceSource());
  source->path_ = path;
  source->options_ = options;
  std::error_code ec;
  cv::Mat first;
  if (std::filesystem::is_directory(path, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
      if (entry.is_regular_file() && io::isImageFileName(entry.path().filename().string()))
        source->files_.push_back(entry.path().string());
    }
    if (ec) return notFound("cannot read folder " + path + ": " + ec.message());
    std::sort(source->files_.begin(), source->files_.end());
    if (source->files_.empty()) return badInput("no image frames in " + path);
    auto image = io::codecs::imread(source->files_.front(), cv::IMREAD_UNCHANGED);
    if (!image) return image.status();
    FRINGE_RETURN_IF_ERROR(toGrey(*image, first, source->files_.front()));
  } else if (std::filesystem::exists(path, ec)) {
    // FFmpeg only: OpenCV's other back ends (GStreamer, image-sequence patterns) would each
    // try the file too, and some leak when it is not theirs.
    auto video = io::codecs::VideoReader::open(path, cv::CAP_FFMPEG);
    if (!video && video.status().code() != ErrorCode::kBadInput) return video.status();
    if (!video) return badInput(path + ": not a readable video file or image folder");
    source->video_ = std::move(*video);
    cv::Mat frame;
    if (!source->video_->read(frame)) return badInput(path + ": the video has no frames");
    FRINGE_RETURN_IF_ERROR(toGrey(frame, first, path));
    source->video_->set(cv::CAP_PROP_POS_FRAMES, 0);
    if (int(source->video_->get(cv::CAP_PROP_POS_FRAMES)) != 0) {
      auto reopened = io::codecs::VideoReader::open(path, cv::CAP_ANY);
      if (!reopened) return reopened.status();
      source->video_ = std::move(*reopened);
    }
  } else {
    return notFound(path + ": no such folder or video file");
  }
  source->format_ = {first.cols, first.rows, first.depth() == CV_8U ? 8 : 16, 0.0};
  return source;
}

std::string ImageSequenceSource::describe() const {
  return (video_ ? "video " : "frames in ") + path_ + " (" + std::to_string(format_.width) + "x" +
         std::to_string(format_.height) + ", " + std::to_string(format_.bit_depth) + "-bit)";
}

Result<bool> ImageSequenceSource::readFileFrame(int index, Frame* frame) {
  cv::Mat raw, grey;
  std::string what;
  if (video_) {
    if (!video_->read(raw)) return false;
    what = path_ + " frame " + std::to_string(index);
  } else {
    if (index >= int(files_.size())) return false;
    what = files_[std::size_t(index)];
    auto image = io::codecs::imread(what, cv::IMREAD_UNCHANGED);
    if (!image) return image.status();
    raw = std::move(*image);
  }
  if (!frame) return true;
  FRINGE_RETURN_IF_ERROR(toGrey(raw, grey, what));
  if (grey.cols != format_.width || grey.rows != format_.height ||
      (grey.depth() == CV_8U) != (format_.bit_depth == 8)) {
    return badInput(what + " is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                    ", unlike the first frame (" + std::to_string(format_.width) + "x" +
                    std::to_string(format_.height) + ", " + std::to_string(format_.bit_depth) +
                    "-bit)");
  }
  for (int y = 0; y < grey.rows; ++y) {
    if (format_.bit_depth == 8)
      std::memcpy(frame->pixels8.row(y), grey.ptr<uint8_t>(y), std::size_t(grey.cols));
    else
      std::memcpy(frame->pixels16.row(y), grey.ptr<uint16_t>(y), std::size_t(grey.cols) * 2);
  }
  return true;
}

Result<ReadOutcome> ImageSequenceSource::read(Frame& frame) {
  if (stopped_) return ReadOutcome::kStopped;
  // Skip to the first frame of the next pattern's dwell.
  for (;;) {
    const int index = next_file_frame_;
    const int relative = index - options_.first_phase_frame;
    const bool wanted = relative >= 0 && relative % options_.frames_per_pattern == 0;
    auto got = readFileFrame(index, wanted ? &frame : nullptr);
    ++next_file_frame_;
    if (!got) return got.status();
    if (!*got) return ReadOutcome::kEndOfStream;
    if (!wanted) continue;
    frame.info.sequence = next_sequence_;
    frame.info.pattern_count = 3;
    frame.info.pattern_index = int(next_sequence_ % 3);
    frame.info.timestamp = monotonicNow();
    frame.info.bit_depth = format_.bit_depth;
    ++next_sequence_;
    return ReadOutcome::kFrame;
  }
}

}  // namespace fringe::capture
