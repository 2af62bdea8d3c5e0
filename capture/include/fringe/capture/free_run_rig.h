// The virtual rig as software sync sees it: a projector on its own display clock and a camera
// that runs free beside it. Nothing ties the camera's frames to the patterns; each frame
// integrates whatever was on screen during its exposure (a blend of two patterns when the
// exposure spans a flip), is stamped on the camera's clock, and carries no pattern index
// (-1): working out which pattern it saw is the frame matcher's job (sync/frame_matcher.h).
//
// Timing model, on the monotonic clock:
//   flip k happens at T_k = t0 + k / display_hz (one display period later for every missed
//     vsync so far); the software records it at T_k + jitter (Gaussian, flip_jitter_s) and
//     on_flip is called with that recorded time, in flip order;
//   the pattern of flip k is seen by the camera from T_k + latency_s to T_{k+1} + latency_s;
//   camera frame s exposes from e_s = t0 + camera_phase_s + s / camera_fps for exposure_s and
//     is stamped e_s (start of exposure).
// Flips are announced ahead of the frame that needs them (up to two display periods past its
// exposure), as a real projector thread would have published them by the time the frame
// reached the host.
//
// Content: the patterns follow `program` (pattern per flip, cycling; default 0, 1, ..., n-1);
// the frames of one motion loop are rendered for every pattern when the source is made, and a
// frame mixes them by exposure overlap. Threading: as FrameSource.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "fringe/capture/frame_source.h"
#include "fringe/capture/virtual_rig.h"

namespace fringe::capture {

struct FreeRunOptions {
  double display_hz = 60.0;
  double camera_fps = 60.0;
  double camera_phase_s = 0.004;  // first exposure start after the first flip
  double exposure_s = 0.008;
  double latency_s = 0.030;       // recorded flip time to the new pattern in the camera's view
  double flip_jitter_s = 0.0002;  // the recorded flip times' scatter
  int missed_vsync_every = 0;     // the projector misses a vsync every N flips (0: never)
  std::vector<int> program;       // pattern per flip, cycling; empty: 0..patterns-1
  int loop_frames = 12;
  uint64_t frame_limit = 0;  // 0: until stopped
  bool paced = true;         // false: frames as fast as read (timestamps still simulated)
  uint32_t seed = 1;
  std::vector<std::string> check() const;
};

// What frame s really saw (for tests and reports).
struct ExposureContent {
  int pattern = -1;    // the pattern with the largest share of the exposure
  double share = 0.0;  // its share, 0..1 (1: one pattern only)
  uint64_t flip = 0;   // the flip that showed it
};

class FreeRunRig : public FrameSource {
 public:
  using FlipCallback =
      std::function<void(uint64_t flip, int pattern, MonotonicTime recorded, bool missed)>;
  static Result<std::unique_ptr<FreeRunRig>> create(const decode::RigCalibration& rig,
                                                    const SceneSpec& scene,
                                                    const PhotometricOptions& photometric,
                                                    std::vector<Image<float>> patterns,
                                                    const FreeRunOptions& options,
                                                    FlipCallback on_flip);

  SourceFormat format() const override;
  bool live() const override { return options_.paced; }
  Result<ReadOutcome> read(Frame& frame) override;
  Result<ReadOutcome> skip() override;
  void stop() override { stopped_.store(true); }
  std::string describe() const override;

  ExposureContent content(uint64_t sequence) const;
  Result<const GroundTruth*> truth(uint64_t sequence);
  int loopFrames() const { return options_.loop_frames; }

 private:
  FreeRunRig() = default;
  MonotonicTime flipTime(uint64_t k) const;  // true time T_k
  bool missedBefore(uint64_t k) const;       // flip k came a vsync late
  int patternOf(uint64_t k) const;
  MonotonicTime exposureStart(uint64_t s) const;
  uint64_t exposureShares(uint64_t s, float* out) const;
  void announceFlipsUntil(MonotonicTime t);
  Result<ReadOutcome> next(Frame* frame);

  std::unique_ptr<VirtualRig> rig_;
  FreeRunOptions options_;
  FlipCallback on_flip_;
  int pattern_count_ = 0;
  int bit_depth_ = 8;
  // renders_[loop * pattern_count_ + pattern]: the rendered frames' grey levels
  std::vector<Image<float>> renders_;
  std::vector<float> mix_;  // scratch: one frame's weights per pattern
  MonotonicTime t0_{};
  bool started_ = false;
  uint64_t next_sequence_ = 0, next_flip_ = 0;
  std::mt19937 rng_;
  std::atomic<bool> stopped_{false};
};

}  // namespace fringe::capture
