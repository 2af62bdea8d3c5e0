// MJPEG cameras' frames decoded on a thread of their own: the capture thread only copies the
// compressed bytes out of the driver's buffer (and gives the buffer straight back) while the
// frame before decodes. It waits only when a decode takes longer than the time between frames.
// The decoded output lags the input by one frame.
//
// Buffers: two compressed slots (of the driver's buffer size) and two decoded frames,
// allocated at construction; JPEGs decode straight into the frames.
//
// Threading: one thread calls exchange(); the decoder thread is the object's own, joined by
// the destructor.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "fringe/core/frame.h"
#include "fringe/core/result.h"

namespace fringe::capture::internal {

// Opens OpenCV's codecs plugin (io/opencv_codecs.h) now: cameras call it when they negotiate
// MJPEG, so the first frame does not wait for it (0.4 s natively, seconds under emulation: the
// camera's first frames would be lost to it).
Status prepareJpegDecoding();

class BackgroundJpegDecoder {
 public:
  BackgroundJpegDecoder(int width, int height, std::size_t max_jpeg_bytes);
  ~BackgroundJpegDecoder();
  BackgroundJpegDecoder(const BackgroundJpegDecoder&) = delete;
  BackgroundJpegDecoder& operator=(const BackgroundJpegDecoder&) = delete;

  // Hands over one compressed frame (copied; a JPEG longer than max_jpeg_bytes is an error)
  // with its info, and writes the frame handed over before it, decoded, into `out` (its
  // pixels8 and info). Returns false when there was none (the first call), true when `out`
  // holds it; an error when that frame did not decode to width x height grey.
  Result<bool> exchange(const uint8_t* jpeg, std::size_t bytes, const FrameInfo& info, Frame& out);

  // Frames decoded so far (any thread may read it while the decoder runs).
  uint64_t decoded() const { return decoded_.load(); }

 private:
  struct Slot {
    std::vector<uint8_t> jpeg;  // capacity max_jpeg_bytes, never grown
    std::size_t bytes = 0;
    FrameInfo info;
    Frame frame;
    Status status;
  };
  void run();

  int width_, height_;
  Slot slots_[2];
  int next_ = 0;            // the slot the next exchange() fills
  bool in_flight_ = false;  // the other slot is being (or has been) decoded
  std::mutex mutex_;
  std::condition_variable cv_;
  int job_ = -1;  // slot the decoder should decode; -1 none
  bool done_ = false, quit_ = false;
  std::atomic<uint64_t> decoded_{0};
  std::thread thread_;
};

}  // namespace fringe::capture::internal
