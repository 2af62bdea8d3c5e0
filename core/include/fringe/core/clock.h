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
