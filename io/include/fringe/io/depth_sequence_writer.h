// The pipeline's disk sink for now: a per-frame export sequence, written on its own thread so
// decoding never waits for the disk.
//
//   DIR/depth-NNNNNNNN.exr    Z (mm, NaN = none) and confidence, float32; header attributes
//                             fringe_sequence (camera frame number) and fringe_timestamp_ns
//   DIR/texture-NNNNNNNN.png  8-bit grey
//   DIR/cloud-NNNNNNNN.ply    optional (binary; about 1.5 GB/s at 1080p 60 fps)
// NNNNNNNN is the newest camera frame's sequence number. Every file is written to a temporary
// name and renamed, so a stop or crash never leaves a half-written frame under a real name.
//
// Queue policy: drop-oldest, counted (a live capture must not be held up by the disk), or
// block (offline decoding, where nothing may be lost). A write error (disk full, EIO) stops
// the writer: the error is kept, later frames are counted as not written, the files already
// written stay complete, and the pipeline carries on.
//
// Threading: submit() from one thread (the pipeline's fan-out); finish() once, from any.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "fringe/core/bounded_queue.h"
#include "fringe/core/result.h"
#include "fringe/decode/depth_frame.h"

namespace fringe::io {

struct DepthSequenceOptions {
  std::string directory;
  bool texture = true;
  bool ply = false;
  std::size_t queue_frames = 8;
  QueuePolicy policy = QueuePolicy::kDropOldest;
};

struct DepthSequenceStats {
  uint64_t submitted = 0, written = 0, dropped_queue_full = 0, not_written_after_error = 0;
  uint64_t bytes = 0;
  std::string error;  // the write error that stopped the writer, if any
};

class DepthSequenceWriter {
 public:
  static Result<std::unique_ptr<DepthSequenceWriter>> start(const DepthSequenceOptions& options);
  ~DepthSequenceWriter();

  void submit(decode::SharedDepthFrame frame);
  // Writes what is queued, stops the thread, returns the totals.
  DepthSequenceStats finish();
  std::size_t queued() const { return queue_.size(); }
  uint64_t written() const { return written_.load(); }
  uint64_t dropped() const { return queue_.dropped(); }

 private:
  explicit DepthSequenceWriter(const DepthSequenceOptions& options);
  void run();
  Status write(const decode::DepthFrame& frame);

  DepthSequenceOptions options_;
  BoundedQueue<decode::SharedDepthFrame> queue_;
  std::thread thread_;
  std::atomic<uint64_t> submitted_{0}, written_{0}, not_written_{0}, bytes_{0};
  std::mutex error_mutex_;
  std::string error_;
  bool finished_ = false;
};

}  // namespace fringe::io
