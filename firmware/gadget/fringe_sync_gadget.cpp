// fringe-sync-gadget: a Linux board with USB device mode (a Raspberry Pi Zero, ...) as a sync
// controller. It speaks the protocol of firmware/include/fringe/sync_protocol.h through USB
// FunctionFS, so Fringe's host link cannot tell it from the ATmega32U4 firmware: projector
// frame edges from a GPIO line (or simulated), a camera trigger pulse on another GPIO line a
// configured delay later, the camera's strobe from a third, and ping replies for clock sync.
//
// It sets up its own configfs gadget (VID:PID and strings from the protocol header), mounts
// FunctionFS, writes the descriptors, binds the USB device controller, and undoes all of it
// on exit (SIGINT/SIGTERM).
//
// Timing: edge timestamps come from the kernel's GPIO line events (CLOCK_MONOTONIC, taken in
// the interrupt handler); the trigger pulse is timed in software (clock_nanosleep to an
// absolute time), so its jitter is the scheduler's — tens of microseconds on a quiet board,
// more under load. Where the trigger must be exact, use the ATmega32U4 controller.
//
// Threads: ep0 events; commands (reads the OUT endpoint, answers through the writer); edges
// (the GPIO or simulated source, schedules trigger pulses); writer (the only one writing the
// IN endpoint, from a bounded queue: when the host stops reading, events beyond the queue are
// dropped and counted, and reported in an EVENT_LOST message as the firmware does).
#include <fcntl.h>
#include <gpiod.h>
#include <linux/usb/ch9.h>
#include <linux/usb/functionfs.h>
#include <pthread.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fringe/sync_protocol.h"

namespace {

namespace fs = std::filesystem;

constexpr uint32_t kBuild = 1;

struct Options {
  std::string name = "fringe-sync";
  std::string udc = "auto";
  std::string serial = "FSGADGET001";
  std::string ffs_dir;  // default /dev/ffs-<name>
  double simulate_hz = 0;
  std::string gpio_chip;
  int vsync_line = -1, trigger_line = -1, strobe_line = -1;
  double clock_offset_us = 0, clock_drift_ppm = 0;
  std::size_t queue = 256;
  int protocol_version = FRINGE_SYNC_PROTOCOL_VERSION;  // another: answer as such a controller
  int corrupt_every = 0;  // tests: spoil the magic byte of every Nth event sent (0: never)
};

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "fringe-sync-gadget: %s\n", message.c_str());
  std::exit(1);
}

void usage() {
  std::puts(
      "usage: fringe-sync-gadget [options]\n"
      "  --simulate-vsync HZ    projector frame edges from a timer (no wiring; for tests)\n"
      "  --gpio-chip PATH       e.g. /dev/gpiochip0, with:\n"
      "  --vsync-line N         input: the projector's VSYNC or a photodiode comparator\n"
      "  --trigger-line N       output: the camera's trigger input\n"
      "  --strobe-line N        input: the camera's strobe output (optional)\n"
      "  --udc NAME|auto        the USB device controller (/sys/class/udc); default auto\n"
      "  --name NAME            configfs gadget name (default fringe-sync)\n"
      "  --serial TEXT          USB serial number (default FSGADGET001)\n"
      "  --ffs-dir DIR          where FunctionFS is mounted (default /dev/ffs-NAME)\n"
      "  --clock-offset-us US, --clock-drift-ppm PPM   shift/skew the reported clock (tests)\n"
      "  --protocol-version N   answer as a controller of protocol version N (tests)\n"
      "  --corrupt-every N      spoil every Nth event message (tests of the host's checks)\n"
      "Needs root, configfs and the libcomposite and usb_f_fs modules.");
}

// ---- Clock ------------------------------------------------------------------------------

int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// The "device clock" this controller reports: microseconds since it started, optionally
// offset and skewed (so tests can give the host a foreign clock to estimate).
class DeviceClock {
 public:
  DeviceClock(double offset_us, double drift_ppm)
      : start_ns_(monotonicNs()), offset_us_(offset_us), rate_(1.0 + drift_ppm * 1e-6) {}
  uint64_t fromMonotonic(int64_t ns) const {
    const double us = double(ns - start_ns_) * 1e-3 * rate_ + offset_us_;
    return us <= 0 ? 0 : uint64_t(us);
  }
  uint64_t now() const { return fromMonotonic(monotonicNs()); }

 private:
  int64_t start_ns_;
  double offset_us_, rate_;
};

// ---- Files --------------------------------------------------------------------------------

void writeFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.flush();
  if (!out) fail("cannot write " + path.string() + ": " + std::strerror(errno));
}

std::string hex4(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04x", v);
  return b;
}

void put16(std::vector<uint8_t>& b, unsigned v) {
  b.push_back(uint8_t(v & 0xFF));
  b.push_back(uint8_t((v >> 8) & 0xFF));
}
void put32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(uint8_t((v >> (8 * i)) & 0xFF));
}

// FunctionFS descriptors (v2): one vendor interface with bulk IN then bulk OUT (ep1, ep2),
// at full speed (64-byte packets) and high speed (512).
std::vector<uint8_t> descriptors() {
  std::vector<uint8_t> b;
  put32(b, FUNCTIONFS_DESCRIPTORS_MAGIC_V2);
  put32(b, 0);  // length, filled in below
  put32(b, FUNCTIONFS_HAS_FS_DESC | FUNCTIONFS_HAS_HS_DESC);
  put32(b, 3);
  put32(b, 3);
  for (unsigned packet : {64u, 512u}) {
    const uint8_t interface[] = {9, USB_DT_INTERFACE, 0, 0, 2, 0xFF, 0, 0, 1};
    b.insert(b.end(), std::begin(interface), std::end(interface));
    for (uint8_t address : {uint8_t(1 | USB_DIR_IN), uint8_t(2)}) {
      b.insert(b.end(), {7, USB_DT_ENDPOINT, address, USB_ENDPOINT_XFER_BULK});
      put16(b, packet);
      b.push_back(0);
    }
  }
  const uint32_t length = uint32_t(b.size());
  for (int i = 0; i < 4; ++i) b[4 + std::size_t(i)] = uint8_t((length >> (8 * i)) & 0xFF);
  return b;
}

std::vector<uint8_t> strings() {
  std::vector<uint8_t> b;
  put32(b, FUNCTIONFS_STRINGS_MAGIC);
  put32(b, 0);
  put32(b, 1);
  put32(b, 1);
  put16(b, 0x0409);
  const char text[] = "Fringe sync";
  b.insert(b.end(), text, text + sizeof text);
  const uint32_t length = uint32_t(b.size());
  for (int i = 0; i < 4; ++i) b[4 + std::size_t(i)] = uint8_t((length >> (8 * i)) & 0xFF);
  return b;
}

// ---- The gadget in configfs ---------------------------------------------------------------

class Gadget {
 public:
  explicit Gadget(const Options& o) : o_(o) {
    ffs_dir_ = o.ffs_dir.empty() ? fs::path("/dev/ffs-" + o.name) : fs::path(o.ffs_dir);
    const fs::path root = "/sys/kernel/config/usb_gadget";
    if (!fs::exists("/sys/kernel/config")) {
      fail("configfs is not available (/sys/kernel/config): this kernel has no configfs");
    }
    if (!fs::exists(root)) {
      fail("no USB gadget support in configfs (" + root.string() +
           "): mount configfs (mount -t configfs none /sys/kernel/config) and load "
           "libcomposite (modprobe libcomposite)");
    }
    dir_ = root / o.name;
    if (fs::exists(dir_))
      fail("a gadget named " + o.name + " already exists (" + dir_.string() + ")");
    std::error_code ec;
    fs::create_directory(dir_, ec);
    if (ec) fail("cannot create " + dir_.string() + ": " + ec.message() + " (run as root)");
    created_ = true;
    writeFile(dir_ / "idVendor", hex4(FRINGE_SYNC_USB_VID));
    writeFile(dir_ / "idProduct", hex4(FRINGE_SYNC_USB_PID));
    writeFile(dir_ / "bcdDevice", hex4(FRINGE_SYNC_PROTOCOL_VERSION << 8 | 2));
    writeFile(dir_ / "bcdUSB", "0x0200");
    fs::create_directories(dir_ / "strings/0x409");
    writeFile(dir_ / "strings/0x409/manufacturer", "Fringe");
    writeFile(dir_ / "strings/0x409/product", "Fringe sync gadget");
    writeFile(dir_ / "strings/0x409/serialnumber", o.serial);
    fs::create_directories(dir_ / "configs/c.1/strings/0x409");
    writeFile(dir_ / "configs/c.1/strings/0x409/configuration", "sync");
    writeFile(dir_ / "configs/c.1/MaxPower", "100");
    function_ = dir_ / ("functions/ffs." + o.name);
    fs::create_directory(function_, ec);
    if (ec) {
      fail("cannot create the FunctionFS function (" + ec.message() +
           "): load usb_f_fs (modprobe usb_f_fs)");
    }
    fs::create_directory_symlink(function_, dir_ / ("configs/c.1/ffs." + o.name), ec);
    if (ec) fail("cannot link the function into the configuration: " + ec.message());
    fs::create_directories(ffs_dir_, ec);
    if (mount(o.name.c_str(), ffs_dir_.c_str(), "functionfs", 0, nullptr) != 0) {
      fail("cannot mount FunctionFS at " + ffs_dir_.string() + ": " + std::strerror(errno));
    }
    mounted_ = true;
    ep0_ = open((ffs_dir_ / "ep0").c_str(), O_RDWR);
    if (ep0_ < 0) fail("cannot open " + (ffs_dir_ / "ep0").string() + ": " + std::strerror(errno));
    const auto d = descriptors();
    if (write(ep0_, d.data(), d.size()) != ssize_t(d.size())) {
      fail(std::string("FunctionFS refused the descriptors: ") + std::strerror(errno));
    }
    const auto s = strings();
    if (write(ep0_, s.data(), s.size()) != ssize_t(s.size())) {
      fail(std::string("FunctionFS refused the strings: ") + std::strerror(errno));
    }
    in_ = open((ffs_dir_ / "ep1").c_str(), O_RDWR);
    out_ = open((ffs_dir_ / "ep2").c_str(), O_RDWR);
    if (in_ < 0 || out_ < 0) fail("cannot open the endpoints in " + ffs_dir_.string());
  }

  void bind() {
    udc_ = o_.udc;
    if (udc_ == "auto") {
      udc_.clear();
      std::error_code ec;
      for (const auto& e : fs::directory_iterator("/sys/class/udc", ec)) {
        udc_ = e.path().filename().string();
        break;
      }
      if (udc_.empty()) {
        fail(
            "no USB device controller (/sys/class/udc is empty): this board cannot act as a "
            "USB device (a Raspberry Pi Zero needs dtoverlay=dwc2 and the dwc2 module)");
      }
    }
    writeFile(dir_ / "UDC", udc_);
    bound_ = true;
  }

  ~Gadget() {
    if (bound_) {
      std::ofstream(dir_ / "UDC") << "\n";
    }
    for (int fd : {in_, out_, ep0_}) {
      if (fd >= 0) close(fd);
    }
    if (mounted_) umount(ffs_dir_.c_str());
    if (created_) {
      std::error_code ec;
      fs::remove(dir_ / ("configs/c.1/ffs." + o_.name), ec);
      fs::remove(dir_ / "configs/c.1/strings/0x409", ec);
      fs::remove(dir_ / "configs/c.1", ec);
      fs::remove(function_, ec);
      fs::remove(dir_ / "strings/0x409", ec);
      fs::remove(dir_, ec);
    }
  }

  int ep0() const { return ep0_; }
  int in() const { return in_; }
  int out() const { return out_; }
  const std::string& udc() const { return udc_; }

 private:
  Options o_;
  fs::path dir_, function_, ffs_dir_;
  std::string udc_;
  bool created_ = false, mounted_ = false, bound_ = false;
  int ep0_ = -1, in_ = -1, out_ = -1;
};

// ---- The controller ---------------------------------------------------------------------

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}
void onWake(int) {}

class Controller {
 public:
  Controller(const Options& o, Gadget& gadget)
      : o_(o), gadget_(gadget), clock_(o.clock_offset_us, o.clock_drift_ppm) {
    if (!o.gpio_chip.empty()) {
      chip_ = gpiod_chip_open(o.gpio_chip.c_str());
      if (chip_ == nullptr) fail("cannot open " + o.gpio_chip + ": " + std::strerror(errno));
      vsync_ = requestLine(o.vsync_line, "vsync", /*output=*/false);
      if (o.trigger_line >= 0) trigger_ = requestLine(o.trigger_line, "trigger", true);
      if (o.strobe_line >= 0) strobe_ = requestLine(o.strobe_line, "strobe", false);
    }
  }
  ~Controller() {
    if (chip_ != nullptr) gpiod_chip_close(chip_);  // releases the lines
  }

  void run() {
    auto start = [this](void (Controller::*loop)()) {
      alive_.fetch_add(1);
      threads_.emplace_back([this, loop] {
        (this->*loop)();
        alive_.fetch_sub(1);
      });
    };
    start(&Controller::ep0Loop);
    start(&Controller::commandLoop);
    start(&Controller::writerLoop);
    start(&Controller::edgeLoop);
    start(&Controller::triggerLoop);
    if (strobe_ != nullptr) start(&Controller::strobeLoop);
  }

  void stop() {
    g_stop.store(true);
    queue_cv_.notify_all();
    pulse_cv_.notify_all();
    // Blocking endpoint reads and writes return EINTR on a signal without SA_RESTART; keep
    // signalling until every loop has seen the stop flag (one may be between checks).
    for (int round = 0; round < 250 && alive_.load() > 0; ++round) {
      for (auto& t : threads_) pthread_kill(t.native_handle(), SIGUSR1);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& t : threads_) t.join();
  }

 private:
  gpiod_line* requestLine(int offset, const char* what, bool output) {
    if (offset < 0) fail(std::string("--gpio-chip needs --") + what + "-line");
    gpiod_line* line = gpiod_chip_get_line(chip_, unsigned(offset));
    if (line == nullptr) {
      fail(std::string("line ") + std::to_string(offset) + " (" + what + ") is not on " +
           o_.gpio_chip);
    }
    // Inputs take both edges; which count is decided per configuration (flags) in edgeLoop.
    int r = output ? gpiod_line_request_output(line, "fringe-sync", 0)
                   : gpiod_line_request_both_edges_events(line, "fringe-sync");
    if (r != 0) {
      fail(std::string("cannot request line ") + std::to_string(offset) + " (" + what +
           "): " + std::strerror(errno) + " (is it used by another program?)");
    }
    return line;
  }

  void push(uint8_t kind, uint32_t sequence, uint64_t time_us, uint32_t arg, uint8_t token = 0) {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (queue_.size() >= o_.queue && kind < FRINGE_SYNC_REPLY_HELLO) {
      ++lost_;
      return;
    }
    fringe_sync_message m{FRINGE_SYNC_PROTOCOL_VERSION, kind, token, sequence, time_us, arg};
    if (kind >= FRINGE_SYNC_REPLY_HELLO) {
      queue_.push_front(m);  // replies go first: the host is waiting for them
    } else {
      queue_.push_back(m);
    }
    queue_cv_.notify_one();
  }

  void ep0Loop() {
    usb_functionfs_event events[4];
    while (!g_stop.load()) {
      const ssize_t n = read(gadget_.ep0(), events, sizeof events);
      if (n < 0) {
        if (errno == EINTR) continue;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      for (ssize_t i = 0; i < n / ssize_t(sizeof events[0]); ++i) {
        switch (events[i].type) {
          case FUNCTIONFS_ENABLE:
            enabled_.store(true);
            std::fprintf(stderr, "fringe-sync-gadget: host connected\n");
            break;
          case FUNCTIONFS_DISABLE:
          case FUNCTIONFS_UNBIND:
            if (enabled_.exchange(false)) std::fprintf(stderr, "fringe-sync-gadget: host gone\n");
            break;
          case FUNCTIONFS_SETUP:
            // No class or vendor control requests: stall them (a zero-length transfer in the
            // wrong direction is FunctionFS's way to stall).
            if (events[i].u.setup.bRequestType & USB_DIR_IN) {
              [[maybe_unused]] ssize_t r = write(gadget_.ep0(), nullptr, 0);
            } else {
              [[maybe_unused]] ssize_t r = read(gadget_.ep0(), nullptr, 0);
            }
            break;
          default:
            break;
        }
      }
    }
  }

  void commandLoop() {
    uint8_t buffer[512];
    while (!g_stop.load()) {
      const ssize_t n = read(gadget_.out(), buffer, sizeof buffer);
      if (n < 0) {
        if (errno != EINTR) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      handle(buffer, std::size_t(n));
    }
  }

  void handle(const uint8_t* bytes, std::size_t size) {
    fringe_sync_message m{};
    const int result = fringe_sync_decode(bytes, size, &m);
    const uint32_t ok = FRINGE_SYNC_STATUS_OK;
    if (o_.protocol_version != FRINGE_SYNC_PROTOCOL_VERSION) {
      push(FRINGE_SYNC_REPLY_ACK, uint32_t(o_.protocol_version), clock_.now(),
           FRINGE_SYNC_STATUS_VERSION, m.token);
      return;
    }
    if (result == FRINGE_SYNC_ERROR_VERSION) {
      push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(),
           FRINGE_SYNC_STATUS_VERSION, m.token);
      return;
    }
    if (result == FRINGE_SYNC_ERROR_FIELD && m.kind == FRINGE_SYNC_CMD_CONFIGURE) {
      push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(),
           FRINGE_SYNC_STATUS_BAD_ARGUMENT, m.token);
      return;
    }
    if (result != FRINGE_SYNC_OK || m.kind < FRINGE_SYNC_CMD_HELLO) {
      push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(),
           FRINGE_SYNC_STATUS_UNKNOWN_COMMAND, result == FRINGE_SYNC_OK ? m.token : 0);
      return;
    }
    switch (m.kind) {
      case FRINGE_SYNC_CMD_HELLO: {
        uint32_t caps = 0;
        if (trigger_ != nullptr) caps |= FRINGE_SYNC_CAP_TRIGGER;
        if (strobe_ != nullptr) caps |= FRINGE_SYNC_CAP_STROBE;
        push(FRINGE_SYNC_REPLY_HELLO, kBuild, clock_.now(), caps, m.token);
        break;
      }
      case FRINGE_SYNC_CMD_PING:
        push(FRINGE_SYNC_REPLY_PONG, 0, clock_.now(), 0, m.token);
        break;
      case FRINGE_SYNC_CMD_CONFIGURE: {
        std::lock_guard<std::mutex> lock(config_mutex_);
        delay_us_ = m.sequence;
        width_us_ = m.arg & 0xFFFFu;
        divider_ = (m.arg >> 16) & 0xFFu;
        flags_ = (m.arg >> 24) & 0xFFu;
        push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(), ok, m.token);
        break;
      }
      case FRINGE_SYNC_CMD_START: {
        std::lock_guard<std::mutex> lock(config_mutex_);
        vsync_sequence_ = trigger_sequence_ = strobe_sequence_ = 0;
        divider_count_ = divider_ - 1;
        running_.store(true);
        push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(), ok, m.token);
        break;
      }
      case FRINGE_SYNC_CMD_STOP:
        running_.store(false);
        push(FRINGE_SYNC_REPLY_ACK, FRINGE_SYNC_PROTOCOL_VERSION, clock_.now(), ok, m.token);
        break;
      default:
        break;
    }
  }

  void writerLoop() {
    uint8_t bytes[FRINGE_SYNC_MESSAGE_SIZE];
    while (!g_stop.load()) {
      fringe_sync_message m{};
      {
        std::unique_lock<std::mutex> lock(queue_mutex_);
        queue_cv_.wait_for(lock, std::chrono::milliseconds(100),
                           [&] { return g_stop.load() || !queue_.empty() || lost_ > 0; });
        if (g_stop.load()) return;
        if (!queue_.empty() && queue_.front().kind >= FRINGE_SYNC_REPLY_HELLO) {
          m = queue_.front();
          queue_.pop_front();
        } else if (lost_ > 0) {
          m = {FRINGE_SYNC_PROTOCOL_VERSION, FRINGE_SYNC_EVENT_LOST, 0, 0, clock_.now(), lost_};
          lost_ = 0;
        } else if (!queue_.empty()) {
          m = queue_.front();
          queue_.pop_front();
        } else {
          continue;
        }
      }
      fringe_sync_encode(&m, bytes);
      if (o_.corrupt_every > 0 && m.kind <= FRINGE_SYNC_EVENT_LOST &&
          ++events_sent_ % uint64_t(o_.corrupt_every) == 0) {
        bytes[0] = uint8_t(bytes[0] ^ 0xFF);
      }
      // A write blocks until the host reads it; if the host goes away the message is lost
      // (and so are the events behind it while nobody is connected).
      while (!g_stop.load()) {
        const ssize_t n = write(gadget_.in(), bytes, sizeof bytes);
        if (n == ssize_t(sizeof bytes)) break;
        if (n < 0 && errno == EINTR) continue;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        if (!enabled_.load()) break;
      }
    }
  }

  // One projector frame edge at monotonic time `edge_ns`.
  void onEdge(int64_t edge_ns) {
    if (!running_.load()) return;
    uint32_t sequence, delay_us, width_us;
    bool fire = false;
    bool active_low;
    {
      std::lock_guard<std::mutex> lock(config_mutex_);
      sequence = vsync_sequence_++;
      if (++divider_count_ >= divider_) {
        divider_count_ = 0;
        fire = true;
      }
      delay_us = delay_us_;
      width_us = width_us_;
      active_low = (flags_ & FRINGE_SYNC_FLAG_TRIGGER_ACTIVE_LOW) != 0;
    }
    push(FRINGE_SYNC_EVENT_VSYNC, sequence, clock_.fromMonotonic(edge_ns), 0);
    if (!fire) return;
    // The pulse is the trigger thread's: the edge loop never waits on it, so a long delay
    // (up to the next frame and beyond) or a late wake-up does not cost the next edge.
    {
      std::lock_guard<std::mutex> lock(pulse_mutex_);
      if (pulses_.size() >= kMaxPendingPulses) pulses_.pop_front();  // drop-oldest: see below
      pulses_.push_back({edge_ns + int64_t(delay_us) * 1000, width_us, active_low, sequence});
    }
    pulse_cv_.notify_one();
  }

  // The trigger pulses, in edge order: each starts `delay` after its edge and lasts `width`.
  void triggerLoop() {
    while (!g_stop.load()) {
      Pulse pulse;
      {
        std::unique_lock<std::mutex> lock(pulse_mutex_);
        pulse_cv_.wait_for(lock, std::chrono::milliseconds(100),
                           [this] { return !pulses_.empty() || g_stop.load(); });
        if (pulses_.empty()) continue;
        pulse = pulses_.front();
        pulses_.pop_front();
      }
      sleepUntil(pulse.start_ns);
      if (g_stop.load()) break;
      if (!running_.load()) continue;  // the host stopped the stream since the edge
      if (trigger_ != nullptr) gpiod_line_set_value(trigger_, pulse.active_low ? 0 : 1);
      const int64_t actual = monotonicNs();
      uint32_t trigger_sequence;
      {
        std::lock_guard<std::mutex> lock(config_mutex_);
        trigger_sequence = trigger_sequence_++;
      }
      push(FRINGE_SYNC_EVENT_TRIGGER, trigger_sequence, clock_.fromMonotonic(actual),
           pulse.edge_sequence);
      sleepUntil(actual + int64_t(pulse.width_us) * 1000);
      if (trigger_ != nullptr) gpiod_line_set_value(trigger_, pulse.active_low ? 1 : 0);
    }
  }

  static void sleepUntil(int64_t ns) {
    timespec ts{time_t(ns / 1000000000), long(ns % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR &&
           !g_stop.load()) {
    }
  }

  void edgeLoop() {
    if (o_.simulate_hz > 0) {
      const int64_t period = int64_t(1e9 / o_.simulate_hz);
      int64_t next = monotonicNs() + period;
      while (!g_stop.load()) {
        sleepUntil(next);
        if (g_stop.load()) break;
        onEdge(next);  // the ideal edge time, as a hardware edge would have
        next += period;
        const int64_t now = monotonicNs();
        if (next < now) next += ((now - next) / period + 1) * period;  // fell behind: skip
      }
      return;
    }
    while (!g_stop.load()) {
      timespec timeout{0, 100000000};
      const int r = gpiod_line_event_wait(vsync_, &timeout);
      if (r <= 0) continue;
      gpiod_line_event event{};
      if (gpiod_line_event_read(vsync_, &event) != 0) continue;
      uint32_t f;
      {
        std::lock_guard<std::mutex> lock(config_mutex_);
        f = flags_;
      }
      const bool rising = event.event_type == GPIOD_LINE_EVENT_RISING_EDGE;
      const bool wanted =
          (f & FRINGE_SYNC_FLAG_BOTH_EDGES) || rising == !(f & FRINGE_SYNC_FLAG_VSYNC_FALLING);
      // Line event stamps are CLOCK_MONOTONIC on Linux 5.7 and later.
      if (wanted) onEdge(int64_t(event.ts.tv_sec) * 1000000000 + event.ts.tv_nsec);
    }
  }

  void strobeLoop() {
    while (!g_stop.load()) {
      timespec timeout{0, 100000000};
      if (gpiod_line_event_wait(strobe_, &timeout) <= 0) continue;
      gpiod_line_event event{};
      if (gpiod_line_event_read(strobe_, &event) != 0) continue;
      if (event.event_type != GPIOD_LINE_EVENT_RISING_EDGE) continue;
      uint32_t sequence;
      bool report;
      {
        std::lock_guard<std::mutex> lock(config_mutex_);
        report = running_.load() && (flags_ & FRINGE_SYNC_FLAG_STROBE);
        sequence = report ? strobe_sequence_++ : 0;
      }
      if (report) {
        push(FRINGE_SYNC_EVENT_STROBE, sequence,
             clock_.fromMonotonic(int64_t(event.ts.tv_sec) * 1000000000 + event.ts.tv_nsec), 0);
      }
    }
  }

  Options o_;
  Gadget& gadget_;
  DeviceClock clock_;
  gpiod_chip* chip_ = nullptr;
  gpiod_line *vsync_ = nullptr, *trigger_ = nullptr, *strobe_ = nullptr;
  std::vector<std::thread> threads_;
  std::atomic<bool> enabled_{false}, running_{false};
  std::atomic<int> alive_{0};
  uint64_t events_sent_ = 0;  // writer thread only

  std::mutex config_mutex_;
  uint32_t delay_us_ = 1000, width_us_ = 100, divider_ = 1, flags_ = 0, divider_count_ = 0;
  uint32_t vsync_sequence_ = 0, trigger_sequence_ = 0, strobe_sequence_ = 0;

  // Pulses the edge loop scheduled and the trigger thread has not fired. Bounded, drop-oldest:
  // pulses pile up only when the delay spans more than kMaxPendingPulses frames, and then the
  // camera could not keep up anyway; a dropped pulse is simply not fired (the host sees its
  // trigger numbers continue from the next).
  struct Pulse {
    int64_t start_ns = 0;
    uint32_t width_us = 0;
    bool active_low = false;
    uint32_t edge_sequence = 0;
  };
  static constexpr std::size_t kMaxPendingPulses = 16;
  std::mutex pulse_mutex_;
  std::condition_variable pulse_cv_;
  std::deque<Pulse> pulses_;

  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<fringe_sync_message> queue_;
  uint32_t lost_ = 0;
};

double number(const char* flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') fail(std::string(flag) + " wants a number, not '" + text + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--simulate-vsync") {
      o.simulate_hz = number("--simulate-vsync", value());
      if (o.simulate_hz <= 0 || o.simulate_hz > 2000) fail("--simulate-vsync wants 0 to 2000 Hz");
    } else if (a == "--gpio-chip") {
      o.gpio_chip = value();
    } else if (a == "--vsync-line") {
      o.vsync_line = int(number("--vsync-line", value()));
    } else if (a == "--trigger-line") {
      o.trigger_line = int(number("--trigger-line", value()));
    } else if (a == "--strobe-line") {
      o.strobe_line = int(number("--strobe-line", value()));
    } else if (a == "--udc") {
      o.udc = value();
    } else if (a == "--name") {
      o.name = value();
    } else if (a == "--serial") {
      o.serial = value();
    } else if (a == "--ffs-dir") {
      o.ffs_dir = value();
    } else if (a == "--clock-offset-us") {
      o.clock_offset_us = number("--clock-offset-us", value());
    } else if (a == "--protocol-version") {
      o.protocol_version = int(number("--protocol-version", value()));
    } else if (a == "--corrupt-every") {
      o.corrupt_every = int(number("--corrupt-every", value()));
    } else if (a == "--clock-drift-ppm") {
      o.clock_drift_ppm = number("--clock-drift-ppm", value());
    } else {
      fail("unknown option " + a + " (see --help)");
    }
  }
  if (o.simulate_hz <= 0 && o.gpio_chip.empty()) {
    fail(
        "say where the projector's frame edges come from: --gpio-chip PATH --vsync-line N, or "
        "--simulate-vsync HZ");
  }
  struct sigaction stop {};
  stop.sa_handler = onSignal;
  sigaction(SIGINT, &stop, nullptr);
  sigaction(SIGTERM, &stop, nullptr);
  struct sigaction wake {};
  wake.sa_handler = onWake;  // no SA_RESTART: interrupts the threads' blocking reads
  sigaction(SIGUSR1, &wake, nullptr);

  Gadget gadget(o);
  Controller controller(o, gadget);
  controller.run();
  gadget.bind();
  std::fprintf(stderr,
               "fringe-sync-gadget: serving %04x:%04x serial %s on %s, protocol %d; vsync %s\n",
               FRINGE_SYNC_USB_VID, FRINGE_SYNC_USB_PID, o.serial.c_str(), gadget.udc().c_str(),
               FRINGE_SYNC_PROTOCOL_VERSION,
               o.simulate_hz > 0
                   ? ("simulated at " + std::to_string(o.simulate_hz) + " Hz").c_str()
                   : ("from " + o.gpio_chip + " line " + std::to_string(o.vsync_line)).c_str());
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  controller.stop();
  std::fprintf(stderr, "fringe-sync-gadget: stopped\n");
  return 0;
}
