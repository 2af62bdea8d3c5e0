// See clock_sync.h.
#include "fringe/sync/clock_sync.h"

#include <algorithm>
#include <cmath>

namespace fringe::sync {
namespace {

double seconds(MonotonicTime t) {
  return double(t.time_since_epoch().count()) * 1e-9;
}

}  // namespace

MonotonicTime ClockEstimate::toHost(uint64_t device_us) const {
  const double dx = (double(device_us) - double(reference_us)) * 1e-6;
  const double host_s = offset_s + double(reference_us) * 1e-6 + dx / (1.0 + drift_ppm * 1e-6);
  return MonotonicTime(std::chrono::nanoseconds(int64_t(std::llround(host_s * 1e9))));
}

ClockSync::ClockSync(std::size_t capacity, double keep_fraction, int min_samples,
                     double min_drift_span_s)
    : ring_(std::max<std::size_t>(capacity, 4)),
      keep_fraction_(std::clamp(keep_fraction, 0.05, 1.0)),
      min_samples_(std::max(min_samples, 2)),
      min_drift_span_s_(min_drift_span_s) {
  order_.reserve(ring_.size());
}

void ClockSync::reset() {
  count_ = 0;
  estimate_ = ClockEstimate{};
}

void ClockSync::add(const ClockSample& sample) {
  if (sample.host_received < sample.host_sent) return;  // not a real exchange
  ring_[count_ % ring_.size()] = sample;
  ++count_;
  refit();
}

void ClockSync::refit() {
  const std::size_t held = std::min(count_, ring_.size());
  order_.clear();
  for (std::size_t i = 0; i < held; ++i) order_.push_back(i);
  auto rtt = [&](std::size_t i) { return ring_[i].host_received - ring_[i].host_sent; };
  std::sort(order_.begin(), order_.end(),
            [&](std::size_t a, std::size_t b) { return rtt(a) < rtt(b); });
  const std::size_t use = std::max<std::size_t>(
      std::size_t(min_samples_), std::size_t(std::ceil(double(held) * keep_fraction_)));
  if (held < std::size_t(min_samples_)) {
    estimate_ = ClockEstimate{};
    estimate_.samples = int(held);
    return;
  }
  const std::size_t n = std::min(use, held);
  // Centre both axes (device seconds x, host seconds y) for a well-conditioned fit.
  double mean_device_us = 0;
  for (std::size_t j = 0; j < n; ++j) mean_device_us += double(ring_[order_[j]].device_us);
  mean_device_us /= double(n);
  const uint64_t reference_us = uint64_t(std::llround(mean_device_us));
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const ClockSample& s = ring_[order_[j]];
    const double x = (double(s.device_us) - double(reference_us)) * 1e-6;
    const double y =
        0.5 * (seconds(s.host_sent) + seconds(s.host_received)) - double(reference_us) * 1e-6;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double dn = double(n);
  const double var = sxx - sx * sx / dn;
  double slope = 1.0;
  // A drift needs a spread of device times well above the exchange noise: over a short span
  // the slope would be mostly noise, worse than assuming none (crystals are within ~100 ppm).
  double first_us = double(ring_[order_[0]].device_us), last_us = first_us;
  for (std::size_t j = 0; j < n; ++j) {
    first_us = std::min(first_us, double(ring_[order_[j]].device_us));
    last_us = std::max(last_us, double(ring_[order_[j]].device_us));
  }
  if ((last_us - first_us) * 1e-6 >= min_drift_span_s_ && var > 0) {
    slope = (sxy - sx * sy / dn) / var;
  }
  const double intercept = (sy - slope * sx) / dn;
  double ss = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const ClockSample& s = ring_[order_[j]];
    const double x = (double(s.device_us) - double(reference_us)) * 1e-6;
    const double y =
        0.5 * (seconds(s.host_sent) + seconds(s.host_received)) - double(reference_us) * 1e-6;
    const double r = y - (intercept + slope * x);
    ss += r * r;
  }
  ClockEstimate e;
  e.valid = true;
  e.samples = int(n);
  e.reference_us = reference_us;
  e.offset_s = intercept;
  e.drift_ppm = (1.0 / slope - 1.0) * 1e6;  // device seconds per host second, less 1
  e.residual_rms_s = std::sqrt(ss / dn);
  e.best_half_rtt_s = 0.5 * double(rtt(order_[0]).count()) * 1e-9;
  e.uncertainty_s = std::hypot(e.residual_rms_s, e.best_half_rtt_s);
  estimate_ = e;
}

uint64_t SequenceUnwrapper::unwrap(uint32_t value) {
  if (!started_) {
    started_ = true;
    last_ = value;
    return last_;
  }
  const uint32_t low = uint32_t(last_ & 0xFFFFFFFFu);
  const int32_t step = int32_t(value - low);
  last_ = uint64_t(int64_t(last_) + step);
  return last_;
}

}  // namespace fringe::sync
