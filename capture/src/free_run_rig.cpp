// The virtual rig with a free-running camera; see free_run_rig.h.
#include "fringe/capture/free_run_rig.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

namespace fringe::capture {
namespace {

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::nanoseconds(int64_t(std::llround(s * 1e9)));
}

}  // namespace

std::vector<std::string> FreeRunOptions::check() const {
  std::vector<std::string> p;
  if (!(display_hz >= 1 && display_hz <= 1000))
    p.push_back("the display rate must be 1 to 1000 Hz");
  if (!(camera_fps >= 1 && camera_fps <= 1000))
    p.push_back("the camera rate must be 1 to 1000 fps");
  if (!(exposure_s > 0 && exposure_s <= 1.0 / camera_fps)) {
    p.push_back("the exposure must be above 0 and at most one camera frame period");
  }
  if (!(latency_s >= 0 && latency_s <= 1.0)) p.push_back("the latency must be 0 to 1 s");
  if (!(camera_phase_s >= 0 && camera_phase_s <= 1.0))
    p.push_back("the camera phase must be 0 to 1 s");
  if (!(flip_jitter_s >= 0 && flip_jitter_s <= 0.01))
    p.push_back("the flip jitter must be 0 to 10 ms");
  if (missed_vsync_every < 0) p.push_back("missed_vsync_every must be 0 (never) or more");
  if (loop_frames < 1 || loop_frames > 1000) p.push_back("loop frames must be 1..1000");
  return p;
}

Result<std::unique_ptr<FreeRunRig>> FreeRunRig::create(const decode::RigCalibration& rig,
                                                       const SceneSpec& scene,
                                                       const PhotometricOptions& photometric,
                                                       std::vector<Image<float>> patterns,
                                                       const FreeRunOptions& options,
                                                       FlipCallback on_flip) {
  if (const auto problems = options.check(); !problems.empty()) {
    return invalidArgument("free-running rig: " + joinProblems(problems));
  }
  if (patterns.empty()) return invalidArgument("free-running rig: no patterns");
  for (int p : options.program) {
    if (p < 0 || p >= int(patterns.size())) {
      return invalidArgument("free-running rig: the flip program names pattern " +
                             std::to_string(p) + " of " + std::to_string(patterns.size()));
    }
  }
  auto made = VirtualRig::create(rig, scene, photometric);
  if (!made) return made.status();
  std::unique_ptr<FreeRunRig> r(new FreeRunRig());
  r->rig_ = std::move(made.value());
  r->options_ = options;
  r->on_flip_ = std::move(on_flip);
  r->pattern_count_ = int(patterns.size());
  r->bit_depth_ = photometric.bit_depth;
  r->rng_.seed(options.seed);
  r->mix_.resize(patterns.size());
  const int w = rig.camera.width, h = rig.camera.height;
  Image<uint8_t> out8(r->bit_depth_ == 8 ? w : 0, r->bit_depth_ == 8 ? h : 0);
  Image<uint16_t> out16(r->bit_depth_ == 8 ? 0 : w, r->bit_depth_ == 8 ? 0 : h);
  for (int f = 0; f < options.loop_frames; ++f) {
    for (const auto& pattern : patterns) {
      r->renders_.emplace_back(w, h);
      Image<float>& dst = r->renders_.back();
      if (r->bit_depth_ == 8) {
        FRINGE_RETURN_IF_ERROR(r->rig_->render(f, pattern.cview(), out8.view()));
        for (std::size_t i = 0; i < out8.pixelCount(); ++i) dst.data()[i] = float(out8.data()[i]);
      } else {
        FRINGE_RETURN_IF_ERROR(r->rig_->render(f, pattern.cview(), out16.view()));
        for (std::size_t i = 0; i < out16.pixelCount(); ++i) dst.data()[i] = float(out16.data()[i]);
      }
    }
  }
  return r;
}

SourceFormat FreeRunRig::format() const {
  const auto& c = rig_->calibration().camera;
  return {c.width, c.height, bit_depth_, options_.paced ? options_.camera_fps : 0.0};
}

std::string FreeRunRig::describe() const {
  std::ostringstream s;
  s << "virtual rig, free-running camera at " << options_.camera_fps << " fps beside a "
    << options_.display_hz << " Hz projector (exposure " << options_.exposure_s * 1e3
    << " ms, latency " << options_.latency_s * 1e3 << " ms)";
  return s.str();
}

bool FreeRunRig::missedBefore(uint64_t k) const {
  const auto n = uint64_t(options_.missed_vsync_every);
  return n > 0 && k > 0 && k % n == 0;
}

MonotonicTime FreeRunRig::flipTime(uint64_t k) const {
  const auto n = uint64_t(options_.missed_vsync_every);
  const uint64_t vsyncs = k + (n > 0 ? k / n : 0);
  return t0_ + seconds(double(vsyncs) / options_.display_hz);
}

int FreeRunRig::patternOf(uint64_t k) const {
  if (options_.program.empty()) return int(k % uint64_t(pattern_count_));
  return options_.program[std::size_t(k % options_.program.size())];
}

MonotonicTime FreeRunRig::exposureStart(uint64_t s) const {
  return t0_ + seconds(options_.camera_phase_s + double(s) / options_.camera_fps);
}

void FreeRunRig::announceFlipsUntil(MonotonicTime t) {
  std::normal_distribution<double> jitter(0.0, options_.flip_jitter_s);
  while (flipTime(next_flip_) <= t) {
    const double j = options_.flip_jitter_s > 0 ? jitter(rng_) : 0.0;
    if (on_flip_) {
      on_flip_(next_flip_, patternOf(next_flip_), flipTime(next_flip_) + seconds(j),
               missedBefore(next_flip_));
    }
    ++next_flip_;
  }
}

// Each pattern's share of frame s's exposure (out[pattern_count_]); the screen is dark before
// the first flip, so the shares may sum to less than 1. Returns the flip with the largest share.
uint64_t FreeRunRig::exposureShares(uint64_t s, float* out) const {
  std::fill(out, out + pattern_count_, 0.0f);
  const MonotonicTime from_t = exposureStart(s) - seconds(options_.latency_s);
  const MonotonicTime to_t = from_t + seconds(options_.exposure_s);
  // Flips are a vsync or two apart: walk back from the estimate to the one on screen.
  int64_t k = int64_t(std::floor(std::chrono::duration<double>(from_t - t0_).count() *
                                 options_.display_hz)) +
              1;
  k = std::max<int64_t>(k, 0);
  while (k > 0 && flipTime(uint64_t(k)) > from_t) --k;
  uint64_t dominant = uint64_t(k);
  float best = 0;
  for (;; ++k) {
    const MonotonicTime a = std::max(from_t, flipTime(uint64_t(k)));
    const MonotonicTime b = std::min(to_t, flipTime(uint64_t(k) + 1));
    if (b > a) {
      const float share = float(std::chrono::duration<double>(b - a).count() / options_.exposure_s);
      out[patternOf(uint64_t(k))] += share;
      if (share > best) {
        best = share;
        dominant = uint64_t(k);
      }
    }
    if (flipTime(uint64_t(k) + 1) >= to_t) break;
  }
  return dominant;
}

ExposureContent FreeRunRig::content(uint64_t sequence) const {
  ExposureContent c;
  if (!started_) return c;
  std::vector<float> share(static_cast<std::size_t>(pattern_count_));
  c.flip = exposureShares(sequence, share.data());
  for (int p = 0; p < pattern_count_; ++p) {
    if (share[std::size_t(p)] > c.share) {
      c.share = share[std::size_t(p)];
      c.pattern = p;
    }
  }
  return c;
}

Result<ReadOutcome> FreeRunRig::next(Frame* frame) {
  if (stopped_.load()) return ReadOutcome::kStopped;
  if (options_.frame_limit > 0 && next_sequence_ >= options_.frame_limit) {
    return ReadOutcome::kEndOfStream;
  }
  if (!started_) {
    t0_ = monotonicNow() +
          (options_.paced ? std::chrono::milliseconds(50) : std::chrono::milliseconds(0));
    started_ = true;
  }
  const uint64_t s = next_sequence_;
  const MonotonicTime start = exposureStart(s);
  const MonotonicTime exposure_end = start + seconds(options_.exposure_s);
  if (options_.paced) {
    const MonotonicTime due = exposure_end + std::chrono::milliseconds(2);  // readout
    for (;;) {
      if (stopped_.load()) return ReadOutcome::kStopped;
      const auto now = monotonicNow();
      if (now >= due) break;
      std::this_thread::sleep_for(
          std::min<std::chrono::nanoseconds>(due - now, std::chrono::milliseconds(5)));
    }
  }
  // The projector thread has announced every flip up to about now.
  announceFlipsUntil(exposure_end - seconds(options_.latency_s) +
                     seconds(2.0 / options_.display_hz));
  ++next_sequence_;
  if (frame == nullptr) return ReadOutcome::kFrame;
  frame->info.sequence = s;
  frame->info.pattern_count = pattern_count_;
  frame->info.pattern_index = -1;  // for the matcher to find out
  frame->info.timestamp = start;
  frame->info.timestamp_source = TimestampSource::kSimulated;
  frame->info.bit_depth = bit_depth_;
  exposureShares(s, mix_.data());
  const std::size_t loop = std::size_t(s % uint64_t(options_.loop_frames));
  const std::size_t n = std::size_t(format().width) * std::size_t(format().height);
  const float scale_max = bit_depth_ == 8 ? 255.0f : 65535.0f;
  for (std::size_t i = 0; i < n; ++i) {
    float v = 0;
    for (int p = 0; p < pattern_count_; ++p) {
      if (mix_[std::size_t(p)] > 0) {
        v += mix_[std::size_t(p)] *
             renders_[loop * std::size_t(pattern_count_) + std::size_t(p)].data()[i];
      }
    }
    v = std::clamp(std::nearbyint(v), 0.0f, scale_max);
    if (bit_depth_ == 8) {
      frame->pixels8.data()[i] = uint8_t(v);
    } else {
      frame->pixels16.data()[i] = uint16_t(v);
    }
  }
  return ReadOutcome::kFrame;
}

Result<ReadOutcome> FreeRunRig::read(Frame& frame) {
  const auto& c = rig_->calibration().camera;
  if (frame.width() != c.width || frame.height() != c.height) {
    return invalidArgument("the frame buffer does not match the virtual camera's size");
  }
  return next(&frame);
}

Result<ReadOutcome> FreeRunRig::skip() {
  return next(nullptr);
}

Result<const GroundTruth*> FreeRunRig::truth(uint64_t sequence) {
  return rig_->truth(int(sequence % uint64_t(options_.loop_frames)));
}

}  // namespace fringe::capture
