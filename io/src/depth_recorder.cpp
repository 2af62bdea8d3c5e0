// The MCAP recording sink; see depth_recorder.h.
#include "fringe/io/depth_recorder.h"

#include "background_sync.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

void serializePointCloudHead(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                             std::size_t count) {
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
  put32(b, origin, kPointBytes);
  put32(b, origin, uint32_t(kPointBytes * count));
  put32(b, origin, uint32_t(kPointBytes * count));
}

void writePointCloudData(uint8_t* out, const decode::CloudPoint* points, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    const float xyz[3] = {points[i].x * 0.001f, points[i].y * 0.001f, points[i].z * 0.001f};
    std::memcpy(out + kPointBytes * i, xyz, 12);
    // ROS packs rgb as 0x00RRGGBB in a float's bytes: little-endian b, g, r, 0.
    const uint8_t rgb[4] = {points[i].b, points[i].g, points[i].r, 0};
    std::memcpy(out + kPointBytes * i + 12, rgb, 4);
  }
  out[kPointBytes * count] = 1;  // is_dense: every point is valid
}

void serializePointCloud(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                         const decode::CloudPoint* points, std::size_t count) {
  serializePointCloudHead(b, stamp_ns, frame_id, count);
  const std::size_t at = b.size();
  b.resize(at + pointCloudDataBytes(count));
  writePointCloudData(b.data() + at, points, count);
}

void serializeImageHead(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id, uint32_t width,
                        uint32_t height, const std::string& encoding, uint32_t step, std::size_t size) {
  beginMessage(b, stamp_ns, frame_id);
  const std::size_t origin = kOrigin;
  put32(b, origin, height);
  put32(b, origin, width);
  putString(b, origin, encoding);
  b.push_back(0);  // is_bigendian
  put32(b, origin, step);
  put32(b, origin, uint32_t(size));
}

void serializeImage(std::vector<uint8_t>& b, uint64_t stamp_ns, const std::string& frame_id,
                    uint32_t width, uint32_t height, const std::string& encoding, uint32_t step,
                    const uint8_t* data, std::size_t size) {
  serializeImageHead(b, stamp_ns, frame_id, width, height, encoding, step, size);
  b.insert(b.end(), data, data + size);
}

std::vector<std::string> RecorderOptions::check() const {
  std::vector<std::string> problems;
  if (path.empty()) problems.push_back("the recorder needs a file name");
  if (width <= 0 || height <= 0) problems.push_back("the recorder needs the frame size");
  if (depth_encoding == DepthEncoding::kUint16 && !(depth_scale_mm > 0.0))
    problems.push_back("the 16-bit depth scale must be > 0 mm");
  if (raw_bit_depth != 8 && (raw_bit_depth < 9 || raw_bit_depth > 16))
    problems.push_back("raw frames are 8 or 9-16 bits");
  if (!(segment_seconds == 0 || segment_seconds >= 0.1))
    problems.push_back("a segment must last at least 0.1 s (or 0: no duration limit)");
  if (segment_bytes != 0 && segment_bytes < 1000000)
    problems.push_back("segments must be at least 1 MB");
  if (throttle_ms < 0 || throttle_ms > 10000)
    problems.push_back("the recorder's test throttle must be 0..10000 ms");
  if (depth_encoding == DepthEncoding::kUint16 && depth_scale_mm > 1000)
    problems.push_back("the 16-bit depth scale must be at most 1000 mm a count");
  return problems;
}

namespace {

// Bytes one queued depth frame holds (depth, confidence, texture, cloud): for the memory cap.
std::size_t depthFrameBytes(const RecorderOptions& o) {
  const std::size_t pixels = std::size_t(o.width) * std::size_t(o.height);
  return pixels * (4 + 4 + 1 + sizeof(decode::CloudPoint)) + (o.raw_frames ? pixels * 2 : 0);
}

std::size_t queueFrames(const RecorderOptions& o) {
  if (o.memory_cap_bytes == 0) return std::max<std::size_t>(1, o.queue_frames);
  return std::max<std::size_t>(2,
                               o.memory_cap_bytes / std::max<std::size_t>(1, depthFrameBytes(o)));
}

uint64_t toNs(MonotonicTime t) {
  return uint64_t(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

std::string rangeJson(const char* kind, uint64_t first, uint64_t last, const char* reason) {
  return std::string("{\"kind\":\"") + kind + "\",\"first_sequence\":" + std::to_string(first) +
         ",\"last_sequence\":" + std::to_string(last) +
         ",\"count\":" + std::to_string(last - first + 1) + ",\"reason\":\"" + reason + "\"}";
}

}  // namespace

std::string DepthRecorder::segmentPath(const std::string& path, uint64_t index, bool segmented) {
  if (!segmented) return path;
  std::string stem = path;
  if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, ".mcap") == 0)
    stem.resize(stem.size() - 5);
  return stem + "_" + std::to_string(index) + ".mcap";
}

DepthRecorder::DepthRecorder(const RecorderOptions& options, std::size_t queue_frames)
    : options_(options),
      segmented_(options.segment_bytes > 0 || options.segment_seconds > 0),
      queue_(queue_frames, options.policy),
      // Raw copies: the queue's worth, one being written, one being filled.
      raw_pool_(options.raw_frames ? queue_frames + 2 : 0,
                [&](std::size_t) {
                  return makeFrame(options.width, options.height, options.raw_bit_depth);
                }),
      raw_queue_(queue_frames + 1, options.policy) {
  depth_drops_.reserve(64);
  raw_drops_.reserve(64);
}

DepthRecorder::~DepthRecorder() {
  finish("destroyed", "{}");
}

Result<std::unique_ptr<DepthRecorder>> DepthRecorder::start(const RecorderOptions& options) {
  const auto problems = options.check();
  if (!problems.empty()) return invalidArgument("recording: " + joinProblems(problems));
  std::unique_ptr<DepthRecorder> r(new DepthRecorder(options, queueFrames(options)));
  r->sync_ = std::make_unique<detail::BackgroundSync>(r->durable_);
  FRINGE_RETURN_IF_ERROR(r->openSegment());
  r->thread_ = std::thread([p = r.get()] { p->run(); });
  return r;
}

Status DepthRecorder::openSegment() {
  const std::string path = segmentPath(options_.path, segment_index_, segmented_);
  mcap::WriterOptions w;
  w.compression = options_.depth_compression;
  w.file_ops = options_.file_ops;
  auto writer = mcap::Writer::create(path, w);
  if (!writer) return writer.status();
  files_.push_back(path);
  writer_ = std::move(writer.value());
  const uint16_t image = writer_->addSchema("sensor_msgs/msg/Image", "ros2msg", imageSchemaText());
  const uint16_t event = writer_->addSchema(
      "fringe.Event", "jsonschema",
      R"({"type":"object","properties":{"kind":{"type":"string"},"first_sequence":{"type":"integer"},)"
      R"("last_sequence":{"type":"integer"},"count":{"type":"integer"},"reason":{"type":"string"}}})");
  if (options_.depth_encoding == DepthEncoding::kFloatMetres) {
    depth_channel_ =
        writer_->addChannel("/fringe/depth", "cdr", image, {{"unit", "m"}, {"encoding", "32FC1"}});
  } else {
    char scale[32];
    std::snprintf(scale, sizeof(scale), "%.9g", options_.depth_scale_mm);
    depth_channel_ = writer_->addChannel(
        "/fringe/depth", "cdr", image,
        {{"unit", "mm"}, {"encoding", "16UC1"}, {"scale_mm", scale}, {"no_depth", "0"}});
  }
  confidence_channel_ =
      writer_->addChannel("/fringe/confidence", "cdr", image, {{"range", "0..1"}});
  texture_channel_ = writer_->addChannel("/fringe/texture", "cdr", image, {});
  events_channel_ = writer_->addChannel("/fringe/events", "json", event, {});
  if (options_.raw_frames) {
    raw_channel_ = writer_->addChannel("/fringe/raw", "cdr", image,
                                       {{"bit_depth", std::to_string(options_.raw_bit_depth)}});
    const uint16_t raw_info = writer_->addSchema(
        "fringe.RawFrameInfo", "jsonschema",
        R"({"type":"object","properties":{"sequence":{"type":"integer"},"pattern_index":{"type":"integer"},)"
        R"("pattern_count":{"type":"integer"},"bit_depth":{"type":"integer"},"timestamp_ns":{"type":"integer"}}})");
    raw_info_channel_ = writer_->addChannel("/fringe/raw_info", "json", raw_info, {});
  }
  if (options_.point_cloud) {
    const uint16_t cloud =
        writer_->addSchema("sensor_msgs/msg/PointCloud2", "ros2msg", pointCloudSchemaText());
    points_channel_ = writer_->addChannel("/fringe/points", "cdr", cloud, {{"unit", "m"}});
  }
  if (options_.has_camera) {
    const uint16_t info =
        writer_->addSchema("sensor_msgs/msg/CameraInfo", "ros2msg", cameraInfoSchemaText());
    info_channel_ = writer_->addChannel("/fringe/camera_info", "cdr", info, {});
  }
  std::map<std::string, std::string> metadata = options_.metadata;
  if (segmented_) {
    metadata["segment"] = std::to_string(segment_index_);
    if (segment_index_ > 0)
      metadata["previous_segment"] = segmentPath(options_.path, segment_index_ - 1, true);
  }
  if (!metadata.empty()) FRINGE_RETURN_IF_ERROR(writer_->addMetadata("fringe", metadata));
  if (!options_.calibration_yaml.empty()) {
    FRINGE_RETURN_IF_ERROR(writer_->addAttachment("calibration.yml", "application/x-yaml", 0,
                                                  options_.calibration_yaml));
  }
  if (!options_.configuration_json.empty()) {
    FRINGE_RETURN_IF_ERROR(writer_->addAttachment("configuration.json", "application/json", 0,
                                                  options_.configuration_json));
  }
  FRINGE_RETURN_IF_ERROR(writer_->sync());
  segment_start_ns_ = 0;
  return Status::ok();
}

Status DepthRecorder::closeSegment(const std::string& next) {
  event(last_time_ns_, "{\"kind\":\"segment_end\",\"next\":\"" + jsonEscape(next) + "\"}");
  FRINGE_RETURN_IF_ERROR(writer_->flushChunk());
  sync_->wait();  // the sync thread is done with this writer
  FRINGE_RETURN_IF_ERROR(writer_->close());
  closed_bytes_ += writer_->bytesWritten();
  durable_.store(recorded_.load());
  return Status::ok();
}

void DepthRecorder::noteDrop(std::vector<Range>& ranges, uint64_t sequence) {
  if (!ranges.empty() && ranges.back().last + 1 == sequence) {
    ranges.back().last = sequence;
  } else if (ranges.size() < ranges.capacity()) {
    ranges.push_back({sequence, sequence});
  } else {
    ranges.back().last = std::max(ranges.back().last, sequence);  // bounded: merge into the last
  }
}

void DepthRecorder::submit(decode::SharedDepthFrame frame) {
  submitted_.fetch_add(1, std::memory_order_relaxed);
  std::optional<decode::SharedDepthFrame> discarded;
  if (!queue_.push(std::move(frame), &discarded)) {
    not_recorded_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (discarded && *discarded) {
    std::lock_guard<std::mutex> lock(drops_mutex_);
    noteDrop(depth_drops_, (*discarded)->sequence);
  }
}  // a discarded frame returns to its pool here, outside every lock

void DepthRecorder::submitRaw(const Frame& frame) {
  if (!options_.raw_frames) return;
  raw_submitted_.fetch_add(1, std::memory_order_relaxed);
  auto acquired = raw_pool_.acquire();
  Frame* copy = acquired ? &**acquired : nullptr;
  if (!copy || copy->width() != frame.width() || copy->height() != frame.height() ||
      copy->info.bit_depth != frame.info.bit_depth) {
    raw_dropped_.fetch_add(1, std::memory_order_relaxed);
    std::lock_guard<std::mutex> lock(drops_mutex_);
    noteDrop(raw_drops_, frame.info.sequence);
    return;
  }
  copy->info = frame.info;
  if (frame.info.bit_depth == 8) {
    std::memcpy(copy->pixels8.data(), frame.pixels8.data(), frame.pixels8.pixelCount());
  } else {
    std::memcpy(copy->pixels16.data(), frame.pixels16.data(), frame.pixels16.pixelCount() * 2);
  }
  std::optional<FrameHandle> discarded;
  if (!raw_queue_.push(std::move(*acquired), &discarded)) return;
  if (discarded && *discarded) {
    raw_dropped_.fetch_add(1, std::memory_order_relaxed);
    std::lock_guard<std::mutex> lock(drops_mutex_);
    noteDrop(raw_drops_, (*discarded)->info.sequence);
  }
}

void DepthRecorder::event(uint64_t time_ns, const std::string& json) {
  writer_->addMessage(events_channel_, event_sequence_++, time_ns, time_ns,
                      reinterpret_cast<const uint8_t*>(json.data()), json.size());
}

void DepthRecorder::writeDropEvents(uint64_t time_ns) {
  std::vector<Range> depth, raw;
  {
    std::lock_guard<std::mutex> lock(drops_mutex_);
    if (depth_drops_.empty() && raw_drops_.empty()) return;
    depth.assign(depth_drops_.begin(), depth_drops_.end());
    raw.assign(raw_drops_.begin(), raw_drops_.end());
    depth_drops_.clear();
    raw_drops_.clear();
  }
  for (const Range& r : depth)
    event(time_ns, rangeJson("recorder_drop", r.first, r.last,
                             "the disk fell behind: depth frames not recorded"));
  for (const Range& r : raw)
    event(time_ns, rangeJson("raw_drop", r.first, r.last,
                             "the disk fell behind: raw camera frames not recorded"));
}

// Raw frames up to `sequence` (all of them when `all`) go into the open chunk.
Status DepthRecorder::writeRawUpTo(uint64_t sequence, bool all) {
  if (!options_.raw_frames) return Status::ok();
  for (;;) {
    if (!raw_pending_) {
      auto next = raw_queue_.popFor(std::chrono::milliseconds(0));
      if (!next) return Status::ok();
      raw_pending_ = std::move(next);
    }
    const Frame& f = **raw_pending_;
    if (!all && f.info.sequence > sequence) return Status::ok();
    const uint64_t t = toNs(f.info.timestamp);
    const uint32_t w = uint32_t(f.width()), h = uint32_t(f.height());
    const bool eight = f.info.bit_depth == 8;
    const std::size_t bytes = eight ? f.pixels8.pixelCount() : f.pixels16.pixelCount() * 2;
    serializeImageHead(message_, t, "fringe_camera", w, h, eight ? "mono8" : "mono16", eight ? w : w * 2, bytes);
    uint8_t* out = writer_->beginMessage(raw_channel_, uint32_t(f.info.sequence), t, t, message_.size() + bytes);
    std::memcpy(out, message_.data(), message_.size());
    std::memcpy(out + message_.size(),
                eight ? f.pixels8.data() : reinterpret_cast<const uint8_t*>(f.pixels16.data()), bytes);
    // What the image alone does not say: which pattern it shows (the decoder needs it).
    char info[160];
    const int n = std::snprintf(info, sizeof(info),
                                "{\"sequence\":%llu,\"pattern_index\":%d,\"pattern_count\":%d,"
                                "\"bit_depth\":%d,\"timestamp_ns\":%llu}",
                                static_cast<unsigned long long>(f.info.sequence),
                                f.info.pattern_index, f.info.pattern_count, f.info.bit_depth,
                                static_cast<unsigned long long>(t));
    writer_->addMessage(raw_info_channel_, uint32_t(f.info.sequence), t, t,
                        reinterpret_cast<const uint8_t*>(info), std::size_t(n));
    raw_recorded_.fetch_add(1, std::memory_order_relaxed);
    raw_pending_.reset();  // the copy returns to the recorder's pool
  }
}

Status DepthRecorder::record(const decode::DepthFrame& f) {
  if (options_.throttle_ms > 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(options_.throttle_ms));
  if (std::string failed_sync = sync_->error(); !failed_sync.empty()) return ioError(failed_sync);
  const uint64_t t = toNs(f.captured);
  if (segmented_ && any_) {
    const bool too_big =
        options_.segment_bytes > 0 && writer_->bytesWritten() >= options_.segment_bytes;
    const bool too_long = options_.segment_seconds > 0 && segment_start_ns_ > 0 &&
                          double(t - segment_start_ns_) * 1e-9 >= options_.segment_seconds;
    if (too_big || too_long) {
      ++segment_index_;
      FRINGE_RETURN_IF_ERROR(closeSegment(segmentPath(options_.path, segment_index_, true)));
      FRINGE_RETURN_IF_ERROR(openSegment());
    }
  }
  if (segment_start_ns_ == 0) segment_start_ns_ = t;
  writeDropEvents(t);
  if (any_ && f.sequence > last_sequence_ + 1) {
    event(t, rangeJson("gap", last_sequence_ + 1, f.sequence - 1,
                       "no depth frame for these camera frames (dropped before the recorder, "
                       "or a restarted window; see recorder_drop for the recorder's own)"));
  }
  const uint32_t w = uint32_t(f.depth.width()), h = uint32_t(f.depth.height());
  const uint32_t seq = uint32_t(f.sequence);
  const std::size_t n = f.depth.pixelCount();
  // The large messages are serialised straight into the writer's chunk: the head (stamp,
  // size, encoding) here, then the pixels converted or copied in place.
  auto beginInPlace = [&](uint16_t channel, std::size_t data_bytes) {
    uint8_t* out = writer_->beginMessage(channel, seq, t, t, message_.size() + data_bytes);
    std::memcpy(out, message_.data(), message_.size());
    return out + message_.size();
  };
  const float* depth_mm = f.depth.data();
  if (options_.depth_encoding == DepthEncoding::kFloatMetres) {
    // Depth in metres (REP 118) for ROS tools; the millimetre image is scaled on the way out.
    serializeImageHead(message_, t, "fringe_camera", w, h, "32FC1", w * 4, n * 4);
    uint8_t* out = beginInPlace(depth_channel_, n * 4);
    for (std::size_t i = 0; i < n; ++i) {
      const float metres = depth_mm[i] * 0.001f;
      std::memcpy(out + 4 * i, &metres, 4);
    }
  } else {
    serializeImageHead(message_, t, "fringe_camera", w, h, "16UC1", w * 2, n * 2);
    uint8_t* out = beginInPlace(depth_channel_, n * 2);
    const float per_count = float(1.0 / options_.depth_scale_mm);
    for (std::size_t i = 0; i < n; ++i) {
      const float c = depth_mm[i] * per_count + 0.5f;
      const uint16_t count = std::isfinite(c) && c >= 1.0f ? (c < 65535.0f ? uint16_t(c) : 65535) : 0;
      std::memcpy(out + 2 * i, &count, 2);
    }
  }
  serializeImageHead(message_, t, "fringe_camera", w, h, "32FC1", w * 4, f.confidence.pixelCount() * 4);
  std::memcpy(beginInPlace(confidence_channel_, f.confidence.pixelCount() * 4), f.confidence.data(),
              f.confidence.pixelCount() * 4);
  if (info_channel_ != 0) {
    serializeCameraInfo(message_, t, "fringe_camera", options_.camera);
    writer_->addMessage(info_channel_, seq, t, t, message_.data(), message_.size());
  }
  FRINGE_RETURN_IF_ERROR(writer_->flushChunk(options_.depth_compression));
  // The depth frame is in the file from here on, so it counts as recorded even when the
  // chunk of its texture below does not fit (a full disk between the two).
  any_ = true;
  last_sequence_ = f.sequence;
  last_time_ns_ = t;
  const uint64_t count = recorded_.fetch_add(1) + 1;
  if (points_channel_ != 0) {
    serializePointCloudHead(message_, t, "fringe_camera", f.points);
    writePointCloudData(beginInPlace(points_channel_, pointCloudDataBytes(f.points)), f.cloud.data(), f.points);
    FRINGE_RETURN_IF_ERROR(writer_->flushChunk(options_.points_compression));
  }
  // The images: another chunk, compressed for speed (they compress little either way).
  serializeImageHead(message_, t, "fringe_camera", w, h, "mono8", w, f.texture.pixelCount());
  std::memcpy(beginInPlace(texture_channel_, f.texture.pixelCount()), f.texture.data(), f.texture.pixelCount());
  FRINGE_RETURN_IF_ERROR(writeRawUpTo(f.sequence, false));
  FRINGE_RETURN_IF_ERROR(writer_->flushChunk(options_.image_compression));
  if (options_.sync_every_frames > 0 && count % uint64_t(options_.sync_every_frames) == 0)
    sync_->request(writer_.get(), count);
  return Status::ok();
}

void DepthRecorder::run() {
  while (auto frame = queue_.pop()) {
    if (failed_) {
      not_recorded_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const uint64_t recorded_before = recorded_.load();
    const Status s = record(**frame);
    if (!s.isOk()) {
      failed_ = true;
      // Not when its depth made it into the file before the failure (it counts as recorded).
      if (recorded_.load() == recorded_before) not_recorded_.fetch_add(1, std::memory_order_relaxed);
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = s.message();
    }
  }
  writer_cpu_seconds_ = threadCpuSeconds();
}

RecorderStats DepthRecorder::finish(const std::string& stop_reason,
                                    const std::string& totals_json) {
  RecorderStats s;
  if (!finished_) {
    finished_ = true;
    queue_.close();
    if (thread_.joinable()) thread_.join();
    raw_queue_.close();
    std::string error;
    {
      std::lock_guard<std::mutex> lock(error_mutex_);
      error = error_;
    }
    // The stop goes into the file even after a write error: a full disk has kept room for it
    // (see mcap::WriterOptions::preallocate); a failing disk refuses it and the file is left
    // for `fringe recover`.
    if (!failed_) {
      (void)writeRawUpTo(0, true);
    } else {
      event(last_time_ns_, "{\"kind\":\"write_error\",\"reason\":\"" + jsonEscape(error) +
                               "\",\"after_sequence\":" + std::to_string(last_sequence_) + "}");
    }
    writeDropEvents(last_time_ns_);
    event(last_time_ns_, "{\"kind\":\"stop\",\"reason\":\"" + jsonEscape(stop_reason) +
                             "\",\"totals\":" + (totals_json.empty() ? "{}" : totals_json) + "}");
    sync_->wait();
    if (std::string failed_sync = sync_->error(); !failed_sync.empty() && error.empty()) {
      error = failed_sync;  // a sync after the last frame failed: say so, as record() would
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = failed_sync;
    }
    Status closed = writer_->close();
    if (closed.isOk()) {
      durable_.store(recorded_.load());  // close() synced everything it wrote
      s.closed_cleanly = true;
    } else if (error.empty()) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = closed.message();
    }
    closed_ = s.closed_cleanly;
  }
  raw_pending_.reset();
  s.closed_cleanly = closed_;
  s.submitted = submitted_.load();
  s.recorded = recorded_.load();
  s.durable = durable_.load();
  s.dropped_queue_full = queue_.dropped();
  s.not_recorded_after_error = not_recorded_.load();
  s.raw_submitted = raw_submitted_.load();
  s.raw_recorded = raw_recorded_.load();
  s.raw_dropped = raw_dropped_.load();
  s.bytes = closed_bytes_ + (writer_ ? writer_->bytesWritten() : 0);
  s.segments = files_.size();
  s.files = files_;
  s.writer_cpu_seconds = writer_cpu_seconds_;
  std::lock_guard<std::mutex> lock(error_mutex_);
  s.error = error_;
  return s;
}

}  // namespace fringe::io
