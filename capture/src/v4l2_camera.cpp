// See v4l2_camera.h.
#include "fringe/capture/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only; the codecs are io::codecs

#include "driver_sequence.h"
#include "fringe/core/log.h"
#include "fringe/io/opencv_codecs.h"
#include "jpeg_decoder.h"

namespace fringe::capture {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r = 0;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

std::string errnoText(int e) {
  return std::strerror(e);
}

// Driver strings are fixed-size byte arrays in no stated encoding (vivid's hold Latin-1):
// printable ASCII is kept, anything else becomes '?', so they print and serialise safely.
std::string driverText(const uint8_t* bytes, std::size_t size) {
  std::string out;
  for (std::size_t i = 0; i < size && bytes[i]; ++i)
    out += bytes[i] >= 0x20 && bytes[i] < 0x7f ? char(bytes[i]) : '?';
  return out;
}

// Fringe's formats, best first (mono before colour; deeper mono first).
constexpr uint32_t kPreference[] = {V4L2_PIX_FMT_GREY,   V4L2_PIX_FMT_Y16,   V4L2_PIX_FMT_Y12,
                                    V4L2_PIX_FMT_Y10,    V4L2_PIX_FMT_YUYV,  V4L2_PIX_FMT_UYVY,
                                    V4L2_PIX_FMT_NV12,   V4L2_PIX_FMT_NV21,  V4L2_PIX_FMT_YUV420,
                                    V4L2_PIX_FMT_YVU420, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_BGR24,
                                    V4L2_PIX_FMT_MJPEG};

bool usableFormat(uint32_t f) {
  return std::find(std::begin(kPreference), std::end(kPreference), f) != std::end(kPreference);
}

std::string controlName(const char* driver_name) {
  std::string out;
  for (const char* c = driver_name; *c; ++c) {
    const unsigned char u = static_cast<unsigned char>(*c);
    if (std::isalnum(u)) {
      out += char(std::tolower(u));
    } else if (!out.empty() && out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

const char* controlType(uint32_t type) {
  switch (type) {
    case V4L2_CTRL_TYPE_INTEGER:
      return "int";
    case V4L2_CTRL_TYPE_BOOLEAN:
      return "bool";
    case V4L2_CTRL_TYPE_MENU:
      return "menu";
    case V4L2_CTRL_TYPE_INTEGER_MENU:
      return "intmenu";
    case V4L2_CTRL_TYPE_BUTTON:
      return "button";
    case V4L2_CTRL_TYPE_INTEGER64:
      return "int64";
    case V4L2_CTRL_TYPE_BITMASK:
      return "bitmask";
    case V4L2_CTRL_TYPE_STRING:
      return "string";
    default:
      return "other";
  }
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

std::string sizesText(const V4l2Format& f) {
  std::vector<std::string> items;
  for (const auto& s : f.sizes) {
    if (s.stepwise) {
      items.push_back(std::to_string(s.min_width) + "x" + std::to_string(s.min_height) + " to " +
                      std::to_string(s.width) + "x" + std::to_string(s.height));
    } else {
      items.push_back(std::to_string(s.width) + "x" + std::to_string(s.height));
    }
  }
  return joined(items);
}

std::string rateText(double fps) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", fps);
  return b;
}

// Opens a device node for describing or streaming, with the error a user can act on.
Result<int> openDevice(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return notFound("no such camera device: " + path);
    return ioError("cannot look at " + path + ": " + errnoText(errno));
  }
  if (!S_ISCHR(st.st_mode)) return badInput(path + " is not a device node (not a V4L2 camera)");
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == EACCES || errno == EPERM)
      return ioError("permission denied opening " + path +
                     " (add yourself to the 'video' group, or check its udev rule)");
    if (errno == EBUSY) return ioError(path + " is busy (another program holds it)");
    return ioError("cannot open " + path + ": " + errnoText(errno));
  }
  return fd;
}

}  // namespace

std::string readableFormats() {
  std::string out;
  for (const uint32_t f : kPreference) out += (out.empty() ? "" : ", ") + fourccText(f);
  return out;
}

std::string fourccText(uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = char((f >> (8 * i)) & 0xff);
    if (c != ' ' && c != '\0') s += c;
  }
  return s;
}

uint32_t fourccFromText(const std::string& text) {
  std::string t;
  for (char c : text) t += char(std::toupper(static_cast<unsigned char>(c)));
  if (t == "MJPEG") t = "MJPG";
  for (const uint32_t f : kPreference)
    if (fourccText(f) == t) return f;
  return 0;
}

int v4l2BitDepth(uint32_t fourcc) {
  switch (fourcc) {
    case V4L2_PIX_FMT_Y10:
      return 10;
    case V4L2_PIX_FMT_Y12:
      return 12;
    case V4L2_PIX_FMT_Y16:
      return 16;
    default:
      return 8;
  }
}

Status convertV4l2Buffer(uint32_t fourcc, const uint8_t* data, std::size_t bytes, int width,
                         int height, int bytesperline, Frame& frame) {
  const int depth = v4l2BitDepth(fourcc);
  frame.info.bit_depth = depth;
  if (fourcc == V4L2_PIX_FMT_MJPEG) {
    // One JPEG per buffer; its own size comes from the stream, checked against the frame's.
    const cv::Mat encoded(1, int(bytes), CV_8UC1, const_cast<uint8_t*>(data));
    cv::Mat grey;
    try {
      FRINGE_RETURN_IF_ERROR(io::codecs::imdecode(encoded, cv::IMREAD_GRAYSCALE, grey));
    } catch (const cv::Exception&) {
      grey.release();
    }
    if (grey.empty()) return badInput("a camera frame is not a decodable JPEG");
    if (grey.cols != width || grey.rows != height)
      return badInput("a camera JPEG is " + std::to_string(grey.cols) + "x" +
                      std::to_string(grey.rows) + ", not the " + std::to_string(width) + "x" +
                      std::to_string(height) + " negotiated");
    for (int y = 0; y < height; ++y)
      std::memcpy(&frame.pixels8.at(0, y), grey.ptr<uint8_t>(y), std::size_t(width));
    return Status::ok();
  }
  const bool rgb = fourcc == V4L2_PIX_FMT_RGB24 || fourcc == V4L2_PIX_FMT_BGR24;
  const int bytes_per_pixel = rgb                                                          ? 3
                              : fourcc == V4L2_PIX_FMT_YUYV || fourcc == V4L2_PIX_FMT_UYVY ? 2
                              : depth > 8                                                  ? 2
                                                                                           : 1;
  if (bytesperline < width * bytes_per_pixel)
    return badInput("the driver's row pitch " + std::to_string(bytesperline) +
                    " is shorter than a row of " + std::to_string(width) + " pixels");
  const std::size_t needed =
      std::size_t(bytesperline) * std::size_t(height - 1) + std::size_t(width * bytes_per_pixel);
  if (bytes < needed)
    return badInput("a camera buffer holds " + std::to_string(bytes) + " bytes, a " +
                    std::to_string(width) + "x" + std::to_string(height) + " " +
                    fourccText(fourcc) + " frame needs " + std::to_string(needed));
  for (int y = 0; y < height; ++y) {
    const uint8_t* row = data + std::size_t(bytesperline) * std::size_t(y);
    if (depth == 8) {
      uint8_t* out = &frame.pixels8.at(0, y);
      if (rgb) {
        // BT.601 luma, as a YUV camera would give it: (77 R + 150 G + 29 B) / 256.
        const int r = fourcc == V4L2_PIX_FMT_RGB24 ? 0 : 2, b = 2 - r;
        for (int x = 0; x < width; ++x) {
          const uint8_t* p = row + 3 * x;
          out[x] = uint8_t((77 * p[r] + 150 * p[1] + 29 * p[b] + 128) >> 8);
        }
      } else if (fourcc == V4L2_PIX_FMT_YUYV || fourcc == V4L2_PIX_FMT_UYVY) {
        const int offset = fourcc == V4L2_PIX_FMT_YUYV ? 0 : 1;
        for (int x = 0; x < width; ++x) out[x] = row[2 * x + offset];
      } else {  // GREY, and the luma plane of NV12/NV21/YU12/YV12 (it comes first)
        std::memcpy(out, row, std::size_t(width));
      }
    } else {
      uint16_t* out = &frame.pixels16.at(0, y);
      // Little-endian words; Y10/Y12 hold the value in the low bits: shift to the MSB-aligned
      // words the decoder reads (bit_depth says how many are significant).
      const int shift = 16 - depth;
      if constexpr (std::endian::native == std::endian::little) {
        // The words are already the host's: a copy (Y16), or a copy and a shift the compiler
        // vectorises (Y10, Y12).
        std::memcpy(out, row, std::size_t(width) * 2);
        if (shift > 0)
          for (int x = 0; x < width; ++x) out[x] = uint16_t(out[x] << shift);
      } else {
        for (int x = 0; x < width; ++x) {
          const uint16_t v = uint16_t(row[2 * x] | (row[2 * x + 1] << 8));
          out[x] = uint16_t(v << shift);
        }
      }
    }
  }
  return Status::ok();
}

Result<V4l2DeviceInfo> describeV4l2Device(const std::string& path) {
  auto fd = openDevice(path);
  if (!fd) return fd.status();
  V4l2DeviceInfo info;
  info.path = path;
  v4l2_capability cap{};
  if (xioctl(*fd, VIDIOC_QUERYCAP, &cap) != 0) {
    const int e = errno;
    ::close(*fd);
    if (e == ENOTTY || e == EINVAL) return badInput(path + " is not a V4L2 device");
    return ioError("cannot query " + path + ": " + errnoText(e));
  }
  info.driver = driverText(cap.driver, sizeof(cap.driver));
  info.card = driverText(cap.card, sizeof(cap.card));
  info.bus = driverText(cap.bus_info, sizeof(cap.bus_info));
  const uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info.capture = (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
  if (info.capture) {
    v4l2_fmtdesc desc{};
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    for (desc.index = 0; xioctl(*fd, VIDIOC_ENUM_FMT, &desc) == 0; ++desc.index) {
      V4l2Format f;
      f.fourcc = desc.pixelformat;
      f.fourcc_text = fourccText(desc.pixelformat);
      f.description = driverText(desc.description, sizeof(desc.description));
      f.usable = usableFormat(desc.pixelformat);
      v4l2_frmsizeenum size{};
      size.pixel_format = desc.pixelformat;
      for (size.index = 0; xioctl(*fd, VIDIOC_ENUM_FRAMESIZES, &size) == 0; ++size.index) {
        V4l2FrameSize s;
        if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
          s.width = int(size.discrete.width);
          s.height = int(size.discrete.height);
          v4l2_frmivalenum ival{};
          ival.pixel_format = desc.pixelformat;
          ival.width = size.discrete.width;
          ival.height = size.discrete.height;
          for (ival.index = 0; xioctl(*fd, VIDIOC_ENUM_FRAMEINTERVALS, &ival) == 0; ++ival.index) {
            if (ival.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
            if (ival.discrete.numerator > 0)
              s.rates.push_back(double(ival.discrete.denominator) /
                                double(ival.discrete.numerator));
          }
          f.sizes.push_back(s);
        } else {
          s.stepwise = true;
          s.min_width = int(size.stepwise.min_width);
          s.min_height = int(size.stepwise.min_height);
          s.width = int(size.stepwise.max_width);
          s.height = int(size.stepwise.max_height);
          s.step_width = int(size.stepwise.step_width);
          s.step_height = int(size.stepwise.step_height);
          f.sizes.push_back(s);
          break;
        }
      }
      info.formats.push_back(std::move(f));
    }
    v4l2_queryctrl q{};
    q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    while (xioctl(*fd, VIDIOC_QUERYCTRL, &q) == 0) {
      const uint32_t id = q.id;
      if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS) {
        V4l2Control c;
        c.id = id;
        c.name = controlName(driverText(q.name, sizeof(q.name)).c_str());
        c.type = controlType(q.type);
        c.minimum = q.minimum;
        c.maximum = q.maximum;
        c.step = q.step;
        c.default_value = q.default_value;
        c.read_only = (q.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0;
        c.inactive = (q.flags & V4L2_CTRL_FLAG_INACTIVE) != 0;
        if (q.type == V4L2_CTRL_TYPE_INTEGER || q.type == V4L2_CTRL_TYPE_BOOLEAN ||
            q.type == V4L2_CTRL_TYPE_MENU || q.type == V4L2_CTRL_TYPE_INTEGER_MENU) {
          v4l2_control value{};
          value.id = id;
          c.value = xioctl(*fd, VIDIOC_G_CTRL, &value) == 0 ? value.value : c.default_value;
        }
        if (q.type == V4L2_CTRL_TYPE_MENU || q.type == V4L2_CTRL_TYPE_INTEGER_MENU) {
          for (int64_t i = q.minimum; i <= q.maximum && i - q.minimum < 64; ++i) {
            v4l2_querymenu m{};
            m.id = id;
            m.index = uint32_t(i);
            if (xioctl(*fd, VIDIOC_QUERYMENU, &m) != 0) continue;
            c.menu.emplace_back(i, q.type == V4L2_CTRL_TYPE_MENU
                                       ? driverText(m.name, sizeof(m.name))
                                       : std::to_string(m.value));
          }
        }
        info.controls.push_back(std::move(c));
      }
      q = v4l2_queryctrl{};
      q.id = id | V4L2_CTRL_FLAG_NEXT_CTRL;
    }
  }
  ::close(*fd);
  return info;
}

std::vector<V4l2DeviceInfo> listV4l2Cameras() {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) == 0 && name.size() > 5 &&
        std::all_of(name.begin() + 5, name.end(), [](char c) { return c >= '0' && c <= '9'; }))
      paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  std::vector<V4l2DeviceInfo> out;
  for (const auto& p : paths) {
    auto info = describeV4l2Device(p);
    if (info && info->capture) out.push_back(std::move(info.value()));
  }
  return out;
}

std::vector<std::string> V4l2Options::check() const {
  std::vector<std::string> problems;
  if (device.empty()) problems.push_back("no camera device given");
  if (width < 0 || height < 0 || (width == 0) != (height == 0))
    problems.push_back("the camera size must be WxH, both positive");
  if (!(fps >= 0 && fps <= 10000)) problems.push_back("the camera rate must be 0 to 10000 fps");
  if (buffers < 2 || buffers > 32) problems.push_back("the camera needs 2 to 32 driver buffers");
  if (!format.empty() && fourccFromText(format) == 0)
    problems.push_back("unknown camera format '" + format + "' (Fringe reads " + readableFormats() +
                       ")");
  if (frames_per_pattern < 1) problems.push_back("frames per pattern must be at least 1");
  if (first_phase_frame < 0) problems.push_back("the first phase frame must be 0 or later");
  if (pattern_count < 1) problems.push_back("the pattern count must be at least 1");
  return problems;
}

// The camera behind V4l2Camera: one open device node, its buffers and the MJPEG decoder.
class V4l2Device final : public V4l2Camera {
 public:
  V4l2Device() = default;
  ~V4l2Device() override;

  SourceFormat format() const override { return format_; }
  Result<ReadOutcome> read(Frame& frame) override;
  Result<ReadOutcome> skip() override;
  void stop() override;
  std::size_t buffersHeld() const override { return userptr_ ? std::size_t(buffer_count_) : 0; }
  Status prime(FramePool& pool) override;
  Result<ReadOutcome> exchange(FrameHandle& handle) override;
  void release() override;
  std::string describe() const override;
  std::vector<std::pair<std::string, double>> counters() const override;
  bool zeroCopy() const override { return userptr_; }
  uint32_t fourcc() const override { return fourcc_; }
  TimestampSource timestampSource() const override { return timestamp_source_; }
  const V4l2Stats& stats() const override { return stats_; }

 private:
  friend class V4l2Camera;  // open() sets the device up
  struct Buffer {
    void* data = nullptr;
    std::size_t length = 0;
  };
  // Waits for and dequeues one buffer; kStopped when stopped. `index`/`bytes`/info filled.
  Result<ReadOutcome> dequeue(uint32_t* index, std::size_t* bytes, FrameInfo* info);
  Status requeue(uint32_t index);
  Status startMmap();  // requests, maps and queues the driver's buffers, starts streaming
  Status streamOn();
  Status connect();   // opens and negotiates (open(), and again after an unplug)
  void dropDevice();  // closes the device and lets go of its buffers
  // After `loss` (an unplug): reconnects within reconnect_s, or returns why not.
  Status reconnect(const Status& loss);
  Status queueUserptr(uint32_t index);      // queues held_[index]'s pixels
  Status queueBuffer(v4l2_buffer& buffer);  // QBUF; an unplug is noted for reconnect()

  V4l2Options options_;
  int fd_ = -1, wake_fd_ = -1;
  std::vector<Buffer> buffers_;  // memory-mapped mode
  bool userptr_ = false, primed_ = false;
  std::string copy_reason_;  // why frames are copied, when they are
  int buffer_count_ = 0;
  // Zero-copy mode. own_pool_ (for read() without a pipeline) is declared before held_ so the
  // handles go back before the pool does.
  std::unique_ptr<FramePool> own_pool_;
  std::vector<FrameHandle> held_;  // by driver buffer index: the pooled frame queued there
  std::unique_ptr<internal::BackgroundJpegDecoder> jpeg_;  // MJPEG: decodes off the capture thread
  FramePool* pool_ = nullptr;  // borrowed in prime(), for priming again after a reconnect
  // A requeue or the stream's start found the device gone (with reconnect_s set): the next
  // dequeue reconnects.
  bool lost_ = false;
  bool streaming_ = false;
  uint32_t fourcc_ = 0;
  int bytesperline_ = 0;
  SourceFormat format_;
  TimestampSource timestamp_source_ = TimestampSource::kUnknown;
  std::string card_;
  std::atomic<bool> stopped_{false};
  internal::DriverSequence sequence_;
  V4l2Stats stats_;
};

Result<std::unique_ptr<V4l2Camera>> V4l2Camera::open(const V4l2Options& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  std::unique_ptr<V4l2Device> cam(new V4l2Device());
  cam->options_ = options;
  cam->wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (cam->wake_fd_ < 0) return ioError(std::string("eventfd: ") + errnoText(errno));
  FRINGE_RETURN_IF_ERROR(cam->connect());
  return std::unique_ptr<V4l2Camera>(std::move(cam));
}

// Opens the device and negotiates everything the options ask for; streaming starts here
// (memory-mapped) or in prime() (zero copy). Also used to reopen after an unplug.
Status V4l2Device::connect() {
  auto described = describeV4l2Device(options_.device);
  if (!described) return described.status();
  const V4l2DeviceInfo& info = *described;
  const std::string& path = options_.device;
  if (!info.capture)
    return badInput(path + " (" + info.card + ") is not a video capture device with streaming I/O");

  // The format: the one asked for, which the device must offer, or the best it offers.
  std::vector<std::string> offered;
  for (const auto& f : info.formats) offered.push_back(f.fourcc_text);
  const V4l2Format* chosen = nullptr;
  if (!options_.format.empty()) {
    const uint32_t want = fourccFromText(options_.format);
    for (const auto& f : info.formats)
      if (f.fourcc == want) chosen = &f;
    if (!chosen)
      return invalidArgument(path + " does not offer " + fourccText(want) + "; it offers " +
                             joined(offered));
  } else {
    for (const uint32_t f : kPreference) {
      for (const auto& d : info.formats)
        if (d.fourcc == f && !chosen) chosen = &d;
    }
    if (!chosen)
      return badInput(path + " offers no format Fringe reads (it offers " + joined(offered) +
                      "; Fringe reads " + readableFormats() + ")");
  }
  // The size: one the format lists (or within its stepwise range).
  if (options_.width > 0) {
    bool ok = chosen->sizes.empty();
    for (const auto& s : chosen->sizes) {
      if (s.stepwise)
        ok = ok || (options_.width >= s.min_width && options_.width <= s.width &&
                    options_.height >= s.min_height && options_.height <= s.height);
      else
        ok = ok || (options_.width == s.width && options_.height == s.height);
    }
    if (!ok)
      return invalidArgument(path + " does not offer " + chosen->fourcc_text + " at " +
                             std::to_string(options_.width) + "x" +
                             std::to_string(options_.height) + "; it offers " + sizesText(*chosen));
  }

  card_ = info.card;
  auto fd = openDevice(path);
  if (!fd) return fd.status();
  fd_ = *fd;

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_G_FMT, &fmt) != 0)
    return ioError("cannot read the format of " + path + ": " + errnoText(errno));
  if (options_.width > 0) {
    fmt.fmt.pix.width = uint32_t(options_.width);
    fmt.fmt.pix.height = uint32_t(options_.height);
  }
  fmt.fmt.pix.pixelformat = chosen->fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  // The driver's own pitch for this format: a pitch left from the previous format would be
  // taken as a request for padded rows.
  fmt.fmt.pix.bytesperline = 0;
  fmt.fmt.pix.sizeimage = 0;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) {
    if (errno == EBUSY) return ioError(path + " is busy (another program is streaming from it)");
    return ioError("cannot set " + chosen->fourcc_text + " on " + path + ": " + errnoText(errno));
  }
  if (fmt.fmt.pix.pixelformat != chosen->fourcc)
    return badInput(path + " would not take " + chosen->fourcc_text + " (it chose " +
                    fourccText(fmt.fmt.pix.pixelformat) + ")");
  if (options_.width > 0 &&
      (int(fmt.fmt.pix.width) != options_.width || int(fmt.fmt.pix.height) != options_.height))
    return badInput(path + " chose " + std::to_string(fmt.fmt.pix.width) + "x" +
                    std::to_string(fmt.fmt.pix.height) + " instead of " +
                    std::to_string(options_.width) + "x" + std::to_string(options_.height));
  if (fmt.fmt.pix.field != V4L2_FIELD_NONE && fmt.fmt.pix.field != V4L2_FIELD_ANY)
    return badInput(path + " delivers interlaced fields; Fringe needs progressive frames");
  fourcc_ = fmt.fmt.pix.pixelformat;
  if (fourcc_ == V4L2_PIX_FMT_MJPEG) FRINGE_RETURN_IF_ERROR(internal::prepareJpegDecoding());
  bytesperline_ = int(fmt.fmt.pix.bytesperline);
  if (bytesperline_ == 0)
    bytesperline_ =
        int(fmt.fmt.pix.width) *
        (v4l2BitDepth(fourcc_) > 8 || fourcc_ == V4L2_PIX_FMT_YUYV || fourcc_ == V4L2_PIX_FMT_UYVY
             ? 2
             : 1);
  format_.width = int(fmt.fmt.pix.width);
  format_.height = int(fmt.fmt.pix.height);
  format_.bit_depth = v4l2BitDepth(fourcc_);

  // The rate: one the size lists, set as a frame interval; the driver's answer is what counts.
  const V4l2FrameSize* size = nullptr;
  for (const auto& s : chosen->sizes)
    if (!s.stepwise && s.width == format_.width && s.height == format_.height) size = &s;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const bool have_parm = xioctl(fd_, VIDIOC_G_PARM, &parm) == 0;
  if (options_.fps > 0) {
    if (size && !size->rates.empty() &&
        std::none_of(size->rates.begin(), size->rates.end(),
                     [&](double r) { return std::fabs(r - options_.fps) < 1e-3 * r; })) {
      std::vector<std::string> rates;
      for (double r : size->rates) rates.push_back(rateText(r));
      return invalidArgument(path + " does not offer " + rateText(options_.fps) + " fps at " +
                             std::to_string(size->width) + "x" + std::to_string(size->height) +
                             "; it offers " + joined(rates) + " fps");
    }
    if (!have_parm || !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME))
      return invalidArgument(path + " does not let its frame rate be set");
    const uint32_t denominator = uint32_t(std::lround(options_.fps * 1000.0));
    const uint32_t divisor = std::gcd(1000u, denominator);
    parm.parm.capture.timeperframe.numerator = 1000u / divisor;
    parm.parm.capture.timeperframe.denominator = denominator / divisor;
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) != 0)
      return ioError("cannot set " + rateText(options_.fps) + " fps on " + path + ": " +
                     errnoText(errno));
  }
  if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator > 0)
    format_.frames_per_second = double(parm.parm.capture.timeperframe.denominator) /
                                double(parm.parm.capture.timeperframe.numerator);

  // Controls, by name or id, checked against what the device says about each.
  for (const auto& [name, value] : options_.controls) {
    const V4l2Control* control = nullptr;
    char* end = nullptr;
    const unsigned long id = std::strtoul(name.c_str(), &end, 0);
    for (const auto& c : info.controls)
      if (c.name == name || (end && *end == '\0' && !name.empty() && c.id == id)) control = &c;
    if (!control) {
      std::vector<std::string> names;
      for (const auto& c : info.controls) names.push_back(c.name);
      return invalidArgument(path + " has no control '" + name + "'; it has " + joined(names));
    }
    if (control->read_only)
      return invalidArgument(path + ": control " + control->name + " is read-only");
    if (control->type != "button" && (value < control->minimum || value > control->maximum))
      return invalidArgument(
          path + ": control " + control->name + " takes " + std::to_string(control->minimum) +
          " to " + std::to_string(control->maximum) + " (got " + std::to_string(value) + ")");
    v4l2_control set{};
    set.id = control->id;
    set.value = int32_t(value);
    if (xioctl(fd_, VIDIOC_S_CTRL, &set) != 0)
      return ioError(path + ": cannot set " + control->name + " to " + std::to_string(value) +
                     ": " + errnoText(errno) +
                     (errno == EACCES || errno == EBUSY
                          ? " (an automatic mode may hold it: turn that off first)"
                          : ""));
  }

  buffer_count_ = options_.buffers;
  // Zero copy where the frame needs no conversion: the driver writes into pooled frames.
  const int w = format_.width;
  const bool packed_mono = (fourcc_ == V4L2_PIX_FMT_GREY && bytesperline_ == w) ||
                           (fourcc_ == V4L2_PIX_FMT_Y16 && bytesperline_ == 2 * w);
  if (!options_.zero_copy) {
    copy_reason_ = "zero copy turned off";
  } else if (fourcc_ != V4L2_PIX_FMT_GREY && fourcc_ != V4L2_PIX_FMT_Y16) {
    copy_reason_ = fourccText(fourcc_) + " needs converting";
  } else if (!packed_mono) {
    copy_reason_ = "rows padded to " + std::to_string(bytesperline_) + " bytes";
  }
  if (options_.zero_copy && packed_mono) {
    v4l2_requestbuffers req{};
    req.count = uint32_t(options_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_USERPTR;
    if (xioctl(fd_, VIDIOC_REQBUFS, &req) == 0 && req.count >= 2) {
      userptr_ = true;
      buffer_count_ = int(req.count);
      return Status::ok();  // streaming starts in prime(), with the pipeline's frames
    }
    if (errno == EBUSY) return ioError(path + " is busy (another program is streaming from it)");
    copy_reason_ = "the driver takes no user-pointer buffers (" + errnoText(errno) + ")";
  }
  return startMmap();
}

Status V4l2Device::startMmap() {
  const std::string& path = options_.device;
  v4l2_requestbuffers req{};
  req.count = uint32_t(options_.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) != 0) {
    if (errno == EBUSY) return ioError(path + " is busy (another program is streaming from it)");
    return ioError(path + " does not stream through memory-mapped buffers: " + errnoText(errno));
  }
  if (req.count < 2)
    return ioError(path + " granted only " + std::to_string(req.count) + " buffer");
  buffer_count_ = int(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0)
      return ioError("cannot query buffer " + std::to_string(i) + " of " + path + ": " +
                     errnoText(errno));
    void* data = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (data == MAP_FAILED)
      return ioError("cannot map a buffer of " + path + ": " + errnoText(errno));
    buffers_.push_back({data, b.length});
    if (xioctl(fd_, VIDIOC_QBUF, &b) != 0)
      return ioError("cannot queue a buffer of " + path + ": " + errnoText(errno));
  }
  return streamOn();
}

Status V4l2Device::streamOn() {
  const std::string& path = options_.device;
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0) {
    if (errno == EBUSY) return ioError(path + " is busy (another program is streaming from it)");
    if (errno == ENODEV && options_.reconnect_s > 0) {
      // Unplugged between the negotiation and the start (a slow start-up makes this likely):
      // the same wait as an unplug mid-stream.
      lost_ = true;  // the next dequeue reconnects
      return Status::ok();
    }
    if (errno == EPIPE)
      return badInput(path +
                      ": its media pipeline is not set up (the linked subdevices' formats differ; "
                      "set them with media-ctl)");
    return ioError("cannot start streaming from " + path + ": " + errnoText(errno));
  }
  streaming_ = true;
  return Status::ok();
}

Status V4l2Device::queueUserptr(uint32_t index) {
  Frame& f = *held_[index];
  if (f.width() != format_.width || f.height() != format_.height ||
      f.info.bit_depth != format_.bit_depth)
    return internalError("a pooled frame is not the camera's size and depth");
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_USERPTR;
  b.index = index;
  void* data = format_.bit_depth == 8 ? static_cast<void*>(f.pixels8.data())
                                      : static_cast<void*>(f.pixels16.data());
  b.m.userptr = reinterpret_cast<unsigned long>(data);
  b.length = uint32_t(std::size_t(format_.width) * std::size_t(format_.height) *
                      (format_.bit_depth > 8 ? 2 : 1));
  return queueBuffer(b);
}

Status V4l2Device::queueBuffer(v4l2_buffer& b) {
  if (xioctl(fd_, VIDIOC_QBUF, &b) == 0) return Status::ok();
  if (errno == ENODEV && options_.reconnect_s > 0) {
    lost_ = true;  // the next dequeue reconnects
    return Status::ok();
  }
  if (errno == ENODEV) return ioError("camera " + options_.device + " disconnected");
  return ioError("cannot give a buffer back to " + options_.device + ": " + errnoText(errno));
}

Status V4l2Device::prime(FramePool& pool) {
  pool_ = &pool;
  if (!userptr_ || primed_) return Status::ok();
  held_.clear();
  held_.resize(std::size_t(buffer_count_));
  Status queued = Status::ok();
  for (int i = 0; i < buffer_count_ && queued.isOk(); ++i) {
    auto h = pool.acquire();
    if (!h) return internalError("the frame pool has no frame for the camera's buffers");
    (*h)->info.bit_depth = format_.bit_depth;
    held_[std::size_t(i)] = std::move(*h);
    queued = queueUserptr(uint32_t(i));
  }
  if (!queued.isOk()) {
    // The driver takes no user memory after all (some need physically contiguous buffers):
    // memory-mapped buffers and one copy instead.
    held_.clear();
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_USERPTR;
    xioctl(fd_, VIDIOC_REQBUFS, &req);
    userptr_ = false;
    copy_reason_ = "the driver refused user memory (" + queued.message() + ")";
    return startMmap();
  }
  FRINGE_RETURN_IF_ERROR(streamOn());
  primed_ = true;
  return Status::ok();
}

void V4l2Device::release() {
  if (!userptr_) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);  // the driver lets go of every queued frame
    streaming_ = false;
  }
  held_.clear();
  primed_ = false;
}

V4l2Device::~V4l2Device() {
  if (fd_ >= 0 && streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  held_.clear();  // only now that the driver no longer writes into them
  for (const Buffer& b : buffers_) ::munmap(b.data, b.length);
  if (fd_ >= 0) ::close(fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void V4l2Device::dropDevice() {
  if (fd_ >= 0 && streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);  // fails on a vanished device; closing is what counts
  }
  streaming_ = false;
  held_.clear();
  for (const Buffer& b : buffers_) ::munmap(b.data, b.length);
  buffers_.clear();
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  userptr_ = primed_ = false;
  copy_reason_.clear();
}

Status V4l2Device::reconnect(const Status& loss) {
  if (!(options_.reconnect_s > 0)) return loss;
  const auto lost_at = std::chrono::steady_clock::now();
  dropDevice();
  ++stats_.disconnects;
  FRINGE_LOG(
      kCapture, kWarn,
      loss.message() << "; waiting up to " << options_.reconnect_s << " s for it to come back");
  for (;;) {
    // Every quarter second, or at once when stopped.
    pollfd wake{wake_fd_, POLLIN, 0};
    ::poll(&wake, 1, 250);
    if (stopped_.load()) return Status::ok();  // the caller sees the stop
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - lost_at).count();
    if (waited > options_.reconnect_s)
      return ioError(loss.message() + " and did not come back within " +
                     rateText(options_.reconnect_s) + " s");
    struct stat st {};
    if (::stat(options_.device.c_str(), &st) != 0) continue;
    Status connected = connect();
    if (connected.isOk() && userptr_ && pool_) connected = prime(*pool_);
    if (!connected.isOk() || lost_) {  // e.g. still settling, or gone again: try again
      lost_ = false;
      dropDevice();
      continue;
    }
    // The driver counts from 0 again: go on after the frames the outage cost, so the gap shows.
    const double fps = format_.frames_per_second > 0 ? format_.frames_per_second : 30.0;
    sequence_.restartAfter(uint64_t(std::llround(waited * fps)));
    ++stats_.reconnects;
    FRINGE_LOG(kCapture, kWarn,
               "camera " << options_.device << " is back after " << waited << " s");
    return Status::ok();
  }
}

void V4l2Device::stop() {
  stopped_.store(true);
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  }
}

Result<ReadOutcome> V4l2Device::dequeue(uint32_t* index, std::size_t* bytes, FrameInfo* info) {
  const std::string& path = options_.device;
  for (;;) {
    if (stopped_.load()) return ReadOutcome::kStopped;
    if (lost_) {
      lost_ = false;
      FRINGE_RETURN_IF_ERROR(reconnect(ioError("camera " + path + " disconnected")));
      continue;
    }
    pollfd fds[2] = {{fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    // A camera that sends nothing for this long is stalled or waits for a trigger that
    // never comes: say so rather than hang.
    const int timeout_ms = options_.stall_timeout_s > 0 ? int(options_.stall_timeout_s * 1000) : -1;
    const int n = ::poll(fds, 2, timeout_ms);
    if (n < 0) {
      if (errno == EINTR) continue;
      return ioError("waiting for " + path + ": " + errnoText(errno));
    }
    if (stopped_.load()) return ReadOutcome::kStopped;
    if (n == 0)
      return ioError("no frame from " + path + " for " + rateText(options_.stall_timeout_s) +
                     " s (camera stalled, or waiting for a trigger)");
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = userptr_ ? V4L2_MEMORY_USERPTR : V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN) continue;
      if (errno == ENODEV || errno == EIO) {
        const Status loss = errno == ENODEV
                                ? ioError("camera " + path + " disconnected")
                                : ioError("camera " + path + " failed (I/O error; unplugged?)");
        FRINGE_RETURN_IF_ERROR(reconnect(loss));
        continue;
      }
      if (errno == EPIPE)
        return ioError("camera " + path + " stopped: its pipeline is not set up (EPIPE)");
      return ioError("cannot take a frame from " + path + ": " + errnoText(errno));
    }
    const MonotonicTime dequeued = monotonicNow();
    if (b.index >= (userptr_ ? held_.size() : buffers_.size()))
      return ioError(path + " returned a buffer it never had");
    ++stats_.frames;
    const uint64_t sequence = sequence_.next(b.sequence, &stats_);
    info->sequence = sequence;
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
      info->timestamp = MonotonicTime(std::chrono::seconds(b.timestamp.tv_sec) +
                                      std::chrono::microseconds(b.timestamp.tv_usec));
      info->timestamp_source =
          (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE
              ? TimestampSource::kStartOfExposure
              : TimestampSource::kEndOfFrame;
      if (info->timestamp > dequeued) ++stats_.late_timestamps;  // allowed: never assume ts <= now
    } else {
      info->timestamp = dequeued;
      info->timestamp_source = TimestampSource::kHostArrival;
    }
    timestamp_source_ = info->timestamp_source;
    info->pattern_count = options_.pattern_count;
    info->pattern_index = internal::freeRunPattern(
        sequence, options_.frames_per_pattern, options_.first_phase_frame, options_.pattern_count);
    *index = b.index;
    *bytes = (b.flags & V4L2_BUF_FLAG_ERROR) ? 0 : b.bytesused;
    return ReadOutcome::kFrame;
  }
}

Status V4l2Device::requeue(uint32_t index) {
  if (userptr_) return queueUserptr(index);
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  return queueBuffer(b);
}

Result<ReadOutcome> V4l2Device::exchange(FrameHandle& handle) {
  if (!userptr_) return read(*handle);
  if (!primed_) return internalError("a zero-copy camera must be primed with the pool first");
  for (;;) {
    uint32_t index = 0;
    std::size_t bytes = 0;
    FrameInfo info;
    auto got = dequeue(&index, &bytes, &info);
    if (!got || *got != ReadOutcome::kFrame) return got;
    if (!userptr_) {  // reconnected with memory-mapped buffers after all
      FRINGE_RETURN_IF_ERROR(requeue(index));
      return read(*handle);
    }
    if (bytes == 0) {
      ++stats_.corrupt;
      FRINGE_RETURN_IF_ERROR(requeue(index));
      continue;
    }
    // The driver filled held_[index] in place: it goes out, the fresh frame goes in.
    info.bit_depth = format_.bit_depth;
    (*held_[index]).info = info;
    std::swap(handle, held_[index]);
    (*held_[index]).info.bit_depth = format_.bit_depth;
    FRINGE_RETURN_IF_ERROR(queueUserptr(index));
    ++stats_.zero_copy_frames;
    return ReadOutcome::kFrame;
  }
}

Result<ReadOutcome> V4l2Device::read(Frame& frame) {
  if (userptr_) {
    // Without a pipeline: the camera's own pool, and a copy out of it.
    if (!primed_) {
      const int w = format_.width, h = format_.height, depth = format_.bit_depth;
      if (!own_pool_)
        own_pool_ = std::make_unique<FramePool>(
            std::size_t(buffer_count_) + 1, [&](std::size_t) { return makeFrame(w, h, depth); });
      FRINGE_RETURN_IF_ERROR(prime(*own_pool_));
      if (!userptr_) return read(frame);  // prime() fell back to memory-mapped buffers
    }
    auto spare = own_pool_->acquire();
    if (!spare) return internalError("the camera's own frame pool is empty");
    auto got = exchange(*spare);
    if (!got || *got != ReadOutcome::kFrame) return got;
    --stats_.zero_copy_frames;  // copied below after all
    if (frame.width() != format_.width || frame.height() != format_.height)
      return internalError("the frame is not the camera's size");
    const Frame& filled = **spare;
    const auto start = std::chrono::steady_clock::now();
    if (format_.bit_depth == 8)
      std::memcpy(frame.pixels8.data(), filled.pixels8.data(),
                  std::size_t(format_.width) * format_.height);
    else
      std::memcpy(frame.pixels16.data(), filled.pixels16.data(),
                  std::size_t(format_.width) * format_.height * 2);
    stats_.convert_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats_.bytes_converted +=
        std::size_t(format_.width) * format_.height * (format_.bit_depth > 8 ? 2 : 1);
    frame.info = filled.info;
    return ReadOutcome::kFrame;
  }
  for (;;) {
    uint32_t index = 0;
    std::size_t bytes = 0;
    FrameInfo info;
    auto got = dequeue(&index, &bytes, &info);
    if (!got || *got != ReadOutcome::kFrame) return got;
    if (userptr_) {  // reconnected with user-pointer buffers
      FRINGE_RETURN_IF_ERROR(requeue(index));
      return read(frame);
    }
    if (bytes == 0) {
      // The driver flagged the buffer as corrupt: give it back; its sequence number is used
      // up, so the next frame shows the gap.
      ++stats_.corrupt;
      FRINGE_RETURN_IF_ERROR(requeue(index));
      continue;
    }
    if (frame.width() != format_.width || frame.height() != format_.height)
      return internalError("the pipeline's frame is not the camera's size");
    if (fourcc_ == V4L2_PIX_FMT_MJPEG) {
      // Decoded on the decoder's thread: here only the compressed bytes are copied out, and
      // the frame before comes back decoded.
      if (!jpeg_)
        jpeg_ = std::make_unique<internal::BackgroundJpegDecoder>(format_.width, format_.height,
                                                                  buffers_[index].length);
      const auto start = std::chrono::steady_clock::now();
      auto decoded = jpeg_->exchange(static_cast<const uint8_t*>(buffers_[index].data),
                                     std::min(bytes, buffers_[index].length), info, frame);
      stats_.convert_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      FRINGE_RETURN_IF_ERROR(requeue(index));
      if (!decoded) {
        ++stats_.corrupt;  // a JPEG that does not decode: dropped, the gap shows
        continue;
      }
      if (!*decoded) continue;  // the first frame: it is decoding now
      stats_.bytes_converted += std::size_t(format_.width) * std::size_t(format_.height);
      return ReadOutcome::kFrame;
    }
    const auto start = std::chrono::steady_clock::now();
    const Status converted =
        convertV4l2Buffer(fourcc_, static_cast<const uint8_t*>(buffers_[index].data),
                          std::min(bytes, buffers_[index].length), format_.width, format_.height,
                          bytesperline_, frame);
    stats_.convert_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    FRINGE_RETURN_IF_ERROR(requeue(index));
    if (!converted.isOk()) {
      ++stats_.corrupt;  // e.g. a truncated JPEG: dropped, the gap shows
      continue;
    }
    stats_.bytes_converted +=
        std::size_t(format_.width) * std::size_t(format_.height) * (format_.bit_depth > 8 ? 2 : 1);
    const int depth = frame.info.bit_depth;
    frame.info = info;
    frame.info.bit_depth = depth;
    return ReadOutcome::kFrame;
  }
}

Result<ReadOutcome> V4l2Device::skip() {
  if (userptr_ && !primed_)
    return internalError("a zero-copy camera must be primed with the pool first");
  uint32_t index = 0;
  std::size_t bytes = 0;
  FrameInfo info;
  auto got = dequeue(&index, &bytes, &info);
  if (!got || *got != ReadOutcome::kFrame) return got;
  FRINGE_RETURN_IF_ERROR(requeue(index));
  return ReadOutcome::kFrame;
}

std::vector<std::pair<std::string, double>> V4l2Device::counters() const {
  return {{"frames", double(stats_.frames)},
          {"gaps", double(stats_.gaps)},
          {"missing", double(stats_.missing)},
          {"repeated", double(stats_.repeated)},
          {"late_timestamps", double(stats_.late_timestamps)},
          {"corrupt", double(stats_.corrupt)},
          {"zero_copy_frames", double(stats_.zero_copy_frames)},
          {"disconnects", double(stats_.disconnects)},
          {"reconnects", double(stats_.reconnects)},
          {"copy_ms_per_frame",
           stats_.frames ? 1000.0 * stats_.convert_seconds / double(stats_.frames) : 0.0}};
}

std::string V4l2Device::describe() const {
  const char* ts = timestamp_source_ == TimestampSource::kStartOfExposure ? "start of exposure"
                   : timestamp_source_ == TimestampSource::kEndOfFrame    ? "end of frame"
                   : timestamp_source_ == TimestampSource::kHostArrival   ? "host arrival"
                                                                          : "not yet seen";
  char b[256];
  const std::string rate = format_.frames_per_second > 0
                               ? "at " + rateText(format_.frames_per_second) + " fps"
                               : "(rate not reported)";
  std::snprintf(
      b, sizeof(b), "v4l2 %s (%s): %s %dx%d %s, %d %s buffers, timestamps %s",
      options_.device.c_str(), card_.c_str(), fourccText(fourcc_).c_str(), format_.width,
      format_.height, rate.c_str(), buffer_count_,
      userptr_ ? "zero-copy (user pointer)" : ("memory-mapped (" + copy_reason_ + ")").c_str(), ts);
  return b;
}

}  // namespace fringe::capture
