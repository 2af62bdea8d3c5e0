// OpenCV's image codecs (imread, imdecode, imencode) and its video reader, loaded on first use.
//
// Why a plugin: libopencv_imgcodecs and libopencv_videoio bring about 200 shared libraries
// with them in Debian's build (GDAL, GDCM, FFmpeg, GStreamer ...), whose loading and relocation
// were 0.36 s of the 0.42 s every fringe start took (tens of seconds under emulation), for
// commands that never read an image file. They are linked into libfringe_opencv_codecs.so
// alone, which the first call here opens; a program that never decodes an image or a video
// never loads them.
//
// Where the plugin is looked for, in order: $FRINGE_CODECS_PLUGIN (a file), where the build put
// it, beside the running program, and ../lib/fringe/ from it. Every call is thread-safe; the
// plugin is opened once and kept for the process's life.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::io::codecs {

// Opens the plugin if it is not open yet; the error says which file failed and why.
Status load();

// As cv::imread: an empty Mat for a file that is not a readable image. An error only when the
// plugin cannot be loaded. OpenCV's exceptions pass through.
Result<cv::Mat> imread(const std::string& path, int flags);
// As cv::imdecode into `out` (reused when it has the size and type already).
Status imdecode(const cv::Mat& encoded, int flags, cv::Mat& out);
// As cv::imencode: false when OpenCV cannot encode it.
Result<bool> imencode(const std::string& extension, const cv::Mat& image, std::vector<uint8_t>& out,
                      const std::vector<int>& params = {});

// A video file read through cv::VideoCapture. Move-only; closes the file when dropped.
class VideoReader {
 public:
  // `api`: a cv::VideoCaptureAPIs value (cv::CAP_FFMPEG, cv::CAP_ANY). kBadInput when OpenCV
  // cannot open it.
  static Result<std::unique_ptr<VideoReader>> open(const std::string& path, int api);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  bool read(cv::Mat& frame);  // false at the end
  bool set(int property, double value);
  double get(int property) const;

 private:
  explicit VideoReader(void* video) : video_(video) {}
  void* video_;  // the plugin's cv::VideoCapture, owned
};

}  // namespace fringe::io::codecs
