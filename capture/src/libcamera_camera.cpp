// See libcamera_camera.h.
#include "fringe/capture/libcamera_camera.h"

#include <libcamera/libcamera.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "driver_sequence.h"
#include "fringe/capture/v4l2_camera.h"
#include "jpeg_decoder.h"

namespace fringe::capture {
namespace {

namespace lc = libcamera;

// libcamera's formats Fringe reads, best first, with the V4L2 layout each has in memory.
struct FormatMap {
  lc::PixelFormat format;
  uint32_t v4l2;
};
const FormatMap kFormats[] = {
    {lc::formats::R8, V4L2_PIX_FMT_GREY},
    {lc::formats::R12, V4L2_PIX_FMT_Y12},
    {lc::formats::R10, V4L2_PIX_FMT_Y10},
    {lc::formats::YUYV, V4L2_PIX_FMT_YUYV},
    {lc::formats::UYVY, V4L2_PIX_FMT_UYVY},
    {lc::formats::NV12, V4L2_PIX_FMT_NV12},
    {lc::formats::NV21, V4L2_PIX_FMT_NV21},
    {lc::formats::YUV420, V4L2_PIX_FMT_YUV420},
    {lc::formats::YVU420, V4L2_PIX_FMT_YVU420},
    // DRM order names the bits of a little-endian word: BGR888 is R, G, B in memory.
    {lc::formats::BGR888, V4L2_PIX_FMT_RGB24},
    {lc::formats::RGB888, V4L2_PIX_FMT_BGR24},
    {lc::formats::MJPEG, V4L2_PIX_FMT_MJPEG},
};

uint32_t v4l2For(const lc::PixelFormat& f) {
  for (const auto& m : kFormats)
    if (m.format == f) return m.v4l2;
  return 0;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

// libcamera logs its warnings to stderr; a user sees one line from Fringe instead, unless
// they asked libcamera for more.
std::unique_ptr<lc::CameraManager> startManager(Status* error) {
  ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
  auto manager = std::make_unique<lc::CameraManager>();
  if (const int r = manager->start(); r != 0) {
    *error = ioError(std::string("libcamera's camera manager did not start: ") + std::strerror(-r));
    return nullptr;
  }
  return manager;
}

std::shared_ptr<lc::Camera> findCamera(lc::CameraManager& manager, const std::string& name,
                                       Status* error) {
  const auto cameras = manager.cameras();
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    ids.push_back(std::to_string(i + 1) + ": " + cameras[i]->id());
    if (cameras[i]->id() == name || std::to_string(i + 1) == name) return cameras[i];
  }
  *error = notFound(cameras.empty()
                        ? "libcamera finds no cameras (is the camera connected, and udev running?)"
                        : "libcamera has no camera '" + name + "'; it has " + joined(ids));
  return nullptr;
}

}  // namespace


Result<std::vector<LibcameraInfo>> listLibcameraCameras() {
  Status error;
  auto manager = startManager(&error);
  if (!manager) return error;
  std::vector<LibcameraInfo> out;
  const auto cameras = manager->cameras();
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    LibcameraInfo info;
    info.index = int(i + 1);
    info.id = cameras[i]->id();
    if (auto model = cameras[i]->properties().get(lc::properties::Model)) info.model = *model;
    for (const auto& [id, range] : cameras[i]->controls()) info.controls.push_back(id->name());
    std::sort(info.controls.begin(), info.controls.end());
    auto config = cameras[i]->generateConfiguration({lc::StreamRole::VideoRecording});
    if (config && config->size() > 0) {
      const lc::StreamFormats& formats = config->at(0).formats();
      for (const lc::PixelFormat& pf : formats.pixelformats()) {
        LibcameraStreamFormat f;
        f.format = pf.toString();
        f.usable = v4l2For(pf) != 0;
        const lc::SizeRange range = formats.range(pf);
        f.min_width = int(range.min.width);
        f.min_height = int(range.min.height);
        f.max_width = int(range.max.width);
        f.max_height = int(range.max.height);
        for (const lc::Size& s : formats.sizes(pf))
          f.sizes.emplace_back(int(s.width), int(s.height));
        info.formats.push_back(std::move(f));
      }
    }
    out.push_back(std::move(info));
  }
  manager->stop();
  return out;
}

// The camera behind LibcameraCamera: the process's camera manager, one acquired camera, its
// requests and mapped buffers.
class LibcameraDevice final : public LibcameraCamera {
 public:
  LibcameraDevice() = default;
  ~LibcameraDevice() override;

  SourceFormat format() const override { return format_; }
  Result<ReadOutcome> read(Frame& frame) override;
  Result<ReadOutcome> skip() override;
  void stop() override;
  std::string describe() const override;
  std::vector<std::pair<std::string, double>> counters() const override;
  const LibcameraStats& stats() const override { return stats_; }
  const std::string& pixelFormat() const override { return pixel_format_; }

 private:
  friend class LibcameraCamera;  // open() sets the camera up
  struct Mapped {
    const uint8_t* data = nullptr;  // the first plane
    std::size_t length = 0;
    void* map = nullptr;  // what munmap takes
    std::size_t map_length = 0;
  };
  void onRequestCompleted(libcamera::Request* request);  // libcamera's thread
  void onDisconnected();                                 // libcamera's thread
  Result<libcamera::Request*> next();                    // the capture thread
  Status requeue(libcamera::Request* request);

  LibcameraOptions options_;
  std::unique_ptr<libcamera::CameraManager> manager_;
  std::shared_ptr<libcamera::Camera> camera_;
  std::unique_ptr<libcamera::CameraConfiguration> config_;
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator_;
  libcamera::Stream* stream_ = nullptr;
  std::vector<std::unique_ptr<libcamera::Request>> requests_;
  std::vector<Mapped> mapped_;                             // by request cookie
  std::unique_ptr<internal::BackgroundJpegDecoder> jpeg_;  // MJPEG: decodes off the capture thread
  bool acquired_ = false, started_ = false;
  uint32_t fourcc_ = 0;  // the V4L2 code the conversion uses
  int stride_ = 0;
  std::string pixel_format_;
  SourceFormat format_;

  std::mutex mutex_;
  std::condition_variable completed_cv_;
  std::vector<libcamera::Request*> completed_;  // a ring of capacity requests_.size()
  std::size_t completed_head_ = 0, completed_count_ = 0;
  bool stopped_ = false, disconnected_ = false;

  internal::DriverSequence sequence_;
  LibcameraStats stats_;
};

Result<std::unique_ptr<LibcameraCamera>> LibcameraCamera::open(const LibcameraOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  std::unique_ptr<LibcameraDevice> cam(new LibcameraDevice());
  cam->options_ = options;
  Status error;
  cam->manager_ = startManager(&error);
  if (!cam->manager_) return error;
  cam->camera_ = findCamera(*cam->manager_, options.camera, &error);
  if (!cam->camera_) return error;
  const std::string name = "camera '" + cam->camera_->id() + "'";
  if (cam->camera_->acquire() != 0) return ioError(name + " is busy (another program holds it)");
  cam->acquired_ = true;

  cam->config_ = cam->camera_->generateConfiguration({lc::StreamRole::VideoRecording});
  if (!cam->config_ || cam->config_->size() == 0) return ioError(name + " offers no video stream");
  lc::StreamConfiguration& sc = cam->config_->at(0);
  const lc::StreamFormats formats = sc.formats();
  std::vector<std::string> offered;
  for (const auto& pf : formats.pixelformats()) offered.push_back(pf.toString());
  lc::PixelFormat chosen;
  if (!options.format.empty()) {
    chosen = lc::PixelFormat::fromString(options.format);
    const auto all = formats.pixelformats();
    if (!chosen.isValid() || std::find(all.begin(), all.end(), chosen) == all.end())
      return invalidArgument(name + " does not offer " + options.format + "; it offers " +
                             joined(offered));
    if (v4l2For(chosen) == 0)
      return invalidArgument("Fringe cannot read " + options.format +
                             " (it reads R8, R10, R12, YUYV, "
                             "UYVY, NV12, NV21, YUV420, YVU420, BGR888, RGB888, MJPEG)");
  } else {
    const auto all = formats.pixelformats();
    for (const auto& m : kFormats)
      if (!chosen.isValid() && std::find(all.begin(), all.end(), m.format) != all.end())
        chosen = m.format;
    if (!chosen.isValid())
      return badInput(name + " offers no format Fringe reads (it offers " + joined(offered) + ")");
  }
  sc.pixelFormat = chosen;
  if (options.width > 0) sc.size = lc::Size(unsigned(options.width), unsigned(options.height));
  sc.bufferCount = unsigned(options.buffers);
  const lc::CameraConfiguration::Status valid = cam->config_->validate();
  if (valid == lc::CameraConfiguration::Invalid)
    return invalidArgument(name + " cannot stream " + chosen.toString() + " at that size");
  if (sc.pixelFormat != chosen)
    return invalidArgument(name + " would give " + sc.pixelFormat.toString() + " instead of " +
                           chosen.toString());
  if (options.width > 0 &&
      (int(sc.size.width) != options.width || int(sc.size.height) != options.height)) {
    const lc::SizeRange range = formats.range(chosen);
    return invalidArgument(name + " cannot give " + chosen.toString() + " at " +
                           std::to_string(options.width) + "x" + std::to_string(options.height) +
                           " (nearest: " + sc.size.toString() + "; sizes " + range.min.toString() +
                           " to " + range.max.toString() + ")");
  }
  if (cam->camera_->configure(cam->config_.get()) != 0)
    return ioError(name + " would not take the configuration " + sc.toString());
  cam->stream_ = sc.stream();
  cam->fourcc_ = v4l2For(sc.pixelFormat);
  if (cam->fourcc_ == V4L2_PIX_FMT_MJPEG) FRINGE_RETURN_IF_ERROR(internal::prepareJpegDecoding());
  cam->pixel_format_ = sc.pixelFormat.toString();
  cam->stride_ = int(sc.stride);
  cam->format_.width = int(sc.size.width);
  cam->format_.height = int(sc.size.height);
  cam->format_.bit_depth = v4l2BitDepth(cam->fourcc_);
  cam->format_.frames_per_second = options.fps;

  // Controls, checked against what the camera takes.
  const lc::ControlInfoMap& available = cam->camera_->controls();
  auto has = [&](const lc::ControlId& id) { return available.find(&id) != available.end(); };
  std::vector<std::string> names;
  for (const auto& [id, info] : available) names.push_back(id->name());
  std::sort(names.begin(), names.end());
  lc::ControlList controls(lc::controls::controls);
  if (options.exposure_us > 0) {
    if (!has(lc::controls::ExposureTime))
      return invalidArgument(name + " has no ExposureTime control; it has " + joined(names));
    if (has(lc::controls::AeEnable)) controls.set(lc::controls::AeEnable, false);
    controls.set(lc::controls::ExposureTime, int32_t(options.exposure_us));
  }
  if (options.gain > 0) {
    if (!has(lc::controls::AnalogueGain))
      return invalidArgument(name + " has no AnalogueGain control; it has " + joined(names));
    controls.set(lc::controls::AnalogueGain, float(options.gain));
  }
  if (options.fps > 0) {
    if (!has(lc::controls::FrameDurationLimits))
      return invalidArgument(
          name + " has no FrameDurationLimits control (its rate cannot be set); it has " +
          joined(names));
    const int64_t period = int64_t(std::llround(1e6 / options.fps));
    const int64_t limits[2] = {period, period};
    controls.set(lc::controls::FrameDurationLimits, lc::Span<const int64_t, 2>(limits));
  }

  // Buffers and requests, allocated and mapped once.
  cam->allocator_ = std::make_unique<lc::FrameBufferAllocator>(cam->camera_);
  if (cam->allocator_->allocate(cam->stream_) < 0)
    return ioError(name + ": cannot allocate its buffers");
  const auto& buffers = cam->allocator_->buffers(cam->stream_);
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    auto request = cam->camera_->createRequest(i);
    if (!request || request->addBuffer(cam->stream_, buffers[i].get()) != 0)
      return ioError(name + ": cannot create its requests");
    const lc::FrameBuffer::Plane& plane = buffers[i]->planes()[0];
    LibcameraDevice::Mapped m;
    m.map_length = std::size_t(plane.offset) + plane.length;
    m.map = ::mmap(nullptr, m.map_length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
    if (m.map == MAP_FAILED)
      return ioError(name + ": cannot map its buffers: " + std::strerror(errno));
    m.data = static_cast<const uint8_t*>(m.map) + plane.offset;
    m.length = plane.length;
    cam->mapped_.push_back(m);
    cam->requests_.push_back(std::move(request));
  }
  cam->completed_.assign(cam->requests_.size(), nullptr);
  cam->camera_->requestCompleted.connect(cam.get(), &LibcameraDevice::onRequestCompleted);
  cam->camera_->disconnected.connect(cam.get(), &LibcameraDevice::onDisconnected);
  if (cam->camera_->start(&controls) != 0) return ioError(name + " would not start streaming");
  cam->started_ = true;
  for (auto& r : cam->requests_)
    if (cam->camera_->queueRequest(r.get()) != 0)
      return ioError(name + ": cannot queue its requests");
  return std::unique_ptr<LibcameraCamera>(std::move(cam));
}

LibcameraDevice::~LibcameraDevice() {
  if (camera_) {
    if (started_) camera_->stop();  // completes every request (cancelled) before returning
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
  }
  requests_.clear();
  for (const Mapped& m : mapped_) ::munmap(m.map, m.map_length);
  if (allocator_ && stream_) allocator_->free(stream_);
  allocator_.reset();
  config_.reset();
  if (camera_ && acquired_) camera_->release();
  camera_.reset();
  if (manager_) manager_->stop();
}

void LibcameraDevice::onRequestCompleted(lc::Request* request) {
  if (request->status() == lc::Request::RequestCancelled) return;
  std::lock_guard<std::mutex> lock(mutex_);
  // At most one entry per request: the ring never overflows.
  completed_[(completed_head_ + completed_count_) % completed_.size()] = request;
  ++completed_count_;
  completed_cv_.notify_one();
}

void LibcameraDevice::onDisconnected() {
  std::lock_guard<std::mutex> lock(mutex_);
  disconnected_ = true;
  completed_cv_.notify_all();
}

void LibcameraDevice::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stopped_ = true;
  completed_cv_.notify_all();
}

Result<lc::Request*> LibcameraDevice::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  auto ready = [&] { return stopped_ || disconnected_ || completed_count_ > 0; };
  if (options_.stall_timeout_s > 0) {
    if (!completed_cv_.wait_for(lock, std::chrono::duration<double>(options_.stall_timeout_s),
                                ready))
      return ioError("no frame from camera '" + camera_->id() + "' for " +
                     std::to_string(int(options_.stall_timeout_s)) + " s (camera stalled)");
  } else {
    completed_cv_.wait(lock, ready);
  }
  if (stopped_) return static_cast<lc::Request*>(nullptr);
  if (disconnected_) return ioError("camera '" + camera_->id() + "' disconnected");
  lc::Request* r = completed_[completed_head_];
  completed_head_ = (completed_head_ + 1) % completed_.size();
  --completed_count_;
  return r;
}

Status LibcameraDevice::requeue(lc::Request* request) {
  request->reuse(lc::Request::ReuseBuffers);
  if (camera_->queueRequest(request) != 0)
    return ioError("camera '" + camera_->id() + "' would not take a request back (disconnected?)");
  return Status::ok();
}

Result<ReadOutcome> LibcameraDevice::read(Frame& frame) {
  for (;;) {
    auto got = next();
    if (!got) return got.status();
    lc::Request* request = *got;
    if (!request) return ReadOutcome::kStopped;
    lc::FrameBuffer* buffer = request->buffers().begin()->second;
    const lc::FrameMetadata& meta = buffer->metadata();
    ++stats_.frames;
    if (meta.status != lc::FrameMetadata::FrameSuccess) {
      ++stats_.failed;
      FRINGE_RETURN_IF_ERROR(requeue(request));
      continue;
    }
    const uint64_t sequence = sequence_.next(meta.sequence, &stats_);
    FrameInfo info;
    info.sequence = sequence;
    if (auto sensor = request->metadata().get(lc::controls::SensorTimestamp)) {
      info.timestamp = MonotonicTime(std::chrono::nanoseconds(*sensor));
      info.timestamp_source = TimestampSource::kStartOfExposure;
      ++stats_.sensor_timestamps;
    } else {
      info.timestamp = MonotonicTime(std::chrono::nanoseconds(meta.timestamp));
      info.timestamp_source = TimestampSource::kUnknown;
    }
    info.pattern_count = options_.pattern_count;
    info.pattern_index = internal::freeRunPattern(
        sequence, options_.frames_per_pattern, options_.first_phase_frame, options_.pattern_count);
    const Mapped& m = mapped_[request->cookie()];
    const std::size_t bytes = meta.planes().empty()
                                  ? m.length
                                  : std::min<std::size_t>(m.length, meta.planes()[0].bytesused);
    if (fourcc_ == V4L2_PIX_FMT_MJPEG) {  // decoded off this thread, one frame behind
      if (!jpeg_)
        jpeg_ = std::make_unique<internal::BackgroundJpegDecoder>(format_.width, format_.height,
                                                                  m.length);
      auto decoded = jpeg_->exchange(m.data, bytes, info, frame);
      FRINGE_RETURN_IF_ERROR(requeue(request));
      if (!decoded) ++stats_.failed;
      if (!decoded || !*decoded) continue;
      return ReadOutcome::kFrame;
    }
    const auto start = std::chrono::steady_clock::now();
    const Status converted =
        convertV4l2Buffer(fourcc_, m.data, m.length, format_.width, format_.height, stride_, frame);
    stats_.convert_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    FRINGE_RETURN_IF_ERROR(requeue(request));
    if (!converted.isOk()) {
      ++stats_.failed;
      continue;
    }
    const int depth = frame.info.bit_depth;
    frame.info = info;
    frame.info.bit_depth = depth;
    return ReadOutcome::kFrame;
  }
}

Result<ReadOutcome> LibcameraDevice::skip() {
  auto got = next();
  if (!got) return got.status();
  if (!*got) return ReadOutcome::kStopped;
  FRINGE_RETURN_IF_ERROR(requeue(*got));
  return ReadOutcome::kFrame;
}

std::string LibcameraDevice::describe() const {
  char b[256];
  std::snprintf(b, sizeof(b), "libcamera '%s': %s %dx%d, %zu buffers", camera_->id().c_str(),
                pixel_format_.c_str(), format_.width, format_.height, requests_.size());
  return b;
}

std::vector<std::pair<std::string, double>> LibcameraDevice::counters() const {
  return {{"frames", double(stats_.frames)},
          {"gaps", double(stats_.gaps)},
          {"missing", double(stats_.missing)},
          {"repeated", double(stats_.repeated)},
          {"failed", double(stats_.failed)},
          {"sensor_timestamps", double(stats_.sensor_timestamps)},
          {"copy_ms_per_frame",
           stats_.frames ? 1000.0 * stats_.convert_seconds / double(stats_.frames) : 0.0}};
}

}  // namespace fringe::capture
