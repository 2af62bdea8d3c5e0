// A V4L2 camera as a live frame source (Linux UVC webcams, PS3Eye-class USB cameras, industrial
// USB3 cameras with V4L2 drivers, CSI sensors behind a simple V4L2 node).
//
// Streaming, zero-copy for mono formats: when the frame is GREY or Y16 with rows packed, the
// driver writes straight into the pipeline's pooled frames (V4L2 user-pointer buffers): the
// camera holds `buffers` pooled frames queued in the device, and each dequeued frame is
// swapped for a fresh one from the pool (exchange()), which is queued in its place — no copy.
// Otherwise (a conversion is needed, padded rows, or a driver without user pointers):
// memory-mapped driver buffers, requested once at open; each frame is dequeued, its luma
// written into the pooled frame and the buffer queued again at once. Either way the driver
// never runs short because the pipeline is busy; frames the pipeline has no room for are
// dequeued and given straight back (skip()), so their sequence numbers are used up and the gap
// shows downstream.
//
// Formats, best first when none is asked for: GREY (8-bit mono), Y16, Y12, Y10 (mono, shifted
// to the MSB-aligned 16-bit frames the decoder reads), YUYV/UYVY (the luma bytes), NV12/NV21/
// YU12/YV12 (the luma plane), RGB3/BGR3 (BT.601 luma), MJPG (decoded to grey with OpenCV on a
// thread of the camera's own, one frame behind, so the capture thread only copies the bytes).
// Colour formats are reduced to luma: the decoder reads one plane.
//
// Sequence numbers are the driver's (32-bit, extended to 64 across wraps); a jump is a dropped
// frame; a number the driver repeats is renumbered (strictly increasing) and counted.
// Timestamps are the driver's when it says they are CLOCK_MONOTONIC (with the start-of-exposure /
// end-of-frame flag carried into the frame), else the dequeue time. A driver's
// end-of-frame stamp may be later than the dequeue (vivid does this): counted, never clamped.
//
// Errors: the device vanishing (ENODEV, EIO) ends read() with a one-line error that names the
// device; open() names what is wrong with a path, a device, a format, a size or a rate, and
// lists what is supported.
//
// Threading: one thread calls read()/skip(); stop() may be called from any thread and wakes a
// waiting read() at once (an eventfd in the same poll).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fringe/capture/frame_source.h"
#include "fringe/capture/sequence_counts.h"

namespace fringe::capture {

struct V4l2Control {
  uint32_t id = 0;
  std::string name;  // the driver's name, lower case, spaces as '_' (e.g. "exposure_time_absolute")
  std::string type;  // "int", "bool", "menu", "button", "int64", ...
  int64_t minimum = 0, maximum = 0, step = 0, default_value = 0, value = 0;
  bool read_only = false, inactive = false;
  std::vector<std::pair<int64_t, std::string>> menu;  // menu controls: value, name
};

struct V4l2FrameSize {
  int width = 0, height = 0;  // discrete; for stepwise sizes the maximum
  bool stepwise = false;
  int min_width = 0, min_height = 0, step_width = 0, step_height = 0;
  std::vector<double> rates;  // frames per second, discrete intervals
};

struct V4l2Format {
  uint32_t fourcc = 0;
  std::string fourcc_text;  // "GREY", "YUYV", ...
  std::string description;
  bool usable = false;  // Fringe can read it
  std::vector<V4l2FrameSize> sizes;
};

struct V4l2DeviceInfo {
  std::string path, driver, card, bus;
  bool capture = false;  // a single-planar video capture device with streaming I/O
  std::vector<V4l2Format> formats;
  std::vector<V4l2Control> controls;
};

// Every /dev/video* that is a capture device (others are skipped), by path. Errors only for
// an unreadable /dev; no devices is an empty list.
std::vector<V4l2DeviceInfo> listV4l2Cameras();
// One device, described in full. Errors: no such file, not a V4L2 device, permission denied.
Result<V4l2DeviceInfo> describeV4l2Device(const std::string& path);

std::string fourccText(uint32_t fourcc);
// "GREY, Y16, ...": the formats Fringe reads, best first.
std::string readableFormats();
// Fringe's formats by name ("GREY", "Y16", "Y10", "Y12", "YUYV", "UYVY", "NV12", "NV21",
// "YU12", "YV12", "RGB3", "BGR3", "MJPG"); 0 for anything else.
uint32_t fourccFromText(const std::string& text);

// Writes one driver buffer's luma into `frame` (pixels8 or pixels16, allocated at width x
// height by the caller; bit_depth set here). `bytesperline` is the driver's row pitch of the
// first plane. Errors: a buffer shorter than the format needs, an undecodable MJPEG frame.
Status convertV4l2Buffer(uint32_t fourcc, const uint8_t* data, std::size_t bytes, int width,
                         int height, int bytesperline, Frame& frame);
// The bit depth the frames of a format have (8, 10, 12 or 16).
int v4l2BitDepth(uint32_t fourcc);

struct V4l2Options {
  std::string device = "/dev/video0";
  int width = 0, height = 0;  // 0, 0: the device's current size
  double fps = 0;             // 0: the device's current rate
  std::string format;         // "": the best Fringe can read (see above); or a name
  int buffers = 4;            // driver buffers (2..32)
  // Controls set before streaming, by name or numeric id, e.g. {"exposure_time_absolute", 100},
  // {"auto_exposure", 1}. A name the device lacks is an error listing its controls.
  std::vector<std::pair<std::string, int64_t>> controls;
  // Which pattern a frame shows, until sync/ knows better: the projector runs free at the
  // camera's rate, each pattern held frames_per_pattern frames; driver sequence s shows
  // pattern ((s - first_phase_frame) / frames_per_pattern) mod pattern_count.
  int frames_per_pattern = 1;
  int first_phase_frame = 0;
  int pattern_count = 3;
  // read() gives up with an error after this long without a frame (0: waits for ever, e.g.
  // for an external trigger).
  double stall_timeout_s = 5.0;
  // Stream mono frames straight into the pipeline's frames where the driver can (false:
  // always memory-mapped driver buffers and one copy).
  bool zero_copy = true;
  // After an unplug (ENODEV, EIO): wait up to this long for the device to come back and go on
  // streaming (the outage shows as a sequence gap); 0: stop with the error at once.
  double reconnect_s = 0;
  std::vector<std::string> check() const;
};

// gaps, missing, repeated: SequenceCounts (sequence_counts.h).
struct V4l2Stats : SequenceCounts {
  uint64_t frames = 0;           // dequeued
  uint64_t late_timestamps = 0;  // device timestamp after the dequeue time
  uint64_t corrupt = 0;          // buffers the driver flagged, or that did not decode: dropped
  uint64_t bytes_converted = 0;  // luma bytes written into pool frames
  uint64_t zero_copy_frames = 0;
  uint64_t disconnects = 0, reconnects = 0;  // frames the driver wrote straight into a pooled frame
  double convert_seconds = 0;  // time spent writing them (the per-frame capture overhead)
};

// Opened by V4l2Camera::open(); the implementation (the device, its buffers, the MJPEG decoder
// thread) is private to capture/.
class V4l2Camera : public FrameSource {
 public:
  static Result<std::unique_ptr<V4l2Camera>> open(const V4l2Options& options);
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  bool live() const override { return true; }
  // read() copies the frame into `frame` (zero-copy mode: from a frame of the camera's own pool).
  // counters(): frames, gaps, missing, repeated, late_timestamps, corrupt, zero_copy_frames,
  // copy_ms_per_frame.
  virtual bool zeroCopy() const = 0;
  virtual uint32_t fourcc() const = 0;
  virtual TimestampSource timestampSource() const = 0;
  // Counters; read them on the capture thread or after it has stopped.
  virtual const V4l2Stats& stats() const = 0;

 protected:
  V4l2Camera() = default;
};

}  // namespace fringe::capture
