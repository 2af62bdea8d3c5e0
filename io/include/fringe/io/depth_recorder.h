// The pipeline's recording sink: depth video into MCAP files (mcap.h) that ROS 2 tools and
// Foxglove open directly, written on its own thread so decoding never waits for the disk.
//
// Channels (ROS 2 schemas, CDR encoding; sensor_msgs/msg/Image):
//   /fringe/depth       32FC1 metres (REP 118, NaN = no depth), or 16UC1 in units of
//                       depth_scale_mm (0 = no depth; 1 mm by default, as ROS reads 16UC1)
//   /fringe/confidence  32FC1, 0..1
//   /fringe/texture     mono8
//   /fringe/raw         the camera's fringe frames (mono8 / mono16), every one the pipeline
//                       saw, on request: `fringe run --source recording:FILE` decodes them
//                       again with other settings; /fringe/raw_info (JSON) says which pattern
//                       each shows
//   /fringe/points      sensor_msgs/msg/PointCloud2 (x y z float32 metres, rgb), on request
//   /fringe/camera_info sensor_msgs/msg/CameraInfo (plumb_bob) with each frame, when the camera
//                       model is given: Foxglove and RViz unproject the depth image with it
//   /fringe/events      JSON, one object per event: "gap" (camera frames without a depth
//                       frame, with their sequence numbers), "recorder_drop" / "raw_drop"
//                       (frames the disk could not keep up with, with their sequence numbers),
//                       "write_error", "segment_end", "stop" (the reason and the pipeline's
//                       totals by reason)
// Each depth frame is written as its own chunks: depth, confidence and camera info in one
// (depth_compression), the point cloud in the next (points_compression: none by default, as
// float coordinates gain about 4 % from zstd for a quarter of the writer's time), texture and
// raw frames in the last (image_compression), each CRC-checked. The calibration (YAML) and the run configuration (JSON) are attachments of
// every segment; the rig size and units are metadata.
//
// Segments: with segment_bytes or segment_seconds set, the recording is a numbered series of
// complete MCAP files, <stem>_0.mcap, <stem>_1.mcap, ... (rosbag2's naming); each starts
// with its own schemas, channels and attachments and opens on its own.
//
// Durability: fdatasync every `sync_every_frames` frames, on a thread of its own so the writer
// goes on writing meanwhile (a sync point reached while the previous sync still runs is
// skipped: the next covers it); durableFrames() is the watermark — a crash or kill keeps at
// least that many frames, recoverable with `fringe recover`. Space is
// preallocated with room kept to close the file, so a full disk stops the recording with a
// closed, indexed file. Any write error (disk full, EIO) stops the recorder: the error is kept,
// later frames are counted as not recorded, the stop is recorded when the disk still allows it,
// and what was written stays readable (`fringe recover` rebuilds an index the disk would not
// take). The rest of the pipeline carries on.
//
// Queues: drop-oldest and count when live (the memory cap bounds them), block when offline.
// Raw frames are copied into the recorder's own buffers (allocated in start()) so the
// camera's buffers go straight back to the camera.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fringe/core/bounded_queue.h"
#include "fringe/core/frame.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/io/mcap.h"

namespace fringe::io {

enum class DepthEncoding { kFloatMetres, kUint16 };

struct RecorderOptions {
  std::string path;
  int width = 0, height = 0;  // the depth (and camera) frame size
  // The queue's bound: queue_frames, fewer when memory_cap_bytes is set and that many frames
  // would not fit in it (never fewer than 2).
  std::size_t queue_frames = 16;
  std::size_t memory_cap_bytes = 0;
  QueuePolicy policy = QueuePolicy::kDropOldest;
  int sync_every_frames = 15;
  mcap::Compression depth_compression = mcap::Compression::kZstd;
  mcap::Compression image_compression = mcap::Compression::kLz4;
  mcap::Compression points_compression = mcap::Compression::kNone;
  DepthEncoding depth_encoding = DepthEncoding::kFloatMetres;
  double depth_scale_mm = 1.0;  // kUint16: one count is this many mm
  bool raw_frames = false;      // also record /fringe/raw
  int raw_bit_depth = 8;
  uint64_t segment_bytes = 0;    // 0: no size limit
  double segment_seconds = 0;    // 0: no duration limit
  std::string calibration_yaml;  // attached as calibration.yml when not empty
  std::string configuration_json;
  std::map<std::string, std::string> metadata;
  int throttle_ms = 0;       // testing aid: a slow disk (sleep before each frame's write)
  bool point_cloud = false;  // also record /fringe/points (about 10x the depth channel's size)
  bool has_camera = false;   // camera model for /fringe/camera_info
  decode::LensModel camera;
  std::shared_ptr<mcap::FileOps> file_ops;  // null: the kernel's (tests inject faults here)
  std::vector<std::string> check() const;
};

struct RecorderStats {
  uint64_t submitted = 0, recorded = 0, durable = 0, dropped_queue_full = 0,
           not_recorded_after_error = 0;
  uint64_t raw_submitted = 0, raw_recorded = 0, raw_dropped = 0;
  uint64_t bytes = 0;
  uint64_t segments = 0;
  std::vector<std::string> files;  // every segment written, in order
  double writer_cpu_seconds = 0;   // CPU time of the writer thread
  bool closed_cleanly = false;     // the last file has its summary and footer
  std::string error;               // the write error that stopped the recording, if any
};

namespace detail {
class BackgroundSync;
}

class DepthRecorder {
 public:
  static Result<std::unique_ptr<DepthRecorder>> start(const RecorderOptions& options);
  ~DepthRecorder();

  // Both from the pipeline's threads; neither blocks when the policy is drop-oldest.
  void submit(decode::SharedDepthFrame frame);
  // Copies the camera frame (the caller keeps it) into the recorder's own buffers.
  void submitRaw(const Frame& frame);
  // Records the stop: the reason and the pipeline's totals (JSON object), then closes the file.
  RecorderStats finish(const std::string& stop_reason, const std::string& totals_json);
  uint64_t durableFrames() const { return durable_.load(); }
  uint64_t recorded() const { return recorded_.load(); }
  uint64_t dropped() const { return queue_.dropped(); }
  std::size_t queued() const { return queue_.size(); }
  std::size_t capacity() const { return queue_.capacity(); }
  // The segment's name for index i (the path itself when there are no segments).
  static std::string segmentPath(const std::string& path, uint64_t index, bool segmented);

 private:
  DepthRecorder(const RecorderOptions& options, std::size_t queue_frames);
  void run();
  Status openSegment();
  Status closeSegment(const std::string& next);
  Status record(const decode::DepthFrame& frame);
  Status writeRawUpTo(uint64_t sequence, bool all);
  void writeDropEvents(uint64_t time_ns);
  void event(uint64_t time_ns, const std::string& json);
  struct Range {
    uint64_t first = 0, last = 0;
  };
  static void noteDrop(std::vector<Range>& ranges, uint64_t sequence);

  RecorderOptions options_;
  bool segmented_ = false;
  std::unique_ptr<mcap::Writer> writer_;
  std::unique_ptr<detail::BackgroundSync> sync_;  // after writer_: gone before it
  uint64_t segment_index_ = 0, segment_start_ns_ = 0, closed_bytes_ = 0;
  std::vector<std::string> files_;
  uint16_t depth_channel_ = 0, confidence_channel_ = 0, texture_channel_ = 0, events_channel_ = 0,
           info_channel_ = 0, points_channel_ = 0, raw_channel_ = 0, raw_info_channel_ = 0;
  BoundedQueue<decode::SharedDepthFrame> queue_;
  FramePool raw_pool_;
  BoundedQueue<FrameHandle> raw_queue_;
  std::optional<FrameHandle> raw_pending_;  // popped, newer than the depth frame being written
  std::thread thread_;
  std::vector<uint8_t> message_;  // reused serialisation buffer
  std::atomic<uint64_t> submitted_{0}, recorded_{0}, durable_{0}, not_recorded_{0};
  std::atomic<uint64_t> raw_submitted_{0}, raw_recorded_{0}, raw_dropped_{0};
  uint64_t last_sequence_ = 0, last_time_ns_ = 0;
  bool any_ = false, failed_ = false, finished_ = false, closed_ = false;
  uint32_t event_sequence_ = 0;
  double writer_cpu_seconds_ = 0;
  // Sequence numbers dropped by the queues, written as events by the writer thread.
  std::mutex drops_mutex_;
  std::vector<Range> depth_drops_, raw_drops_;
  std::mutex error_mutex_;
  std::string error_;
};

// CDR (little-endian) sensor_msgs/msg/Image: stamp, frame_id, size, encoding, step, data.
void serializeImage(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                    uint32_t width, uint32_t height, const std::string& encoding, uint32_t step,
                    const uint8_t* data, std::size_t size);
// The same up to the data: what precedes `size` bytes of pixels that the caller writes
// after it (straight into a recording's chunk).
void serializeImageHead(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                        uint32_t width, uint32_t height, const std::string& encoding, uint32_t step,
                        std::size_t size);
// The ros2msg definition of sensor_msgs/msg/Image with its dependencies.
const std::string& imageSchemaText();
// CDR sensor_msgs/msg/CameraInfo of a lens (plumb_bob: k1 k2 p1 p2 k3), and its definition.
void serializeCameraInfo(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::LensModel& lens);
const std::string& cameraInfoSchemaText();
// CDR sensor_msgs/msg/PointCloud2 of camera-frame points in mm (written in metres).
void serializePointCloud(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::CloudPoint* points, std::size_t count);
// In two parts, for serialising in place: the message up to its data, then the data and what
// follows it (pointCloudDataBytes(count) bytes) written at `out`.
inline constexpr uint32_t kPointBytes = 16;  // x, y, z float32 (m), rgb packed
constexpr std::size_t pointCloudDataBytes(std::size_t count) { return kPointBytes * count + 1; }
void serializePointCloudHead(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                             std::size_t count);
void writePointCloudData(uint8_t* out, const decode::CloudPoint* points, std::size_t count);
const std::string& pointCloudSchemaText();

}  // namespace fringe::io
