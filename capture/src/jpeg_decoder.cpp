// See jpeg_decoder.h.
#include "jpeg_decoder.h"

#include <cstring>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only; the codecs are io::codecs

#include "fringe/io/opencv_codecs.h"

namespace fringe::capture::internal {

Status prepareJpegDecoding() {
  return io::codecs::load();
}

BackgroundJpegDecoder::BackgroundJpegDecoder(int width, int height, std::size_t max_jpeg_bytes)
    : width_(width), height_(height) {
  for (Slot& s : slots_) {
    s.jpeg.resize(max_jpeg_bytes);
    s.frame = makeFrame(width, height, 8);
  }
  thread_ = std::thread([this] { run(); });
}

BackgroundJpegDecoder::~BackgroundJpegDecoder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void BackgroundJpegDecoder::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return quit_ || job_ >= 0; });
    if (quit_) return;
    Slot& s = slots_[job_];
    lock.unlock();
    // Straight into the slot's frame: OpenCV writes into a matrix of the right size and type
    // without reallocating it, so a different size shows as a different buffer.
    const cv::Mat encoded(1, int(s.bytes), CV_8UC1, s.jpeg.data());
    cv::Mat grey(height_, width_, CV_8UC1, s.frame.pixels8.data());
    const uint8_t* const target = grey.data;
    // With a destination given, OpenCV leaves it untouched when it finds no decoder for the
    // bytes: the JPEG start-of-image marker is checked here instead.
    bool ok = s.bytes >= 4 && s.jpeg[0] == 0xFF && s.jpeg[1] == 0xD8;
    Status loaded = Status::ok();
    try {
      if (ok) loaded = io::codecs::imdecode(encoded, cv::IMREAD_GRAYSCALE, grey);
    } catch (const cv::Exception&) {
      ok = false;
    }
    s.status = !loaded.isOk()        ? loaded
               : !ok || grey.empty() ? badInput("a camera frame is not a decodable JPEG")
               : grey.data != target || grey.cols != width_ || grey.rows != height_
                   ? badInput("a camera JPEG is " + std::to_string(grey.cols) + "x" +
                              std::to_string(grey.rows) + ", not the " + std::to_string(width_) +
                              "x" + std::to_string(height_) + " negotiated")
                   : Status::ok();
    lock.lock();
    ++decoded_;
    job_ = -1;
    done_ = true;
    cv_.notify_all();
  }
}

Result<bool> BackgroundJpegDecoder::exchange(const uint8_t* jpeg, std::size_t bytes,
                                             const FrameInfo& info, Frame& out) {
  if (bytes > slots_[0].jpeg.size())
    return badInput("a camera JPEG of " + std::to_string(bytes) +
                    " bytes is larger than its buffer");
  // The frame before: wait for its decode (it ran while this one was being captured).
  bool have = false;
  Status previous = Status::ok();
  if (in_flight_) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return done_; });
    done_ = false;
    Slot& s = slots_[1 - next_];
    previous = s.status;
    if (previous.isOk()) {
      std::memcpy(out.pixels8.data(), s.frame.pixels8.data(),
                  std::size_t(width_) * std::size_t(height_));
      out.info = s.info;
      out.info.bit_depth = 8;
      have = true;
    }
  }
  // This one: into the free slot, decoding from now on.
  Slot& s = slots_[next_];
  std::memcpy(s.jpeg.data(), jpeg, bytes);
  s.bytes = bytes;
  s.info = info;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = next_;
  }
  cv_.notify_all();
  in_flight_ = true;
  next_ = 1 - next_;
  if (!previous.isOk()) return previous;
  return have;
}

}  // namespace fringe::capture::internal
