#include "background_sync.h"

namespace fringe::io::detail {

BackgroundSync::BackgroundSync(std::atomic<uint64_t>& durable)
    : durable_(durable), thread_([this] { run(); }) {}

BackgroundSync::~BackgroundSync() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

bool BackgroundSync::request(mcap::Writer* writer, uint64_t frames) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (requested_ || running_) {
      skipped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    writer_ = writer;
    frames_ = frames;
    requested_ = true;
  }
  started_.fetch_add(1, std::memory_order_relaxed);
  changed_.notify_all();
  return true;
}

void BackgroundSync::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return !requested_ && !running_; });
}

std::string BackgroundSync::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void BackgroundSync::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return requested_ || stop_; });
    if (!requested_) return;  // stopping with nothing asked for
    requested_ = false;
    running_ = true;
    mcap::Writer* writer = writer_;
    const uint64_t frames = frames_;
    lock.unlock();
    const Status s = writer->sync();
    lock.lock();
    running_ = false;
    writer_ = nullptr;
    if (s.isOk()) {
      uint64_t before = durable_.load();
      while (before < frames && !durable_.compare_exchange_weak(before, frames)) {
      }
    } else if (error_.empty()) {
      error_ = s.message();
    }
    changed_.notify_all();
  }
}

}  // namespace fringe::io::detail
