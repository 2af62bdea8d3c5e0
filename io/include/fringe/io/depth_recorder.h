// The pipeline's recording sink: depth video into an MCAP file (mcap.h) that ROS 2 tools and
// Foxglove open directly, written on its own thread so decoding never waits for the disk.
//
// Channels (ROS 2 schemas, CDR encoding; sensor_msgs/msg/Image):
//   /fringe/depth       32FC1, metres (REP 118), NaN = no depth
//   /fringe/confidence  32FC1, 0..1
//   /fringe/texture     mono8
//   /fringe/points      sensor_msgs/msg/PointCloud2 (x y z float32 metres, rgb), on request
//   /fringe/camera_info sensor_msgs/msg/CameraInfo (plumb_bob) with each frame, when the camera
//                       model is given: Foxglove and RViz unproject the depth image with it
//   /fringe/events      JSON: gaps in the depth stream (with the camera frame numbers that
//                       have no depth frame), frames the recorder had to drop, the stop reason
//                       and the pipeline's totals by reason
// One depth frame per chunk (zstd level 1, CRC-checked). The calibration (YAML) and the run
// configuration (JSON) are attachments; the rig size and units are metadata.
//
// Durability: fdatasync every `sync_every_frames` frames; durableFrames() is the watermark — a
// crash or kill keeps at least that many frames, recoverable with `fringe recover`. A write
// error (disk full, EIO) stops the recorder: the error is kept, later frames are counted as not
// recorded, and what was written stays readable (the summary is written when the disk allows,
// otherwise `fringe recover` rebuilds it). Queue policy as the sequence writer: drop-oldest and
// count when live, block when offline.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "fringe/core/bounded_queue.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/io/mcap.h"

namespace fringe::io {

struct RecorderOptions {
  std::string path;
  std::size_t queue_frames = 16;
  QueuePolicy policy = QueuePolicy::kDropOldest;
  int sync_every_frames = 15;
  mcap::Compression compression = mcap::Compression::kZstd;
  std::string calibration_yaml;  // attached as calibration.yml when not empty
  std::string configuration_json;
  std::map<std::string, std::string> metadata;
  int throttle_ms = 0;       // testing aid: a slow disk (sleep before each frame's write)
  bool point_cloud = false;  // also record /fringe/points (about 10x the depth channel's size)
  bool has_camera = false;   // camera model for /fringe/camera_info
  decode::LensModel camera;
};

struct RecorderStats {
  uint64_t submitted = 0, recorded = 0, durable = 0, dropped_queue_full = 0,
           not_recorded_after_error = 0;
  uint64_t bytes = 0;
  bool closed_cleanly = false;
  std::string error;
};

class DepthRecorder {
 public:
  static Result<std::unique_ptr<DepthRecorder>> start(const RecorderOptions& options);
  ~DepthRecorder();

  void submit(decode::SharedDepthFrame frame);
  // Records the stop: the reason and the pipeline's totals (JSON object), then closes the file.
  RecorderStats finish(const std::string& stop_reason, const std::string& totals_json);
  uint64_t durableFrames() const { return durable_.load(); }
  uint64_t recorded() const { return recorded_.load(); }
  uint64_t dropped() const { return queue_.dropped(); }
  std::size_t queued() const { return queue_.size(); }

 private:
  explicit DepthRecorder(const RecorderOptions& options);
  void run();
  Status record(const decode::DepthFrame& frame);
  void event(uint64_t time_ns, const std::string& json);

  RecorderOptions options_;
  std::unique_ptr<mcap::Writer> writer_;
  uint16_t depth_channel_ = 0, confidence_channel_ = 0, texture_channel_ = 0, events_channel_ = 0,
           info_channel_ = 0, points_channel_ = 0;
  BoundedQueue<decode::SharedDepthFrame> queue_;
  std::thread thread_;
  std::vector<uint8_t> message_;  // reused serialisation buffer
  std::vector<float> metres_;     // reused: depth converted to metres
  std::atomic<uint64_t> submitted_{0}, recorded_{0}, durable_{0}, not_recorded_{0};
  uint64_t last_sequence_ = 0, last_time_ns_ = 0;
  bool any_ = false, failed_ = false, finished_ = false;
  uint32_t event_sequence_ = 0;
  std::mutex error_mutex_;
  std::string error_;
};

// CDR (little-endian) sensor_msgs/msg/Image: stamp, frame_id, size, encoding, step, data.
void serializeImage(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                    uint32_t width, uint32_t height, const std::string& encoding, uint32_t step,
                    const uint8_t* data, std::size_t size);
// The ros2msg definition of sensor_msgs/msg/Image with its dependencies.
const std::string& imageSchemaText();
// CDR sensor_msgs/msg/CameraInfo of a lens (plumb_bob: k1 k2 p1 p2 k3), and its definition.
void serializeCameraInfo(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::LensModel& lens);
const std::string& cameraInfoSchemaText();
// CDR sensor_msgs/msg/PointCloud2 of camera-frame points in mm (written in metres).
void serializePointCloud(std::vector<uint8_t>& out, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::CloudPoint* points, std::size_t count);
const std::string& pointCloudSchemaText();

}  // namespace fringe::io
