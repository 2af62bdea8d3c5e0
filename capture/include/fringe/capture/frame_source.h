// Where camera frames come from. A source fills pooled frames (core/frame.h) one at a time,
// stamping each with its sequence number, the pattern it shows and its timestamp.
//
// Threading: one thread (the pipeline's capture thread) calls read(); stop() may be called
// from any thread and makes a blocked read() return soon (kStopped).
#pragma once

#include <atomic>
#include <string>
#include <utility>
#include <vector>

#include "fringe/core/frame.h"
#include "fringe/core/result.h"

namespace fringe::capture {

struct SourceFormat {
  int width = 0, height = 0;
  int bit_depth = 8;
  double frames_per_second = 0.0;  // nominal; 0 = as fast as it can be read (files)
};

enum class ReadOutcome { kFrame, kEndOfStream, kStopped };

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual SourceFormat format() const = 0;
  // True for sources that run on their own clock (cameras): frames they deliver while the
  // pipeline is busy are lost, and counted. False for files: the pipeline waits instead.
  virtual bool live() const = 0;
  // Fills `frame` (pixels and info) with the next frame, waiting for it when live. A live
  // source that had no buffer to fill still advances: call skip() for that frame time.
  virtual Result<ReadOutcome> read(Frame& frame) = 0;
  // Live sources: the next frame time passes without a buffer (its sequence number is used up,
  // so the gap is visible downstream). Returns kStopped once stopped.
  virtual Result<ReadOutcome> skip() = 0;
  virtual void stop() = 0;
  virtual std::string describe() const = 0;
  // Zero-copy sources stream straight into the pipeline's pooled frames (a camera whose driver
  // writes into them). prime() lends the source the pool before the first frame: it takes
  // buffersHeld() frames and keeps them queued in the device while streaming. exchange() gives
  // the source a fresh pooled frame and returns the filled one in its place (ownership of both
  // moves: the handle passed in is the source's now). release() stops streaming and gives every
  // held frame back; the pipeline calls it after the last exchange, before the pool goes.
  // Others fill a pooled frame by copy: exchange() is read().
  virtual std::size_t buffersHeld() const { return 0; }
  virtual Status prime(FramePool& pool) {
    (void)pool;
    return Status::ok();
  }
  virtual Result<ReadOutcome> exchange(FrameHandle& handle) { return read(*handle); }
  virtual void release() {}
  // The source's own counters by name (a camera's driver gaps, ...), for the run's summary.
  // Read once the capture thread has stopped.
  virtual std::vector<std::pair<std::string, double>> counters() const { return {}; }
};

}  // namespace fringe::capture
