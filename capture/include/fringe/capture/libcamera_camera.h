// A libcamera camera as a live frame source (Raspberry Pi cameras, CSI sensors behind an ISP,
// UVC cameras, anything libcamera has a pipeline handler for).
//
// One stream at the requested size and format; its buffers are allocated once by libcamera's
// FrameBufferAllocator and mapped once; one request per buffer, created at start and reused
// (Request::reuse) for the whole session. libcamera completes requests on its own thread,
// which only puts the request on a fixed ring; read() (the pipeline's capture thread) takes it,
// writes the luma into the pooled frame and queues the request again at once.
//
// Formats, best first when none is asked for: R8 (mono), R12, R10, YUYV, UYVY, NV12, NV21,
// YUV420, YVU420, BGR888, RGB888, MJPEG (the same conversions as the V4L2 source).
// Sequence numbers are the buffers' (a jump is a dropped frame; a repeat is renumbered and counted); the timestamp is the request's
// SensorTimestamp (start of exposure, CLOCK_MONOTONIC) when the pipeline handler reports it,
// else the buffer's.
//
// Controls: exposure (us, turns auto exposure off), analogue gain, and the frame rate as a
// FrameDurationLimits pair; a control the camera lacks is an error naming what it has.
//
// Threading: one thread calls read()/skip(); stop() may be called from any thread.
// libcamera allows one CameraManager per process: one LibcameraCamera at a time, and not
// while listLibcameraCameras() runs.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fringe/capture/frame_source.h"
#include "fringe/capture/sequence_counts.h"

namespace fringe::capture {

struct LibcameraStreamFormat {
  std::string format;  // libcamera's name, e.g. "BGR888"
  bool usable = false;
  int min_width = 0, min_height = 0, max_width = 0, max_height = 0;
  std::vector<std::pair<int, int>> sizes;  // the discrete sizes it lists, if any
};

struct LibcameraInfo {
  int index = 0;   // 1-based, as libcamera's cam lists them
  std::string id;  // e.g. "platform/vimc.0 Sensor B"
  std::string model;
  std::vector<LibcameraStreamFormat> formats;  // of a video-recording stream
  std::vector<std::string> controls;           // the controls it takes, by libcamera's names
};

// The cameras libcamera finds. Errors: the camera manager does not start.
Result<std::vector<LibcameraInfo>> listLibcameraCameras();

struct LibcameraOptions {
  std::string camera;         // an id, or an index from 1 (listLibcameraCameras)
  int width = 0, height = 0;  // 0, 0: the pipeline handler's default
  std::string format;         // "": the best Fringe reads; else a libcamera name ("YUYV")
  int buffers = 4;
  double fps = 0;           // 0: the camera's default; else FrameDurationLimits = 1e6/fps us
  int64_t exposure_us = 0;  // 0: automatic; else manual (AeEnable off, ExposureTime)
  double gain = 0;          // 0: automatic; else AnalogueGain
  int frames_per_pattern = 1, first_phase_frame = 0, pattern_count = 3;  // as V4l2Options
  double stall_timeout_s = 5.0;
  std::vector<std::string> check() const;
};

// gaps, missing, repeated: SequenceCounts (sequence_counts.h).
struct LibcameraStats : SequenceCounts {
  uint64_t frames = 0, failed = 0;
  uint64_t sensor_timestamps = 0;  // frames stamped with SensorTimestamp
  double convert_seconds = 0;
};

// Opened by LibcameraCamera::open(); the implementation (the camera manager, the requests and
// their buffers, the MJPEG decoder thread) is private to capture/.
class LibcameraCamera : public FrameSource {
 public:
  static Result<std::unique_ptr<LibcameraCamera>> open(const LibcameraOptions& options);
  LibcameraCamera(const LibcameraCamera&) = delete;
  LibcameraCamera& operator=(const LibcameraCamera&) = delete;

  bool live() const override { return true; }
  virtual const LibcameraStats& stats() const = 0;
  virtual const std::string& pixelFormat() const = 0;

 protected:
  LibcameraCamera() = default;
};

}  // namespace fringe::capture
