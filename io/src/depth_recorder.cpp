// The MCAP recording sink; see depth_recorder.h.
#include "fringe/io/depth_recorder.h"

#include <cmath>
#include <cstring>

namespace fringe::io {
namespace {

void align(std::vector<uint8_t>& b, std::size_t origin, std::size_t n) {
  while ((b.size() - origin) % n) b.push_back(0);
}
void put32(std::vector<uint8_t>& b, std::size_t origin, uint32_t v) {
  align(b, origin, 4);
  for (int i = 0; i < 4; ++i) b.push_back(uint8_t(v >> (8 * i)));
}
void putString(std::vector<uint8_t>& b, std::size_t origin, const std::string& s) {
  put32(b, origin, uint32_t(s.size() + 1));
  b.insert(b.end(), s.begin(), s.end());
  b.push_back(0);
}

void putDouble(std::vector<uint8_t>& b, std::size_t origin, double v) {
  align(b, origin, 8);
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  for (int i = 0; i < 8; ++i) b.push_back(uint8_t(bits >> (8 * i)));
}

// CDR encapsulation (little-endian) and a std_msgs/Header: the start of every ROS 2 message
// here. Alignment counts from after the 4-byte encapsulation header.
constexpr std::size_t kOrigin = 4;
void beginMessage(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id) {
  b.clear();
  for (uint8_t v : {uint8_t(0x00), uint8_t(0x01), uint8_t(0x00), uint8_t(0x00)}) b.push_back(v);
  put32(b, kOrigin, uint32_t(stamp_ns / 1000000000ull));
  put32(b, kOrigin, uint32_t(stamp_ns % 1000000000ull));
  putString(b, kOrigin, frame_id);
}

std::string jsonEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out;
}

}  // namespace

const std::string& imageSchemaText() {
  static const std::string text =
      "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 "
      "is_bigendian\nuint32 step\n"
      "uint8[] data\n"
      "================================================================================\n"
      "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
      "================================================================================\n"
      "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
  return text;
}

const std::string& cameraInfoSchemaText() {
  static const std::string text =
      "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] "
      "d\nfloat64[9] k\n"
      "float64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 "
      "binning_y\nsensor_msgs/RegionOfInterest roi\n"
      "================================================================================\n"
      "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
      "================================================================================\n"
      "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
      "================================================================================\n"
      "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 "
      "width\n"
      "bool do_rectify\n";
  return text;
}

void serializeCameraInfo(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::LensModel& lens) {
  beginMessage(b, stamp_ns, frame_id);
  const std::size_t origin = kOrigin;
  put32(b, origin, uint32_t(lens.height));
  put32(b, origin, uint32_t(lens.width));
  putString(b, origin, "plumb_bob");
  put32(b, origin, 5);
  for (double k : lens.distortion) putDouble(b, origin, k);
  for (double k : {lens.fx, lens.skew, lens.cx, 0.0, lens.fy, lens.cy, 0.0, 0.0, 1.0})
    putDouble(b, origin, k);
  for (double r : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) putDouble(b, origin, r);
  for (double p :
       {lens.fx, lens.skew, lens.cx, 0.0, 0.0, lens.fy, lens.cy, 0.0, 0.0, 0.0, 1.0, 0.0})
    putDouble(b, origin, p);
  put32(b, origin, 0);  // binning
  put32(b, origin, 0);
  for (int i = 0; i < 4; ++i) put32(b, origin, 0);  // roi: the full image
  b.push_back(0);                                   // do_rectify
}

const std::string& pointCloudSchemaText() {
  static const std::string text =
      "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\nbool "
      "is_bigendian\n"
      "uint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n"
      "================================================================================\n"
      "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
      "================================================================================\n"
      "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
      "================================================================================\n"
      "MSG: sensor_msgs/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 "
      "UINT16=4\nuint8 INT32=5\n"
      "uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 "
      "datatype\nuint32 count\n";
  return text;
}

void serializePointCloud(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::CloudPoint* points, std::size_t count) {
  beginMessage(b, stamp_ns, frame_id);
  const std::size_t origin = kOrigin;
  put32(b, origin, 1);                // height: unordered
  put32(b, origin, uint32_t(count));  // width
  put32(b, origin, 4);                // fields
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (uint32_t f = 0; f < 4; ++f) {
    putString(b, origin, names[f]);
    put32(b, origin, 4 * f);
    b.push_back(7);  // FLOAT32 (rgb: packed bytes, as ROS does)
    put32(b, origin, 1);
  }
  b.push_back(0);  // is_bigendian
  put32(b, origin, 16);
  put32(b, origin, uint32_t(16 * count));
  put32(b, origin, uint32_t(16 * count));
  const std::size_t at = b.size();
  b.resize(at + 16 * count);
  uint8_t* out = b.data() + at;
  for (std::size_t i = 0; i < count; ++i) {
    const float xyz[3] = {points[i].x * 0.001f, points[i].y * 0.001f, points[i].z * 0.001f};
    std::memcpy(out + 16 * i, xyz, 12);
    // ROS packs rgb as 0x00RRGGBB in a float's bytes: little-endian b, g, r, 0.
    const uint8_t rgb[4] = {points[i].b, points[i].g, points[i].r, 0};
    std::memcpy(out + 16 * i + 12, rgb, 4);
  }
  b.push_back(1);  // is_dense: every point is valid
}

void serializeImage(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                    uint32_t width, uint32_t height, const std::string& encoding, uint32_t step,
                    const uint8_t* data, std::size_t size) {
  beginMessage(b, stamp_ns, frame_id);
  const std::size_t origin = kOrigin;
  put32(b, origin, height);
  put32(b, origin, width);
  putString(b, origin, encoding);
  b.push_back(0);  // is_bigendian
  put32(b, origin, step);
  put32(b, origin, uint32_t(size));
  b.insert(b.end(), data, data + size);
}

DepthRecorder::DepthRecorder(const RecorderOptions& options)
    : options_(options), queue_(options.queue_frames, options.policy) {}

DepthRecorder::~DepthRecorder() {
  finish("destroyed", "{}");
}

Result<std::unique_ptr<DepthRecorder>> DepthRecorder::start(const RecorderOptions& options) {
  if (options.path.empty()) return invalidArgument("the recorder needs a file name");
  std::unique_ptr<DepthRecorder> r(new DepthRecorder(options));
  mcap::WriterOptions w;
  w.compression = options.compression;
  auto writer = mcap::Writer::create(options.path, w);
  if (!writer) return writer.status();
  r->writer_ = std::move(writer.value());
  const uint16_t image =
      r->writer_->addSchema("sensor_msgs/msg/Image", "ros2msg", imageSchemaText());
  const uint16_t event = r->writer_->addSchema(
      "fringe.Event", "jsonschema",
      R"({"type":"object","properties":{"kind":{"type":"string"},"first_sequence":{"type":"integer"},)"
      R"("last_sequence":{"type":"integer"},"count":{"type":"integer"},"reason":{"type":"string"}}})");
  r->depth_channel_ =
      r->writer_->addChannel("/fringe/depth", "cdr", image, {{"unit", "m"}, {"encoding", "32FC1"}});
  r->confidence_channel_ =
      r->writer_->addChannel("/fringe/confidence", "cdr", image, {{"range", "0..1"}});
  r->texture_channel_ = r->writer_->addChannel("/fringe/texture", "cdr", image, {});
  r->events_channel_ = r->writer_->addChannel("/fringe/events", "json", event, {});
  if (options.point_cloud) {
    const uint16_t cloud =
        r->writer_->addSchema("sensor_msgs/msg/PointCloud2", "ros2msg", pointCloudSchemaText());
    r->points_channel_ = r->writer_->addChannel("/fringe/points", "cdr", cloud, {{"unit", "m"}});
  }
  if (options.has_camera) {
    const uint16_t info =
        r->writer_->addSchema("sensor_msgs/msg/CameraInfo", "ros2msg", cameraInfoSchemaText());
    r->info_channel_ = r->writer_->addChannel("/fringe/camera_info", "cdr", info, {});
  }
  if (!options.metadata.empty())
    FRINGE_RETURN_IF_ERROR(r->writer_->addMetadata("fringe", options.metadata));
  if (!options.calibration_yaml.empty()) {
    FRINGE_RETURN_IF_ERROR(r->writer_->addAttachment("calibration.yml", "application/x-yaml", 0,
                                                     options.calibration_yaml));
  }
  if (!options.configuration_json.empty()) {
    FRINGE_RETURN_IF_ERROR(r->writer_->addAttachment("configuration.json", "application/json", 0,
                                                     options.configuration_json));
  }
  FRINGE_RETURN_IF_ERROR(r->writer_->sync());
  r->thread_ = std::thread([p = r.get()] { p->run(); });
  return r;
}

void DepthRecorder::submit(decode::SharedDepthFrame frame) {
  submitted_.fetch_add(1, std::memory_order_relaxed);
  if (!queue_.push(std::move(frame))) not_recorded_.fetch_add(1, std::memory_order_relaxed);
}

void DepthRecorder::event(uint64_t time_ns, const std::string& json) {
  writer_->addMessage(events_channel_, event_sequence_++, time_ns, time_ns,
                      reinterpret_cast<const uint8_t*>(json.data()), json.size());
}

Status DepthRecorder::record(const decode::DepthFrame& f) {
  if (options_.throttle_ms > 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(options_.throttle_ms));
  const uint64_t t = uint64_t(
      std::chrono::duration_cast<std::chrono::nanoseconds>(f.captured.time_since_epoch()).count());
  if (any_ && f.sequence != last_sequence_ + 1) {
    event(t, "{\"kind\":\"gap\",\"first_sequence\":" + std::to_string(last_sequence_ + 1) +
                 ",\"last_sequence\":" + std::to_string(f.sequence - 1) +
                 ",\"count\":" + std::to_string(f.sequence - last_sequence_ - 1) +
                 ",\"reason\":\"no depth frame for these camera frames (dropped, or a restarted "
                 "window)\"}");
  }
  const uint32_t w = uint32_t(f.depth.width()), h = uint32_t(f.depth.height());
  // Depth in metres (REP 118) for ROS tools; the millimetre image is scaled on the way out.
  std::vector<float>& metres = metres_;
  metres.resize(f.depth.pixelCount());
  for (std::size_t i = 0; i < metres.size(); ++i) metres[i] = f.depth.data()[i] * 0.001f;
  const uint32_t seq = uint32_t(f.sequence);
  serializeImage(message_, t, "fringe_camera", w, h, "32FC1", w * 4,
                 reinterpret_cast<const uint8_t*>(metres.data()), metres.size() * 4);
  writer_->addMessage(depth_channel_, seq, t, t, message_.data(), message_.size());
  serializeImage(message_, t, "fringe_camera", w, h, "32FC1", w * 4,
                 reinterpret_cast<const uint8_t*>(f.confidence.data()),
                 f.confidence.pixelCount() * 4);
  writer_->addMessage(confidence_channel_, seq, t, t, message_.data(), message_.size());
  serializeImage(message_, t, "fringe_camera", w, h, "mono8", w, f.texture.data(),
                 f.texture.pixelCount());
  writer_->addMessage(texture_channel_, seq, t, t, message_.data(), message_.size());
  if (points_channel_ != 0) {
    serializePointCloud(message_, t, "fringe_camera", f.cloud.data(), f.points);
    writer_->addMessage(points_channel_, seq, t, t, message_.data(), message_.size());
  }
  if (info_channel_ != 0) {
    serializeCameraInfo(message_, t, "fringe_camera", options_.camera);
    writer_->addMessage(info_channel_, seq, t, t, message_.data(), message_.size());
  }
  FRINGE_RETURN_IF_ERROR(writer_->flushChunk());
  any_ = true;
  last_sequence_ = f.sequence;
  last_time_ns_ = t;
  const uint64_t n = recorded_.fetch_add(1) + 1;
  if (options_.sync_every_frames > 0 && n % uint64_t(options_.sync_every_frames) == 0) {
    FRINGE_RETURN_IF_ERROR(writer_->sync());
    durable_.store(n);
  }
  return Status::ok();
}

void DepthRecorder::run() {
  while (auto frame = queue_.pop()) {
    if (failed_) {
      not_recorded_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const Status s = record(**frame);
    if (!s.isOk()) {
      failed_ = true;
      not_recorded_.fetch_add(1, std::memory_order_relaxed);
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = s.message();
    }
  }
}

RecorderStats DepthRecorder::finish(const std::string& stop_reason,
                                    const std::string& totals_json) {
  RecorderStats s;
  if (!finished_) {
    finished_ = true;
    queue_.close();
    if (thread_.joinable()) thread_.join();
    if (!failed_) {
      const uint64_t dropped = queue_.dropped();
      if (dropped > 0) {
        event(last_time_ns_,
              "{\"kind\":\"recorder_drop\",\"count\":" + std::to_string(dropped) +
                  ",\"reason\":\"the disk fell behind: depth frames not recorded\"}");
      }
      event(last_time_ns_, "{\"kind\":\"stop\",\"reason\":\"" + jsonEscape(stop_reason) +
                               "\",\"totals\":" + (totals_json.empty() ? "{}" : totals_json) + "}");
      Status closed = writer_->close();
      if (closed.isOk()) {
        durable_.store(recorded_.load());
        s.closed_cleanly = true;
      } else {
        std::lock_guard<std::mutex> lock(error_mutex_);
        error_ = closed.message();
      }
    }
  }
  s.submitted = submitted_.load();
  s.recorded = recorded_.load();
  s.durable = durable_.load();
  s.dropped_queue_full = queue_.dropped();
  s.not_recorded_after_error = not_recorded_.load();
  s.bytes = writer_ ? writer_->bytesWritten() : 0;
  s.closed_cleanly = s.closed_cleanly || (finished_ && !failed_ && error_.empty());
  std::lock_guard<std::mutex> lock(error_mutex_);
  s.error = error_;
  return s;
}

}  // namespace fringe::io
