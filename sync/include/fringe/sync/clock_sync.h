// A sync controller's clock on the host's: offset and drift estimated from ping round trips,
// and 32-bit event counters carried on into 64 bits.
//
// Each ping gives the device's clock at some instant between the host sending it and the
// reply arriving; the exchange's midpoint is that instant's best host-time estimate, off by
// at most half the round trip (and only an asymmetric path makes it off at all). The fit is a
// straight line host = offset + (1 + drift) * device over the exchanges with the shortest
// round trips (the slow ones carry queueing delay), refitted as samples come; the uncertainty
// reported is the fit's residual combined with the best exchange's half round trip.
//
// Threading: one thread adds samples and reads estimates (the link's reader thread); readers
// on other threads take the Estimate by value through the link.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fringe/core/clock.h"

namespace fringe::sync {

struct ClockSample {
  MonotonicTime host_sent{};
  MonotonicTime host_received{};
  uint64_t device_us = 0;
};

struct ClockEstimate {
  bool valid = false;         // at least min_samples exchanges
  int samples = 0;            // exchanges in the fit
  double offset_s = 0;        // host time - device time at device time `reference_us`
  uint64_t reference_us = 0;  // the fit's centre on the device clock
  double drift_ppm = 0;       // device clock rate error against the host's (+: device fast)
  double residual_rms_s = 0;  // scatter of the fitted exchanges about the line
  double best_half_rtt_s = 0;
  double uncertainty_s = 0;  // sqrt(residual_rms^2 + best_half_rtt^2)
  // The host time of a device time (valid estimates only).
  MonotonicTime toHost(uint64_t device_us) const;
};

class ClockSync {
 public:
  // Keeps the last `capacity` samples (allocated once); fits the fastest `keep_fraction`; fits
  // a drift once the fitted exchanges span min_drift_span_s of device time (before: none).
  explicit ClockSync(std::size_t capacity = 256, double keep_fraction = 0.5, int min_samples = 4,
                     double min_drift_span_s = 5.0);
  void add(const ClockSample& sample);
  void reset();
  ClockEstimate estimate() const { return estimate_; }

 private:
  void refit();
  std::vector<ClockSample> ring_;
  std::size_t count_ = 0;  // samples added since reset
  double keep_fraction_;
  int min_samples_;
  double min_drift_span_s_;
  std::vector<std::size_t> order_;  // scratch for the fit, sized once
  ClockEstimate estimate_;
};

// 32-bit counters from the device, unwrapped: each value is taken as the nearest 64-bit count
// to the previous one (so up to 2^31 steps either way between two reads).
class SequenceUnwrapper {
 public:
  uint64_t unwrap(uint32_t value);
  void reset() { started_ = false; }

 private:
  bool started_ = false;
  uint64_t last_ = 0;
};

}  // namespace fringe::sync
