// Monotonic time for stage timing. All durations are in milliseconds (double) unless a name
// says otherwise.
#pragma once

#include <chrono>

namespace fringe {

using SteadyClock = std::chrono::steady_clock;

class Stopwatch {
 public:
  Stopwatch() : start_(SteadyClock::now()) {}
  void restart() { start_ = SteadyClock::now(); }
  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(SteadyClock::now() - start_).count();
  }
  // Returns the time since the last lap (or construction) and starts a new lap.
  double lapMs() {
    const auto now = SteadyClock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

 private:
  SteadyClock::time_point start_;
};

}  // namespace fringe

namespace fringe {

// A point on the monotonic clock (CLOCK_MONOTONIC, what V4L2 and libcamera stamp frames with),
// in nanoseconds. Durations between them are std::chrono::nanoseconds; convert with toMs().
using MonotonicTime = std::chrono::time_point<SteadyClock, std::chrono::nanoseconds>;

inline MonotonicTime monotonicNow() { return std::chrono::time_point_cast<std::chrono::nanoseconds>(SteadyClock::now()); }
inline double toMs(std::chrono::nanoseconds d) { return double(d.count()) * 1e-6; }

}  // namespace fringe
