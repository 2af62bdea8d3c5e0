// The virtual rig as a live camera: frames at a fixed rate, paced by a virtual vsync clock, the
// projector stepping through its pattern cycle one pattern per frame, the scene moving.
//
// Ray casting a frame costs far more than a frame period, so the frames of one motion loop
// (loop_frames, e.g. one sway period of a turning head) are rendered when the camera is made
// and played back in real time; frame s shows loop frame s mod loop_frames, with pattern s mod
// pattern count, stamped at its vsync time. The loop should be a multiple of the pattern
// count and of the scene's motion period so playback has no seam.
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include "fringe/capture/frame_source.h"
#include "fringe/capture/virtual_rig.h"

namespace fringe::capture {

struct VirtualCameraOptions {
  double fps = 60.0;
  int loop_frames = 12;      // frames rendered ahead (noise differs between them)
  uint64_t frame_limit = 0;  // frames to deliver; 0 = until stopped
  bool paced = true;         // false: deliver as fast as read (tests, benchmarks of decode)
  std::vector<std::string> check() const;
};

class VirtualCamera : public FrameSource {
 public:
  // `patterns`: the projector's cycle (projector-sized, values 0..1). Renders the loop now.
  static Result<std::unique_ptr<VirtualCamera>> create(const decode::RigCalibration& rig,
                                                       const SceneSpec& scene,
                                                       const PhotometricOptions& photometric,
                                                       std::vector<Image<float>> patterns,
                                                       const VirtualCameraOptions& options);

  SourceFormat format() const override;
  bool live() const override { return options_.paced; }
  Result<ReadOutcome> read(Frame& frame) override;
  Result<ReadOutcome> skip() override;
  void stop() override { stopped_.store(true); }
  std::string describe() const override;

  // Ground truth of the frame with this sequence number (its loop frame). Not thread-safe
  // with itself; independent of read().
  Result<const GroundTruth*> truth(uint64_t sequence);
  int loopFrames() const { return options_.loop_frames; }
  int patternCount() const { return int(patterns_.size()); }

 private:
  VirtualCamera() = default;
  Result<ReadOutcome> waitForFrameTime();

  std::unique_ptr<VirtualRig> rig_;
  VirtualCameraOptions options_;
  std::vector<Image<float>> patterns_;
  std::vector<Image<uint8_t>> loop8_;
  std::vector<Image<uint16_t>> loop16_;
  int bit_depth_ = 8;
  uint64_t next_sequence_ = 0;
  MonotonicTime start_{};
  MonotonicTime due_{};
  std::atomic<bool> stopped_{false};
};

}  // namespace fringe::capture
