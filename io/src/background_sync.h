#pragma once
// Internal to io/: the recorder's fdatasync on a thread of its own.
//
// Why: an fdatasync waits for the disk to take everything written since the last one (at
// 1280x1024 with clouds, 15 frames are ~40 MB: 150-300 ms on an ordinary SSD), and the
// writer thread blocked in it is a writer whose queue overflows although it has CPU to spare.
// Here the writer hands the sync over and goes on writing; the page cache holds what it
// writes meanwhile, and the durable watermark moves when the disk has taken it.
//
// Ownership: the recorder owns this object and the mcap::Writer; the sync thread only calls
// Writer::sync() (fdatasync on its descriptor) between request() and the end of that sync,
// and the recorder calls wait() before it closes or replaces the writer.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "fringe/io/mcap.h"

namespace fringe::io::detail {

class BackgroundSync {
 public:
  // `durable` receives the frame count of every sync that returns (never lowered).
  explicit BackgroundSync(std::atomic<uint64_t>& durable);
  ~BackgroundSync();
  BackgroundSync(const BackgroundSync&) = delete;
  BackgroundSync& operator=(const BackgroundSync&) = delete;

  // Syncs `writer` (everything it has written so far, which holds `frames` frames) in the
  // background. False, and nothing started, while the previous sync is still running: the
  // next request covers these frames too.
  bool request(mcap::Writer* writer, uint64_t frames);
  // Returns when no sync is running or requested.
  void wait();
  // The first failed sync's message ("" when none); the recorder stops on it.
  std::string error() const;
  uint64_t started() const { return started_.load(std::memory_order_relaxed); }
  uint64_t skipped() const { return skipped_.load(std::memory_order_relaxed); }

 private:
  void run();

  std::atomic<uint64_t>& durable_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  mcap::Writer* writer_ = nullptr;  // set while a sync is requested or running
  uint64_t frames_ = 0;
  bool requested_ = false, running_ = false, stop_ = false;
  std::string error_;
  std::atomic<uint64_t> started_{0}, skipped_{0};
  std::thread thread_;  // last: starts once the members above exist
};

}  // namespace fringe::io::detail
