#pragma once
// Row bands: one image pass split across a fixed set of threads, for the passes whose rows are
// independent (a window's wrap, motion compensation, depth), so a single frame's decode uses
// more than one core and its latency falls, not only the throughput.
//
// Ownership and threads: the RowBands object owns threads() - 1 helper threads, started in the
// constructor and joined in the destructor; they sleep between passes. run() is called by one
// thread at a time (the decoder's); the caller runs band 0 itself and returns when every band
// is done, so whatever the body touches is the caller's again afterwards. run() allocates
// nothing: the body is passed by reference, not stored in a std::function.

#include <algorithm>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace fringe {

class RowBands {
 public:
  // `threads` bands per pass (1: every pass runs on the caller alone).
  explicit RowBands(int threads) : threads_(threads < 1 ? 1 : threads) {
    helpers_.reserve(std::size_t(threads_ - 1));
    for (int band = 1; band < threads_; ++band) helpers_.emplace_back([this, band] { helperLoop(band); });
  }
  ~RowBands() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_cv_.notify_all();
    for (std::thread& t : helpers_) t.join();
  }
  RowBands(const RowBands&) = delete;
  RowBands& operator=(const RowBands&) = delete;

  int threads() const { return threads_; }

  // The rows [first, last) of band `band` when `rows` rows are split into `bands` bands whose
  // boundaries are multiples of `align` (the last band takes the remainder).
  static void bandRows(int rows, int align, int bands, int band, int& first, int& last) {
    const int units = (rows + align - 1) / align;
    first = std::min(rows, int(int64_t(units) * band / bands) * align);
    last = band + 1 == bands ? rows : std::min(rows, int(int64_t(units) * (band + 1) / bands) * align);
  }

  // Calls body(band, first_row, last_row) once per band, band 0 on the calling thread, and
  // returns when all have returned. Bands may be empty (first == last) for small images.
  template <typename Body>
  void run(int rows, int align, Body&& body) {
    using B = std::remove_reference_t<Body>;
    if (threads_ == 1) {
      body(0, 0, rows);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      rows_ = rows;
      align_ = align < 1 ? 1 : align;
      body_ = const_cast<void*>(static_cast<const void*>(&body));
      call_ = [](void* b, int band, int first, int last) { (*static_cast<B*>(b))(band, first, last); };
      pending_ = threads_ - 1;
      ++generation_;
    }
    start_cv_.notify_all();
    int first = 0, last = 0;
    bandRows(rows, align_, threads_, 0, first, last);
    body(0, first, last);
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [this] { return pending_ == 0; });
  }

 private:
  void helperLoop(int band) {
    uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      int first = 0, last = 0;
      bandRows(rows_, align_, threads_, band, first, last);
      void* body = body_;
      auto call = call_;
      lock.unlock();
      call(body, band, first, last);
      lock.lock();
      if (--pending_ == 0) done_cv_.notify_one();
    }
  }

  const int threads_;
  std::vector<std::thread> helpers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0, rows_ = 0, align_ = 1;
  void* body_ = nullptr;
  void (*call_)(void*, int, int, int) = nullptr;
  bool stop_ = false;
};

}  // namespace fringe
