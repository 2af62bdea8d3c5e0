// The table of calls libfringe_opencv_codecs.so exports, shared by the plugin and its loader
// (io/src/opencv_codecs.cpp). Both are built from this tree with the same compiler and OpenCV,
// so C++ types cross the boundary; only the entry point has C linkage. A change of the table
// changes kFringeOpenCvCodecsVersion.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace fringe::io::plugin {

inline constexpr int kFringeOpenCvCodecsVersion = 1;

struct OpenCvCodecsApi {
  int version;
  // As cv::imread, cv::imdecode (into `out`), cv::imencode. OpenCV's exceptions pass through.
  cv::Mat (*imread)(const std::string& path, int flags);
  void (*imdecode)(const cv::Mat& encoded, int flags, cv::Mat* out);
  bool (*imencode)(const std::string& extension, const cv::Mat& image, std::vector<uint8_t>* out,
                   const std::vector<int>& params);
  // A cv::VideoCapture, owned by the caller until video_close; null when it did not open.
  void* (*video_open)(const std::string& path, int api);
  bool (*video_read)(void* video, cv::Mat* frame);
  bool (*video_set)(void* video, int property, double value);
  double (*video_get)(void* video, int property);
  void (*video_close)(void* video);
};

}  // namespace fringe::io::plugin

extern "C" const fringe::io::plugin::OpenCvCodecsApi* fringe_opencv_codecs_api();
