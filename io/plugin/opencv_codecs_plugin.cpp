// libfringe_opencv_codecs.so: OpenCV's image codecs and video reader behind the table in
// opencv_codecs_api.h. The only code that links libopencv_imgcodecs and libopencv_videoio; see
// fringe/io/opencv_codecs.h for why it is a plugin.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "opencv_codecs_api.h"

namespace {

using fringe::io::plugin::OpenCvCodecsApi;

cv::Mat imreadCall(const std::string& path, int flags) {
  return cv::imread(path, flags);
}

void imdecodeCall(const cv::Mat& encoded, int flags, cv::Mat* out) {
  cv::imdecode(encoded, flags, out);
}

bool imencodeCall(const std::string& extension, const cv::Mat& image, std::vector<uint8_t>* out,
                  const std::vector<int>& params) {
  return cv::imencode(extension, image, *out, params);
}

void* videoOpen(const std::string& path, int api) {
  auto* video = new cv::VideoCapture(path, api);
  if (video->isOpened()) return video;
  delete video;
  return nullptr;
}

bool videoRead(void* video, cv::Mat* frame) {
  return static_cast<cv::VideoCapture*>(video)->read(*frame);
}

bool videoSet(void* video, int property, double value) {
  return static_cast<cv::VideoCapture*>(video)->set(property, value);
}

double videoGet(void* video, int property) {
  return static_cast<cv::VideoCapture*>(video)->get(property);
}

void videoClose(void* video) {
  delete static_cast<cv::VideoCapture*>(video);
}

constexpr OpenCvCodecsApi kApi{fringe::io::plugin::kFringeOpenCvCodecsVersion,
                               &imreadCall,
                               &imdecodeCall,
                               &imencodeCall,
                               &videoOpen,
                               &videoRead,
                               &videoSet,
                               &videoGet,
                               &videoClose};

}  // namespace

extern "C" __attribute__((visibility("default"))) const OpenCvCodecsApi*
fringe_opencv_codecs_api() {
  return &kApi;
}
