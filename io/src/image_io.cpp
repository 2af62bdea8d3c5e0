// Image loading through OpenCV's codecs.
#include "fringe/io/image_io.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only
#include <opencv2/imgproc.hpp>

#include "fringe/io/opencv_codecs.h"

namespace fringe::io {
namespace {

// Redirects file descriptor 2 into a temporary file for its lifetime; finish() restores it and
// returns the first line written meanwhile, trimmed. Used around third-party decoders only, on
// the loading thread.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    saved_ = ::dup(2);
    if (file_ && saved_ >= 0) ::dup2(::fileno(file_), 2);
  }
  ~StderrCapture() { finish(); }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  std::string finish() {
    if (saved_ < 0) return {};
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
    std::string first_line;
    if (file_) {
      std::rewind(file_);
      char buffer[512];
      if (std::fgets(buffer, sizeof(buffer), file_)) first_line = buffer;
      std::fclose(file_);
      file_ = nullptr;
    }
    while (!first_line.empty() && (first_line.back() == '\n' || first_line.back() == '\r'))
      first_line.pop_back();
    return first_line;
  }

 private:
  FILE* file_ = nullptr;
  int saved_ = -1;
};

}  // namespace

bool isImageFileName(const std::string& name) {
  std::string ext = std::filesystem::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp" || ext == ".pgm";
}

Result<LoadedImage> loadImage(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return notFound(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    return badInput(path + ": is a folder, not an image");
  cv::Mat mat;
  std::string codec_message;
  try {
    // Codec libraries (libpng, libjpeg) print their own warnings and errors on stderr; catch
    // them so a user sees one line from Fringe, with the codec's reason folded in.
    StderrCapture capture;
    auto read = codecs::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
    codec_message = capture.finish();
    if (!read) return read.status();
    mat = std::move(*read);
  } catch (const cv::Exception& e) {
    return badInput(path + ": cannot decode image (" + e.err + ")");
  }
  if (mat.empty()) {
    return badInput(path + ": not a readable image (corrupt or unsupported format" +
                    (codec_message.empty() ? std::string() : ": " + codec_message) + ")");
  }
  if (mat.depth() != CV_8U && mat.depth() != CV_16U) {
    return badInput(path + ": unsupported sample type (frames must be 8- or 16-bit unsigned)");
  }
  const int channels = mat.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    return badInput(path + ": unsupported channel count " + std::to_string(channels));
  }
  LoadedImage image;
  image.width = mat.cols;
  image.height = mat.rows;
  image.bit_depth = mat.depth() == CV_8U ? 8 : 16;
  image.colour = channels >= 3;
  cv::Mat luma;
  if (channels == 1) {
    luma = mat;
  } else {
    cv::cvtColor(mat, luma, channels == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    cv::Mat rgb8;
    cv::Mat rgb;
    cv::cvtColor(mat, rgb, channels == 3 ? cv::COLOR_BGR2RGB : cv::COLOR_BGRA2RGB);
    if (rgb.depth() == CV_16U) {
      rgb.convertTo(rgb8, CV_8U, 1.0 / 257.0);
    } else {
      rgb8 = rgb;
    }
    image.rgb.reset(image.width * 3, image.height);
    for (int y = 0; y < image.height; ++y) {
      std::memcpy(image.rgb.row(y), rgb8.ptr<uint8_t>(y), std::size_t(image.width) * 3);
    }
  }
  if (image.bit_depth == 8) {
    image.luma8.reset(image.width, image.height);
    for (int y = 0; y < image.height; ++y) {
      std::memcpy(image.luma8.row(y), luma.ptr<uint8_t>(y), std::size_t(image.width));
    }
  } else {
    image.luma16.reset(image.width, image.height);
    for (int y = 0; y < image.height; ++y) {
      std::memcpy(image.luma16.row(y), luma.ptr<uint16_t>(y), std::size_t(image.width) * 2);
    }
  }
  return image;
}

}  // namespace fringe::io
