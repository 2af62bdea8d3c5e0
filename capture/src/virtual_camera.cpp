// The virtual rig as a live camera; see virtual_camera.h.
#include "fringe/capture/virtual_camera.h"

#include <algorithm>
#include <cstring>
#include <sstream>
#include <thread>

namespace fringe::capture {

std::vector<std::string> VirtualCameraOptions::check() const {
  std::vector<std::string> problems;
  if (!(fps > 0.0 && fps <= 100000.0))
    problems.push_back("camera rate must be above 0 and at most 100000 frames per second");
  if (loop_frames < 1 || loop_frames > 10000) problems.push_back("loop frames must be 1..10000");
  return problems;
}

Result<std::unique_ptr<VirtualCamera>> VirtualCamera::create(const decode::RigCalibration& rig,
                                                             const SceneSpec& scene,
                                                             const PhotometricOptions& photometric,
                                                             std::vector<Image<float>> patterns,
                                                             const VirtualCameraOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  if (patterns.empty()) return invalidArgument("the virtual camera needs at least one pattern");
  auto made = VirtualRig::create(rig, scene, photometric);
  if (!made) return made.status();
  std::unique_ptr<VirtualCamera> camera(new VirtualCamera());
  camera->rig_ = std::move(made.value());
  camera->options_ = options;
  camera->patterns_ = std::move(patterns);
  camera->bit_depth_ = photometric.bit_depth;
  const int w = rig.camera.width, h = rig.camera.height;
  for (int f = 0; f < options.loop_frames; ++f) {
    const ImageView<const float> pattern =
        camera->patterns_[std::size_t(f) % camera->patterns_.size()].cview();
    if (camera->bit_depth_ == 8) {
      camera->loop8_.emplace_back(w, h);
      FRINGE_RETURN_IF_ERROR(camera->rig_->render(f, pattern, camera->loop8_.back().view()));
    } else {
      camera->loop16_.emplace_back(w, h);
      FRINGE_RETURN_IF_ERROR(camera->rig_->render(f, pattern, camera->loop16_.back().view()));
    }
  }
  return camera;
}

SourceFormat VirtualCamera::format() const {
  const auto& c = rig_->calibration().camera;
  return {c.width, c.height, bit_depth_, options_.paced ? options_.fps : 0.0};
}

std::string VirtualCamera::describe() const {
  std::ostringstream s;
  const auto f = format();
  s << "virtual rig " << f.width << "x" << f.height << " " << f.bit_depth << "-bit at "
    << options_.fps << " fps (" << options_.loop_frames << " frames rendered ahead)";
  return s.str();
}

Result<ReadOutcome> VirtualCamera::waitForFrameTime() {
  if (stopped_.load()) return ReadOutcome::kStopped;
  if (options_.frame_limit > 0 && next_sequence_ >= options_.frame_limit)
    return ReadOutcome::kEndOfStream;
  const auto period = std::chrono::nanoseconds(int64_t(1e9 / options_.fps));
  if (next_sequence_ == 0) start_ = monotonicNow();
  due_ = start_ + period * int64_t(next_sequence_);
  if (options_.paced) {
    // Sleep in short slices so stop() is honoured within a few milliseconds.
    for (;;) {
      if (stopped_.load()) return ReadOutcome::kStopped;
      const auto now = monotonicNow();
      if (now >= due_) break;
      std::this_thread::sleep_for(
          std::min<std::chrono::nanoseconds>(due_ - now, std::chrono::milliseconds(5)));
    }
  }
  return ReadOutcome::kFrame;
}

Result<ReadOutcome> VirtualCamera::read(Frame& frame) {
  auto ready = waitForFrameTime();
  if (!ready || *ready != ReadOutcome::kFrame) return ready;
  const std::size_t loop = std::size_t(next_sequence_ % uint64_t(options_.loop_frames));
  frame.info.sequence = next_sequence_;
  frame.info.pattern_count = int(patterns_.size());
  frame.info.pattern_index = int(next_sequence_ % patterns_.size());
  frame.info.timestamp = options_.paced ? due_ : monotonicNow();
  frame.info.bit_depth = bit_depth_;
  if (bit_depth_ == 8) {
    const Image<uint8_t>& src = loop8_[loop];
    if (frame.pixels8.width() != src.width() || frame.pixels8.height() != src.height()) {
      return invalidArgument("the frame buffer does not match the virtual camera's size");
    }
    std::memcpy(frame.pixels8.data(), src.data(), src.pixelCount());
  } else {
    const Image<uint16_t>& src = loop16_[loop];
    if (frame.pixels16.width() != src.width() || frame.pixels16.height() != src.height()) {
      return invalidArgument("the frame buffer does not match the virtual camera's size");
    }
    std::memcpy(frame.pixels16.data(), src.data(), src.pixelCount() * sizeof(uint16_t));
  }
  ++next_sequence_;
  return ReadOutcome::kFrame;
}

Result<ReadOutcome> VirtualCamera::skip() {
  auto ready = waitForFrameTime();
  if (!ready || *ready != ReadOutcome::kFrame) return ready;
  ++next_sequence_;
  return ReadOutcome::kFrame;
}

Result<const GroundTruth*> VirtualCamera::truth(uint64_t sequence) {
  return rig_->truth(int(sequence % uint64_t(options_.loop_frames)));
}

}  // namespace fringe::capture
