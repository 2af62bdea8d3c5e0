// Capture tests against the kernel's own drivers. They run inside the VM suite's guest
// (tests/vm/run-vm-tests boots Debian's kernel and runs tests/vm/guest/*.sh, which load the
// driver and start this binary); on a machine without the driver loaded they fail, they do
// not skip: this binary is not part of the host's ctest run.
//
// vivid (drivers/media/test-drivers/vivid): discovery, every format Fringe reads giving the
// same luma, 60 fps with the driver's sequence numbers and timestamps, its dropped-buffer
// injection seen as gaps, bad requests answered with what is supported, a busy device,
// permissions, and an unplug. vimc: through V4L2 once media-ctl has set its pipeline, and
// through libcamera's vimc pipeline handler. v4l2loopback: the full pipeline on the virtual
// rig's frames delivered by the kernel, against the ground truth.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <thread>

#include "fringe/capture/libcamera_camera.h"
#include "fringe/capture/v4l2_camera.h"
#include "fringe/decode/calibration.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/image_io.h"
#include "fringe/io/writers.h"
#include "test_support.h"

namespace fringe::capture {
namespace {

// The vivid capture node, found by driver name (its number depends on what else is loaded).
std::string vividCapture() {
  for (const auto& d : listV4l2Cameras())
    if (d.driver == "vivid") return d.path;
  return "";
}

// vivid's video output node (same driver, not a capture device).
std::string vividOutput() {
  for (int i = 0; i < 64; ++i) {
    const std::string path = "/dev/video" + std::to_string(i);
    auto d = describeV4l2Device(path);
    if (d && d->driver == "vivid" && !d->capture) return path;
  }
  return "";
}

// Sets a control through a second file descriptor, as another program would.
bool setControlById(const std::string& path, const std::string& name, int64_t value) {
  auto info = describeV4l2Device(path);
  if (!info) return false;
  for (const auto& c : info->controls) {
    if (c.name != name) continue;
    const int fd = ::open(path.c_str(), O_RDWR);
    if (fd < 0) return false;
    v4l2_control set{};
    set.id = c.id;
    set.value = int32_t(value);
    const bool ok = ::ioctl(fd, VIDIOC_S_CTRL, &set) == 0;
    ::close(fd);
    return ok;
  }
  return false;
}

double meanLuma(const Frame& f) {
  double sum = 0;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      sum += f.info.bit_depth == 8 ? f.pixels8.at(x, y) : f.pixels16.at(x, y) / 256.0;
  return sum / (double(f.width()) * f.height());
}

// vivid's GREY stream at a size and rate.
V4l2Options vividGrey(const std::string& device, int width, int height, double fps) {
  V4l2Options o;
  o.device = device;
  o.format = "GREY";
  o.width = width;
  o.height = height;
  o.fps = fps;
  return o;
}

class Vivid : public ::testing::Test {
 protected:
  void SetUp() override {
    device_ = vividCapture();
    ASSERT_FALSE(device_.empty()) << "no vivid capture device: the guest script loads vivid";
  }
  std::string device_;
};

TEST_F(Vivid, CamerasListsTheDriverWithItsFormatsSizesRatesAndControls) {
  const auto r = test::runFringe({"cameras", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const nlohmann::json* vivid = nullptr;
  for (const auto& d : j)
    if (d["driver"] == "vivid") vivid = &d;
  ASSERT_NE(vivid, nullptr) << r.out;
  std::set<std::string> formats;
  bool rates_listed = false;
  for (const auto& f : (*vivid)["formats"]) {
    if (f["usable"].get<bool>()) formats.insert(f["fourcc"].get<std::string>());
    for (const auto& s : f["sizes"])
      if (s["width"] == 320 && s["height"] == 180 && !s["fps"].empty() && s["fps"].back() == 60.0)
        rates_listed = true;
  }
  for (const char* f : {"GREY", "Y16", "YUYV", "NV12"}) EXPECT_TRUE(formats.count(f)) << f;
  EXPECT_TRUE(rates_listed) << "320x180 at up to 60 fps";
  bool drop_control = false;
  for (const auto& c : (*vivid)["controls"])
    drop_control = drop_control || c["name"] == "percentage_of_dropped_buffers";
  EXPECT_TRUE(drop_control);
  const auto text = test::runFringe({"cameras"});
  EXPECT_NE(text.out.find("vivid"), std::string::npos) << text.out;
}

TEST_F(Vivid, CapturesAt60FpsWithTheDriversSequenceAndTimestamps) {
  V4l2Options o = vividGrey(device_, 320, 180, 60);
  auto cam = V4l2Camera::open(o);
  ASSERT_TRUE(cam) << cam.status().message();
  EXPECT_EQ((*cam)->format().frames_per_second, 60.0);
  Frame frame = makeFrame(320, 180, 8);
  constexpr int kFrames = 180;
  std::vector<uint64_t> sequence;
  std::vector<MonotonicTime> stamps;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kFrames; ++i) {
    auto got = (*cam)->read(frame);
    ASSERT_TRUE(got) << got.status().message();
    ASSERT_EQ(*got, ReadOutcome::kFrame);
    sequence.push_back(frame.info.sequence);
    stamps.push_back(frame.info.timestamp);
    EXPECT_EQ(frame.info.pattern_index, int(frame.info.sequence % 3));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  uint64_t jumps = 0;
  for (std::size_t i = 1; i < sequence.size(); ++i) {
    ASSERT_GT(sequence[i], sequence[i - 1]);
    jumps += sequence[i] - sequence[i - 1] - 1;
    EXPECT_GE(stamps[i], stamps[i - 1]) << "timestamps never go back";
  }
  const V4l2Stats& st = (*cam)->stats();
  EXPECT_EQ(st.missing, jumps) << "every skipped sequence number is counted";
  // Under TCG the guest falls behind now and then and vivid skips a number (1 to 4 in 180 seen
  // on a busy host): a few are emulation, a steady loss is not.
  EXPECT_LE(st.missing, uint64_t(kFrames / 20))
      << "under TCG vivid may skip a number when the guest falls behind";
  const double span = std::chrono::duration<double>(stamps.back() - stamps.front()).count();
  const double rate = double(sequence.back() - sequence.front()) / span;
  EXPECT_NEAR(rate, 60.0, 1.0) << "the driver's timestamps";
  EXPECT_EQ(frame.info.timestamp_source, TimestampSource::kEndOfFrame) << "vivid's default";
  EXPECT_TRUE((*cam)->zeroCopy()) << "vivid takes user-pointer buffers for GREY";
  std::printf(
      "vivid GREY 320x180 at 60 fps: %d frames, %.2f fps by the driver's timestamps, %.2f by the "
      "wall clock, %llu gaps (%llu missing), %llu repeated numbers renumbered, %llu of %d "
      "timestamps later than the dequeue, luma copy %.4f ms/frame\n",
      kFrames, rate, double(kFrames - 1) / wall, static_cast<unsigned long long>(st.gaps),
      static_cast<unsigned long long>(st.missing), static_cast<unsigned long long>(st.repeated),
      static_cast<unsigned long long>(st.late_timestamps), kFrames,
      1000.0 * st.convert_seconds / double(st.frames));
}

TEST_F(Vivid, SustainsItsRateAtLargerSizes) {
  // vivid's own ceilings: 25 fps at 640x480, 12.5 fps at 1280x720 (its frame-interval table).
  const struct {
    int w, h;
    double fps;
    int frames;
  } modes[] = {{640, 480, 25, 75}, {1280, 720, 12.5, 30}};
  for (const auto& m : modes) {
    V4l2Options o;
    o.device = device_;
    o.format = "GREY";
    o.width = m.w;
    o.height = m.h;
    o.fps = m.fps;
    auto cam = V4l2Camera::open(o);
    ASSERT_TRUE(cam) << cam.status().message();
    Frame frame = makeFrame(m.w, m.h, 8);
    MonotonicTime first{}, last{};
    uint64_t first_seq = 0, last_seq = 0;
    for (int i = 0; i < m.frames; ++i) {
      auto got = (*cam)->read(frame);
      ASSERT_TRUE(got) << got.status().message();
      if (i == 0) {
        first = frame.info.timestamp;
        first_seq = frame.info.sequence;
      }
      last = frame.info.timestamp;
      last_seq = frame.info.sequence;
    }
    const double rate =
        double(last_seq - first_seq) / std::chrono::duration<double>(last - first).count();
    EXPECT_NEAR(rate, m.fps, 0.05 * m.fps);
    std::printf(
        "vivid GREY %dx%d at %g fps: %d frames, %.2f fps by the driver's timestamps, %llu gaps\n",
        m.w, m.h, m.fps, m.frames, rate, static_cast<unsigned long long>((*cam)->stats().gaps));
  }
}

TEST_F(Vivid, EveryFormatGivesTheSameLuma) {
  // A still picture (the counters off the on-screen text), so formats can be compared.
  std::map<std::string, double> means;
  for (const char* format :
       {"GREY", "Y10", "Y12", "Y16", "YUYV", "UYVY", "NV12", "NV21", "YU12", "YV12"}) {
    V4l2Options o;
    o.device = device_;
    o.format = format;
    o.width = 640;
    o.height = 480;
    o.fps = 25;
    o.controls = {{"osd_text_mode", 2}};
    auto cam = V4l2Camera::open(o);
    ASSERT_TRUE(cam) << format << ": " << cam.status().message();
    Frame frame = makeFrame(640, 480, v4l2BitDepth((*cam)->fourcc()));
    for (int i = 0; i < 3; ++i) {
      auto got = (*cam)->read(frame);
      ASSERT_TRUE(got) << got.status().message();
    }
    means[format] = meanLuma(frame);
  }
  std::string line;
  for (const auto& [f, m] : means) line += f + " " + std::to_string(m) + "  ";
  std::printf("vivid 640x480 colour bars, mean luma per format: %s\n", line.c_str());
  // vivid draws mono formats full range and YUV ones in studio range (16..235): within each
  // family every format gives exactly the same luma, across them the range mapping applies.
  for (const char* f : {"Y10", "Y12", "Y16"})
    EXPECT_EQ(means[f], means["GREY"]) << f << ": " << line;
  for (const char* f : {"UYVY", "NV12", "NV21", "YU12", "YV12"})
    EXPECT_EQ(means[f], means["YUYV"]) << f << ": " << line;
  EXPECT_NEAR(means["YUYV"], 16.0 + means["GREY"] * 219.0 / 255.0, 1.0) << line;
}

TEST_F(Vivid, DroppedBuffersShowAsGapsInTheSequence) {
  V4l2Options o = vividGrey(device_, 320, 180, 60);
  o.controls = {{"percentage_of_dropped_buffers", 20}};
  auto cam = V4l2Camera::open(o);
  ASSERT_TRUE(cam) << cam.status().message();
  Frame frame = makeFrame(320, 180, 8);
  uint64_t first = 0, last = 0;
  for (int i = 0; i < 100; ++i) {
    auto got = (*cam)->read(frame);
    ASSERT_TRUE(got) << got.status().message();
    if (i == 0) first = frame.info.sequence;
    last = frame.info.sequence;
  }
  const V4l2Stats& st = (*cam)->stats();
  EXPECT_EQ(last - first + 1, 100 + st.missing) << "frames + missing = the sequence span";
  EXPECT_GE(st.missing, 8u);
  EXPECT_LE(st.missing, 50u);
  EXPECT_GE(st.gaps, 5u);
  std::printf(
      "vivid dropping 20%%: 100 frames, %llu gaps, %llu sequence numbers missing, %llu repeated "
      "numbers renumbered\n",
      static_cast<unsigned long long>(st.gaps), static_cast<unsigned long long>(st.missing),
      static_cast<unsigned long long>(st.repeated));
  // Back to normal for the tests after this one.
  cam->reset();
  EXPECT_TRUE(setControlById(device_, "percentage_of_dropped_buffers", 0));
}

TEST_F(Vivid, BadRequestsSayWhatIsSupported) {
  auto expectError = [&](V4l2Options o, const std::string& expected) {
    o.device = o.device.empty() ? device_ : o.device;
    auto cam = V4l2Camera::open(o);
    ASSERT_FALSE(cam) << expected;
    EXPECT_NE(cam.status().message().find(expected), std::string::npos) << cam.status().message();
    EXPECT_EQ(cam.status().message().find('\n'), std::string::npos);
  };
  V4l2Options size;
  size.format = "GREY";
  size.width = 333;
  size.height = 333;
  expectError(size, "does not offer GREY at 333x333; it offers 320x180, 640x360, 640x480");
  V4l2Options rate;
  rate.format = "GREY";
  rate.width = 640;
  rate.height = 480;
  rate.fps = 60;
  expectError(rate, "does not offer 60 fps at 640x480; it offers 1, 2, 4, 5, 10, 12.5, 15, 25 fps");
  V4l2Options mjpeg;
  mjpeg.format = "MJPG";
  expectError(mjpeg, "does not offer MJPG; it offers");
  V4l2Options control;
  control.controls = {{"no_such_control", 1}};
  expectError(control, "has no control 'no_such_control'; it has");
  V4l2Options range;
  range.controls = {{"percentage_of_dropped_buffers", 500}};
  expectError(range, "control percentage_of_dropped_buffers takes 0 to 100 (got 500)");
  const std::string output = vividOutput();
  ASSERT_FALSE(output.empty());
  V4l2Options not_capture;
  not_capture.device = output;
  expectError(not_capture, "is not a video capture device");

  // Busy: a second program cannot stream while the first does.
  V4l2Options first;
  first.device = device_;
  auto streaming = V4l2Camera::open(first);
  ASSERT_TRUE(streaming) << streaming.status().message();
  expectError(V4l2Options{}, "is busy (another program is streaming from it)");
  const auto busy = test::runFringe(
      {"run", "--method", "geometric", "--camera", "v4l2:" + device_, "--calib", "/nonexistent", "-o", "/tmp/busy"});
  EXPECT_NE(busy.exit_code, 0);
  streaming->reset();

  // The command line: one line, exit 2 for what the user asked wrongly.
  test::TempDir dir;
  const auto bad = test::runFringe({"cameras", "--device", output});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("is not a video capture device"), std::string::npos) << bad.err;
}

TEST_F(Vivid, PermissionDeniedSaysWhatToCheck) {
  struct stat st {};
  ASSERT_EQ(::stat(device_.c_str(), &st), 0);
  ASSERT_EQ(::chmod(device_.c_str(), 0600), 0);
  // As "nobody": the node is root's alone now.
  const std::string cmd = "setpriv --reuid=65534 --regid=65534 --clear-groups " +
                          std::string(FRINGE_BINARY) + " cameras --device " + device_ +
                          " 2>&1; echo rc=$?";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), pipe)) out += buf;
  ::pclose(pipe);
  ::chmod(device_.c_str(), st.st_mode & 07777);
  EXPECT_NE(out.find("permission denied opening " + device_), std::string::npos) << out;
  EXPECT_NE(out.find("'video' group"), std::string::npos) << out;
  EXPECT_NE(out.find("rc=1"), std::string::npos) << out;
}

TEST_F(Vivid, TheFringeRunCommandStreamsThroughThePipelineZeroCopyForMono) {
  // The pipeline on vivid's colour bars: no depth to speak of, but every frame arrives, with
  // its sequence number, and the run stops on time with its summary. GREY goes straight into
  // the pipeline's frames (user-pointer buffers, no copy); YUYV needs its luma picked out.
  test::TempDir dir;
  ASSERT_TRUE(
      io::writeCalibration(dir.file("rig.yml"), decode::defaultVirtualRig(320, 180)).isOk());
  for (const std::string format : {"GREY", "YUYV"}) {
    const std::string out = dir.file("out-" + format);
    const auto r = test::runFringe({"run", "--method", "geometric", "--camera", "v4l2:" + device_, "--camera-format", format,
                                    "--camera-size", "320x180", "--camera-fps", "60", "--calib",
                                    dir.file("rig.yml"), "--seconds", "2", "--no-write", "--quiet",
                                    "--no-preview", "-o", out});
    EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
    std::ifstream in(out + "/summary.json");
    ASSERT_TRUE(in) << r.out;
    const auto summary = nlohmann::json::parse(in);
    ASSERT_TRUE(summary.contains("camera")) << summary.dump();
    const auto& camera = summary["camera"];
    std::printf("fringe run --camera vivid 320x180 %s 60 fps, 2 s: frames_in %llu, camera %s\n",
                format.c_str(),
                static_cast<unsigned long long>(summary["frames_in"].get<uint64_t>()),
                camera.dump().c_str());
    EXPECT_GE(summary["frames_in"].get<uint64_t>(), 80u) << summary.dump();
    // Every frame the driver handed over entered the pipeline; the driver's own gaps (vivid
    // skips numbers when the guest's CPU is busy) are in the camera's counters.
    EXPECT_EQ(camera["frames"].get<double>(), double(summary["frames_in"].get<uint64_t>()));
    if (format == "GREY") {
      EXPECT_EQ(camera["zero_copy_frames"].get<double>(), camera["frames"].get<double>())
          << "mono frames are never copied";
      EXPECT_EQ(camera["copy_ms_per_frame"].get<double>(), 0.0);
      EXPECT_NE(r.out.find("zero-copy (user pointer)"), std::string::npos) << r.out;
    } else {
      EXPECT_EQ(camera["zero_copy_frames"].get<double>(), 0.0);
    }
  }
  // The same from a camera config file, its controls included: vivid dropping half its
  // buffers shows as about as many numbers missing as frames arriving.
  const std::string config = dir.file("camera.json");
  std::ofstream(config) << "{\"camera\": \"v4l2:" << device_
                        << "\", \"format\": \"GREY\", \"size\": \"320x180\", \"fps\": 60, "
                           "\"controls\": {\"percentage_of_dropped_buffers\": 50}}";
  const auto r = test::runFringe({"run", "--method", "geometric", "--camera-config", config, "--calib", dir.file("rig.yml"),
                                  "--seconds", "2", "--no-write", "--quiet", "--no-preview", "-o",
                                  dir.file("out-config")});
  EXPECT_TRUE(setControlById(device_, "percentage_of_dropped_buffers", 0));
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  std::ifstream in(dir.file("out-config") + "/summary.json");
  ASSERT_TRUE(in) << r.out;
  const auto summary = nlohmann::json::parse(in);
  const auto& camera = summary["camera"];
  std::printf("fringe run --camera-config (vivid GREY, 50 %% dropped): camera %s\n",
              camera.dump().c_str());
  EXPECT_GT(camera["missing"].get<double>(), 0.6 * camera["frames"].get<double>()) << camera.dump();
}

// Writes frames into v4l2loopback's output side from a thread of its own, cycling through
// them at 30 fps (v4l2loopback numbers each write: sequence k carries frame k mod count).
class LoopbackProducer {
 public:
  LoopbackProducer(const std::string& device, uint32_t fourcc, int width, int height,
                   std::vector<std::vector<uint8_t>> frames)
      : frames_(std::move(frames)) {
    fd_ = ::open(device.c_str(), O_RDWR);
    if (fd_ < 0) {
      error_ = device + ": " + std::strerror(errno);
      return;
    }
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    fmt.fmt.pix.width = uint32_t(width);
    fmt.fmt.pix.height = uint32_t(height);
    fmt.fmt.pix.pixelformat = fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    fmt.fmt.pix.bytesperline = fourcc == V4L2_PIX_FMT_GREY ? uint32_t(width) : 0;
    fmt.fmt.pix.sizeimage = uint32_t(width * height);
    if (::ioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) {
      error_ = std::string("S_FMT on the output side: ") + std::strerror(errno);
      return;
    }
    thread_ = std::thread([this] {
      auto next = std::chrono::steady_clock::now();
      for (uint64_t k = 0; !stop_.load(); ++k) {
        const auto& f = frames_[k % frames_.size()];
        if (::write(fd_, f.data(), f.size()) != ssize_t(f.size())) break;
        written_.store(k + 1);
        next += std::chrono::microseconds(33333);
        std::this_thread::sleep_until(next);
      }
    });
    while (written_.load() < frames_.size())
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ~LoopbackProducer() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& error() const { return error_; }

 private:
  std::vector<std::vector<uint8_t>> frames_;
  int fd_ = -1;
  std::string error_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> written_{0};
  std::thread thread_;
};

std::string loopbackDevice(const std::string& label, const std::string& fallback) {
  for (const auto& d : listV4l2Cameras())
    if (d.card == label) return d.path;
  return fallback;
}

// The virtual rig's frames through a real V4L2 node: a producer thread writes the three
// geometric-method frames of a tilted plane into v4l2loopback's output side, cycling at 30 fps;
// `fringe run --camera` captures them through the kernel, decodes them live, and the depth it
// writes is compared with the rig's ground truth.
TEST(Loopback, TheFullPipelineDecodesKernelDeliveredFringeFramesToTheTruth) {
  const std::string device = loopbackDevice("fringe-loopback", "/dev/video40");
  test::TempDir dir;
  constexpr int kW = 320, kH = 240;
  ASSERT_TRUE(io::writeCalibration(dir.file("rig.yml"), decode::defaultVirtualRig(kW, kH)).isOk());
  const std::string sim = dir.file("sim");
  const auto simulated =
      test::runFringe({"simulate", "--calib", dir.file("rig.yml"), "--method", "geometric",
                       "--period", "120", "--scene", "plane at=0,0,1000 rot=5,-8,0", "-o", sim});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(sim))
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 3u);
  std::vector<io::LoadedImage> frames;
  for (const auto& f : files) {
    auto img = io::loadImage(f);
    ASSERT_TRUE(img) << img.status().message();
    ASSERT_EQ(img->width, kW);
    frames.push_back(std::move(img.value()));
  }

  std::vector<std::vector<uint8_t>> bytes;
  for (const auto& f : frames)
    bytes.emplace_back(f.luma8.data(), f.luma8.data() + std::size_t(kW) * kH);
  auto producer = std::make_unique<LoopbackProducer>(device, V4L2_PIX_FMT_GREY, kW, kH, bytes);
  ASSERT_TRUE(producer->error().empty()) << producer->error();
  const auto r =
      test::runFringe({"run", "--camera", "v4l2:" + device, "--calib", dir.file("rig.yml"),
                       "--method", "geometric", "--period", "120", "--z-min", "900", "--z-max", "1100", "--seconds", "4",
                       "--quiet", "--no-preview", "-o", dir.file("out")});
  producer.reset();
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  std::ifstream in(dir.file("out/summary.json"));
  const auto summary = nlohmann::json::parse(in);
  const uint64_t depth_frames = summary["depth_frames_out"].get<uint64_t>();
  EXPECT_GE(depth_frames, 10u) << summary.dump();

  // The same three frames decoded from their files, offline: the camera path must give the
  // very same depth, bit for bit (the kernel delivered the bytes unchanged, and every window
  // holds the same three patterns).
  const auto offline = test::runFringe(
      {"run", "--source", "images:" + sim, "--calib", dir.file("rig.yml"), "--method", "geometric", "--period", "120",
       "--z-min", "900", "--z-max", "1100", "--quiet", "--no-preview", "-o", dir.file("offline")});
  ASSERT_EQ(offline.exit_code, 0) << offline.err;
  std::vector<float> offline_z;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("offline"))) {
    if (e.path().extension() != ".exr") continue;
    auto depth = io::readExr(e.path().string());
    ASSERT_TRUE(depth) << depth.status().message();
    for (const auto& [name, plane] : depth->channels)
      if (name == "Z") offline_z = plane;
  }
  ASSERT_EQ(offline_z.size(), std::size_t(kW) * kH);
  uint64_t differing = 0;

  // Depth against the truth on every lit pixel of every depth frame written.
  auto truth = io::readExr(sim + "/truth.exr");
  ASSERT_TRUE(truth) << truth.status().message();
  const std::vector<float>* z_true = nullptr;
  const std::vector<float>* visible = nullptr;
  for (const auto& [name, plane] : truth->channels) {
    if (name == "Z") z_true = &plane;
    if (name == "visibility") visible = &plane;
  }
  ASSERT_TRUE(z_true && visible);
  std::vector<double> errors;
  uint64_t lit = 0, decoded = 0, checked_frames = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out"))) {
    if (e.path().extension() != ".exr") continue;
    auto depth = io::readExr(e.path().string());
    ASSERT_TRUE(depth) << depth.status().message();
    const std::vector<float>* z = nullptr;
    for (const auto& [name, plane] : depth->channels)
      if (name == "Z") z = &plane;
    ASSERT_NE(z, nullptr);
    ++checked_frames;
    ASSERT_EQ(z->size(), offline_z.size());
    for (std::size_t i = 0; i < z->size(); ++i) {
      const float a = (*z)[i], b = offline_z[i];
      differing += !((std::isnan(a) && std::isnan(b)) || a == b);
    }
    for (std::size_t i = 0; i < z->size(); ++i) {
      if ((*visible)[i] != 2.0f) continue;
      ++lit;
      if (!std::isfinite((*z)[i])) continue;
      ++decoded;
      errors.push_back(std::fabs(double((*z)[i]) - double((*z_true)[i])));
    }
  }
  ASSERT_GT(checked_frames, 0u);
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  const double p50 = errors[errors.size() / 2], p95 = errors[errors.size() * 95 / 100];
  std::printf(
      "v4l2loopback 320x240 GREY at 30 fps through fringe run: %llu frames captured, %s camera, "
      "%llu depth frames (%llu checked), %.1f %% of lit pixels decoded, |depth - truth| p50 %.3f "
      "mm p95 %.3f mm (the rendered frames' noise), %llu pixels differing from the offline "
      "decode\n",
      static_cast<unsigned long long>(summary["frames_in"].get<uint64_t>()),
      summary["camera"].dump().c_str(), static_cast<unsigned long long>(depth_frames),
      static_cast<unsigned long long>(checked_frames), 100.0 * double(decoded) / double(lit), p50,
      p95, static_cast<unsigned long long>(differing));
  EXPECT_EQ(differing, 0u) << "every depth frame from the camera equals the offline decode";
  EXPECT_GT(double(decoded) / double(lit), 0.95);
  EXPECT_LT(p50, 1.0);
  EXPECT_LT(p95, 3.0);
}

// The same plane as MJPEG, as a webcam sends it: JPEG-compressed frames through the kernel,
// decoded on the camera's decoder thread, then the pipeline; against the truth (JPEG's loss
// adds to the error, so the bounds are wider than the lossless GREY path's).
TEST(Loopback, MjpegFramesDecodeOffTheCaptureThreadToTheTruth) {
  const std::string device = loopbackDevice("fringe-loopback-mjpeg", "/dev/video41");
  test::TempDir dir;
  constexpr int kW = 320, kH = 240;
  ASSERT_TRUE(io::writeCalibration(dir.file("rig.yml"), decode::defaultVirtualRig(kW, kH)).isOk());
  const std::string sim = dir.file("sim");
  ASSERT_EQ(
      test::runFringe({"simulate", "--calib", dir.file("rig.yml"), "--method", "geometric",
                       "--period", "120", "--scene", "plane at=0,0,1000 rot=5,-8,0", "-o", sim})
          .exit_code,
      0);
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(sim))
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 3u);
  std::vector<std::vector<uint8_t>> jpegs;
  for (const auto& f : files) {
    const cv::Mat grey = cv::imread(f, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(grey.empty());
    std::vector<uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 98}));
    jpegs.push_back(std::move(jpeg));
  }
  auto producer = std::make_unique<LoopbackProducer>(device, V4L2_PIX_FMT_MJPEG, kW, kH, jpegs);
  ASSERT_TRUE(producer->error().empty()) << producer->error();
  const auto r =
      test::runFringe({"run", "--camera", "v4l2:" + device, "--camera-format", "MJPG", "--calib",
                       dir.file("rig.yml"), "--method", "geometric", "--period", "120", "--z-min", "900", "--z-max", "1100",
                       "--seconds", "4", "--quiet", "--no-preview", "-o", dir.file("out")});
  producer.reset();
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  std::ifstream in(dir.file("out/summary.json"));
  const auto summary = nlohmann::json::parse(in);
  EXPECT_GE(summary["depth_frames_out"].get<uint64_t>(), 10u) << summary.dump();
  EXPECT_EQ(summary["camera"]["corrupt"].get<double>(), 0.0) << summary.dump();
  auto truth = io::readExr(sim + "/truth.exr");
  ASSERT_TRUE(truth) << truth.status().message();
  const std::vector<float>* z_true = nullptr;
  const std::vector<float>* visible = nullptr;
  for (const auto& [name, plane] : truth->channels) {
    if (name == "Z") z_true = &plane;
    if (name == "visibility") visible = &plane;
  }
  ASSERT_TRUE(z_true && visible);
  std::vector<double> errors;
  uint64_t lit = 0, decoded = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("out"))) {
    if (e.path().extension() != ".exr") continue;
    auto depth = io::readExr(e.path().string());
    ASSERT_TRUE(depth) << depth.status().message();
    for (const auto& [name, z] : depth->channels) {
      if (name != "Z") continue;
      for (std::size_t i = 0; i < z.size(); ++i) {
        if ((*visible)[i] != 2.0f) continue;
        ++lit;
        if (!std::isfinite(z[i])) continue;
        ++decoded;
        errors.push_back(std::fabs(double(z[i]) - double((*z_true)[i])));
      }
    }
  }
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  const double p50 = errors[errors.size() / 2], p95 = errors[errors.size() * 95 / 100];
  std::printf(
      "v4l2loopback 320x240 MJPG (quality 98, %zu-%zu bytes a frame) at 30 fps through fringe run: "
      "frames_in %llu, %llu depth frames, %.1f %% of lit pixels decoded, |depth - truth| p50 %.3f "
      "mm p95 %.3f mm; camera %s\n",
      std::min({jpegs[0].size(), jpegs[1].size(), jpegs[2].size()}),
      std::max({jpegs[0].size(), jpegs[1].size(), jpegs[2].size()}),
      static_cast<unsigned long long>(summary["frames_in"].get<uint64_t>()),
      static_cast<unsigned long long>(summary["depth_frames_out"].get<uint64_t>()),
      100.0 * double(decoded) / double(lit), p50, p95, summary["camera"].dump().c_str());
  EXPECT_GT(double(decoded) / double(lit), 0.9);
  EXPECT_LT(p50, 2.0);
  EXPECT_LT(p95, 6.0);
}

// The device node of a vimc entity, by its name in sysfs ("RGB/YUV Capture").
std::string vimcNode(const std::string& entity) {
  for (const auto& d : listV4l2Cameras()) {
    if (d.driver != "vimc") continue;
    std::ifstream name("/sys/class/video4linux/" + d.path.substr(5) + "/name");
    std::string n;
    std::getline(name, n);
    if (n == entity) return d.path;
  }
  return "";
}

std::string vimcMediaDevice() {
  for (int i = 0; i < 16; ++i) {
    std::ifstream model("/sys/bus/media/devices/media" + std::to_string(i) + "/model");
    std::string m;
    std::getline(model, m);
    if (m == "VIMC MDEV") return "/dev/media" + std::to_string(i);
  }
  return "";
}

TEST(Vimc, ThroughV4l2OnceMediaCtlHasSetThePipeline) {
  const std::string node = vimcNode("RGB/YUV Capture"), media = vimcMediaDevice();
  ASSERT_FALSE(node.empty()) << "no vimc RGB/YUV Capture node: the guest script loads vimc";
  ASSERT_FALSE(media.empty());
  V4l2Options o;
  o.device = node;
  o.format = "RGB3";
  o.width = 640;
  o.height = 480;
  // Unconfigured, the sensor's RGB format does not match what the debayer takes: streaming
  // fails, and the error says what to do.
  auto unset = V4l2Camera::open(o);
  ASSERT_FALSE(unset);
  EXPECT_NE(unset.status().message().find("media pipeline is not set up"), std::string::npos)
      << unset.status().message();
  // Every enabled link of the graph is validated when streaming starts, the sensor's link to
  // the raw capture node too: that node takes the sensor's Bayer format (BA81) as well.
  {
    const std::string raw = vimcNode("Raw Capture 0");
    ASSERT_FALSE(raw.empty());
    const int fd = ::open(raw.c_str(), O_RDWR);
    ASSERT_GE(fd, 0);
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = 640;
    f.fmt.pix.height = 480;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_SBGGR8;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    EXPECT_EQ(::ioctl(fd, VIDIOC_S_FMT, &f), 0) << std::strerror(errno);
    ::close(fd);
  }
  // Each pad of the path sensor -> debayer -> scaler -> capture, one media-ctl call each.
  for (const char* pad :
       {"\"Sensor A\":0[fmt:SBGGR8_1X8/640x480]", "\"Debayer A\":0[fmt:SBGGR8_1X8/640x480]",
        "\"Debayer A\":1[fmt:RGB888_1X24/640x480]", "\"Scaler\":0[fmt:RGB888_1X24/640x480]",
        "\"Scaler\":1[fmt:RGB888_1X24/640x480]"}) {
    const std::string cmd = "media-ctl -d " + media + " -V '" + pad + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  auto cam = V4l2Camera::open(o);
  if (!cam) std::system(("media-ctl -d " + media + " -p").c_str());  // what the pipeline looks like
  ASSERT_TRUE(cam) << cam.status().message();
  Frame frame = makeFrame(640, 480, 8);
  std::vector<uint64_t> sequence;
  for (int i = 0; i < 10; ++i) {
    auto got = (*cam)->read(frame);
    ASSERT_TRUE(got) << got.status().message();
    sequence.push_back(frame.info.sequence);
  }
  for (std::size_t i = 1; i < sequence.size(); ++i) EXPECT_GT(sequence[i], sequence[i - 1]);
  const double mean = meanLuma(frame);
  EXPECT_GT(mean, 20.0);
  EXPECT_LT(mean, 235.0);
  std::printf(
      "vimc through V4L2 (media-ctl set): %s, 10 frames, sequence %llu..%llu, %llu missing, mean "
      "luma %.1f\n",
      (*cam)->describe().c_str(), static_cast<unsigned long long>(sequence.front()),
      static_cast<unsigned long long>(sequence.back()),
      static_cast<unsigned long long>((*cam)->stats().missing), mean);
}

TEST(Libcamera, ListsAndCapturesVimcThroughItsPipelineHandler) {
  auto cameras = listLibcameraCameras();
  ASSERT_TRUE(cameras) << cameras.status().message();
  ASSERT_FALSE(cameras->empty()) << "libcamera found no camera (udev database?)";
  const LibcameraInfo& info = cameras->front();
  EXPECT_NE(info.id.find("vimc"), std::string::npos) << info.id;
  bool usable = false;
  std::string formats;
  for (const auto& f : info.formats) {
    usable = usable || f.usable;
    formats += f.format + " ";
  }
  EXPECT_TRUE(usable) << formats;
  std::string controls;
  for (const auto& c : info.controls) controls += c + " ";
  std::printf("libcamera camera 1: '%s', formats %s, controls %s\n", info.id.c_str(),
              formats.c_str(), controls.c_str());

  // 640x480 is not a size vimc's scaler gives: libcamera adjusts, and Fringe says so.
  LibcameraOptions o;
  o.camera = "1";
  o.width = 640;
  o.height = 480;
  int width = 640, height = 480;
  {
    auto cam = LibcameraCamera::open(o);
    if (!cam) {
      const std::string m = cam.status().message();
      const auto at = m.find("nearest: ");
      ASSERT_NE(at, std::string::npos) << m;
      ASSERT_EQ(std::sscanf(m.c_str() + at + 9, "%dx%d", &width, &height), 2) << m;
      std::printf("libcamera adjusted 640x480: %s\n", m.c_str());
    }
  }
  o.width = width;
  o.height = height;
  auto cam = LibcameraCamera::open(o);
  ASSERT_TRUE(cam) << cam.status().message();
  Frame frame = makeFrame(width, height, 8);
  std::vector<uint64_t> sequence;
  std::vector<MonotonicTime> stamps;
  for (int i = 0; i < 15; ++i) {
    auto got = (*cam)->read(frame);
    ASSERT_TRUE(got) << got.status().message();
    sequence.push_back(frame.info.sequence);
    stamps.push_back(frame.info.timestamp);
  }
  for (std::size_t i = 1; i < sequence.size(); ++i) {
    EXPECT_GT(sequence[i], sequence[i - 1]);
    EXPECT_GT(stamps[i], stamps[i - 1]);
  }
  const LibcameraStats& st = (*cam)->stats();
  const double mean = meanLuma(frame);
  EXPECT_GT(mean, 20.0);
  EXPECT_LT(mean, 235.0);
  const double span = std::chrono::duration<double>(stamps.back() - stamps.front()).count();
  std::printf(
      "libcamera vimc %s: 15 frames at %.1f fps (timestamps), %llu missing, %llu with "
      "SensorTimestamp, "
      "mean luma %.1f, luma %.3f ms/frame\n",
      (*cam)->describe().c_str(), double(sequence.back() - sequence.front()) / span,
      static_cast<unsigned long long>(st.missing),
      static_cast<unsigned long long>(st.sensor_timestamps), mean,
      1000.0 * st.convert_seconds / double(st.frames));

  // Busy: another program cannot have the camera while this one streams.
  const auto busy = test::runFringe(
      {"run", "--method", "geometric", "--camera", "libcamera:1", "--calib", "/nonexistent", "-o", "/tmp/b"});
  EXPECT_NE(busy.exit_code, 0);
  cam->reset();

  // Bad requests name what is there.
  LibcameraOptions missing;
  missing.camera = "7";
  auto none = LibcameraCamera::open(missing);
  ASSERT_FALSE(none);
  EXPECT_NE(none.status().message().find("libcamera has no camera '7'; it has 1: "),
            std::string::npos)
      << none.status().message();
  LibcameraOptions bayer;
  bayer.camera = "1";
  bayer.format = "NV61";
  auto nv = LibcameraCamera::open(bayer);
  ASSERT_FALSE(nv);
  EXPECT_NE(nv.status().message().find("does not offer NV61; it offers"), std::string::npos)
      << nv.status().message();
  if (controls.find("ExposureTime ") == std::string::npos) {
    LibcameraOptions exposure;
    exposure.camera = "1";
    exposure.width = width;
    exposure.height = height;
    exposure.exposure_us = 5000;
    auto e = LibcameraCamera::open(exposure);
    ASSERT_FALSE(e);
    EXPECT_NE(e.status().message().find("has no ExposureTime control; it has"), std::string::npos)
        << e.status().message();
  }

  // fringe run through libcamera: frames flow through the pipeline and are counted.
  test::TempDir dir;
  ASSERT_TRUE(
      io::writeCalibration(dir.file("rig.yml"), decode::defaultVirtualRig(width, height)).isOk());
  const auto r = test::runFringe({"run", "--method", "geometric", "--camera", "libcamera:1", "--camera-size",
                                  std::to_string(width) + "x" + std::to_string(height), "--calib",
                                  dir.file("rig.yml"), "--seconds", "3", "--no-write", "--quiet",
                                  "--no-preview", "-o", dir.file("out")});
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  std::ifstream in(dir.file("out/summary.json"));
  ASSERT_TRUE(in) << r.err;
  const auto summary = nlohmann::json::parse(in);
  EXPECT_GE(summary["frames_in"].get<uint64_t>(), 5u) << summary.dump();
  std::printf("fringe run --camera libcamera:1, 3 s: frames_in %llu, camera %s\n",
              static_cast<unsigned long long>(summary["frames_in"].get<uint64_t>()),
              summary["camera"].dump().c_str());
}

TEST(VividUnplug, ADisconnectEndsTheStreamWithOneClearError) {
  const std::string device = vividCapture();
  ASSERT_FALSE(device.empty());
  V4l2Options o = vividGrey(device, 320, 180, 60);
  auto cam = V4l2Camera::open(o);
  ASSERT_TRUE(cam) << cam.status().message();
  Frame frame = makeFrame(320, 180, 8);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE((*cam)->read(frame));
  ASSERT_TRUE(setControlById(device, "disconnect", 1)) << "vivid's disconnect button";
  const auto pressed = std::chrono::steady_clock::now();
  Status error;
  for (int i = 0; i < 200; ++i) {
    auto got = (*cam)->read(frame);
    if (!got) {
      error = got.status();
      break;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - pressed).count();
  ASSERT_FALSE(error.isOk()) << "reads went on after the unplug";
  EXPECT_EQ(error.code(), ErrorCode::kIo);
  EXPECT_TRUE(error.message().find("disconnected") != std::string::npos ||
              error.message().find("unplugged") != std::string::npos)
      << error.message();
  EXPECT_LT(seconds, 2.0);
  std::printf("vivid unplugged: \"%s\" %.3f s after the disconnect\n", error.message().c_str(),
              seconds);
}

TEST(VividUnplug, ReconnectsWhenTheCameraComesBack) {
  const std::string device = vividCapture();
  ASSERT_FALSE(device.empty());
  test::TempDir dir;
  ASSERT_TRUE(
      io::writeCalibration(dir.file("rig.yml"), decode::defaultVirtualRig(320, 180)).isOk());
  std::remove("/tmp/fringe-replug");
  std::remove("/tmp/fringe-replugged");
  // fringe run in the background, told to wait for the camera up to 20 s after an unplug.
  const std::string out = dir.file("out");
  const std::string cmd = std::string(FRINGE_BINARY) + " run --camera v4l2:" + device +
                          " --camera-format GREY --camera-size 320x180 --camera-fps 60"
                          " --camera-reconnect 20 --calib " +
                          dir.file("rig.yml") + " --seconds 9 --no-write --quiet --no-preview -o " +
                          out + " > " + dir.file("run.log") + " 2>&1; echo $? > " +
                          dir.file("run.rc");
  std::thread runner([&] { (void)std::system(cmd.c_str()); });
  // Unplug once the run is streaming (its start-up takes seconds under emulation).
  for (int i = 0; i < 300; ++i) {
    std::ifstream started(dir.file("run.log"));
    const std::string text((std::istreambuf_iterator<char>(started)),
                           std::istreambuf_iterator<char>());
    if (text.find("run: v4l2") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const bool pressed = setControlById(device, "disconnect", 1);
  std::ofstream(std::string("/tmp/fringe-replug")) << "now\n";  // the guest script reloads vivid
  runner.join();
  EXPECT_TRUE(pressed);
  std::ifstream rc_file(dir.file("run.rc"));
  int rc = -1;
  rc_file >> rc;
  std::ifstream log_file(dir.file("run.log"));
  const std::string log((std::istreambuf_iterator<char>(log_file)),
                        std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("disconnected; waiting up to 20 s"), std::string::npos) << log;
  EXPECT_NE(log.find("is back after"), std::string::npos) << log;
  std::ifstream in(out + "/summary.json");
  ASSERT_TRUE(in) << log;
  const auto summary = nlohmann::json::parse(in);
  const auto& camera = summary["camera"];
  EXPECT_EQ(camera["disconnects"].get<double>(), 1.0) << camera.dump();
  EXPECT_EQ(camera["reconnects"].get<double>(), 1.0) << camera.dump();
  EXPECT_GE(camera["gaps"].get<double>(), 1.0) << "the outage is a gap in the sequence";
  EXPECT_EQ(summary["stop_reason"], "time limit") << summary.dump();
  EXPECT_EQ(camera["frames"].get<double>(), double(summary["frames_in"].get<uint64_t>()));
  const auto back = log.find("is back after");
  const std::string outage =
      back == std::string::npos ? "" : log.substr(back, log.find('\n', back) - back);
  std::printf(
      "vivid unplugged 1.5 s into streaming and reloaded: camera %s; run stopped by %s; camera "
      "%s\n",
      outage.c_str(), summary["stop_reason"].get<std::string>().c_str(), camera.dump().c_str());
}

}  // namespace
}  // namespace fringe::capture
