// The USB sync controller link against the Linux gadget controller, both in the VM: the host
// link (libusb, usbfs) on one side of dummy_hcd, fringe-sync-gadget (configfs, FunctionFS) on
// the other. Enumeration, commands, the event stream at 60 Hz for a minute and at 240 Hz,
// clock-sync accuracy against a gadget clock with a known offset and drift, unplug (the
// gadget unbound from its controller) and replug, and the errors a user meets.
//
// Run by tests/vm/guest/usb.sh inside the VM (needs root, dummy_hcd, libcomposite, usb_f_fs).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "fringe/sync/usb_link.h"

namespace fringe::sync {
namespace {

using namespace std::chrono_literals;

const char* const kGadgetConfig = "/sys/kernel/config/usb_gadget/fringe-sync/UDC";

// fringe-sync-gadget as a child process; stopped (SIGTERM, it unbinds and cleans up) when
// this goes out of scope.
class GadgetProcess {
 public:
  explicit GadgetProcess(std::vector<std::string> args) {
    args.insert(args.begin(), FRINGE_SYNC_GADGET);
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~GadgetProcess() { stop(); }
  int stop() {
    if (pid_ <= 0) return status_;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 100; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
        return status_;
      }
      std::this_thread::sleep_for(50ms);
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = 0;
    return status_ = 137;
  }
  // Waits until the host sees the device; false after `timeout`.
  bool waitEnumerated(std::chrono::seconds timeout = 20s) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      auto devices = listUsbSyncDevices(0x1209, 0x0001);
      if (devices && !devices->empty()) return true;
      std::this_thread::sleep_for(100ms);
    }
    return false;
  }

 private:
  pid_t pid_ = 0;
  int status_ = 0;
};

std::string readUdc() {
  std::ifstream in(kGadgetConfig);
  std::string s;
  std::getline(in, s);
  return s;
}
void writeUdc(const std::string& udc) {
  std::ofstream(kGadgetConfig) << udc << "\n";
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5))];
}

struct StreamFigures {
  std::size_t vsyncs = 0, triggers = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  double trigger_delay_p50_us = 0, trigger_delay_p99_us = 0;
  double seconds = 0;
};

// Reads the event stream for `duration`, checking it has no gaps; the figures come from the
// clock estimate as it stands at each read.
StreamFigures readStream(UsbSyncLink& link, std::chrono::seconds duration, uint32_t delay_us,
                         std::vector<double>* residuals = nullptr) {
  StreamFigures f;
  std::vector<SyncEvent> batch;
  batch.reserve(512);
  std::vector<double> latency, trigger_delay;
  uint64_t next_vsync = 0, next_trigger = 0;
  std::vector<uint64_t> vsync_device_us;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < duration) {
    link.readEvents(batch, 512, 100ms);
    for (const SyncEvent& e : batch) {
      if (e.kind == SyncEventKind::kVsync) {
        EXPECT_EQ(e.sequence, next_vsync) << "a vsync event is missing or repeated";
        next_vsync = e.sequence + 1;
        vsync_device_us.push_back(e.device_us);
        const ClockEstimate clock = link.clock();
        if (clock.valid) {
          const double ms = double((e.received - e.host_time).count()) * 1e-6;
          latency.push_back(ms);
          // An event cannot arrive before it happened: a clock estimate off by more than
          // its own stated uncertainty would put host times after the arrival.
          EXPECT_GT(ms, -3e3 * clock.uncertainty_s - 0.05)
              << "an event's host time is after its arrival, beyond the clock's uncertainty of "
              << clock.uncertainty_s * 1e3 << " ms";
        }
      } else if (e.kind == SyncEventKind::kTrigger) {
        EXPECT_EQ(e.sequence, next_trigger) << "a trigger event is missing or repeated";
        next_trigger = e.sequence + 1;
        if (e.vsync < vsync_device_us.size()) {
          trigger_delay.push_back(double(e.device_us - vsync_device_us[e.vsync]));
        }
      }
    }
  }
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  f.vsyncs = next_vsync;
  f.triggers = next_trigger;
  f.latency_p50_ms = percentile(latency, 0.5);
  f.latency_p99_ms = percentile(latency, 0.99);
  f.latency_max_ms = latency.empty() ? 0 : *std::max_element(latency.begin(), latency.end());
  f.trigger_delay_p50_us = percentile(trigger_delay, 0.5) - double(delay_us);
  f.trigger_delay_p99_us = percentile(trigger_delay, 0.99) - double(delay_us);
  if (residuals) *residuals = latency;
  return f;
}

TEST(UsbLink, EnumeratesTalksAndStreamsAMinuteAt60HzWithClockSync) {
  GadgetProcess gadget({"--simulate-vsync", "60", "--clock-offset-us", "5000000",
                        "--clock-drift-ppm", "50", "--serial", "VMTEST60"});
  ASSERT_TRUE(gadget.waitEnumerated()) << "the gadget did not enumerate";
  auto devices = listUsbSyncDevices(0x1209, 0x0001);
  ASSERT_TRUE(devices);
  ASSERT_EQ(devices->size(), 1u);
  EXPECT_EQ((*devices)[0].manufacturer, "Fringe");
  EXPECT_EQ((*devices)[0].product, "Fringe sync gadget");
  EXPECT_EQ((*devices)[0].serial, "VMTEST60");
  EXPECT_EQ((*devices)[0].protocol_version, 1);
  std::printf("usb enumeration: %s %s serial %s, %s speed, bus %d device %d\n",
              (*devices)[0].manufacturer.c_str(), (*devices)[0].product.c_str(),
              (*devices)[0].serial.c_str(), (*devices)[0].speed.c_str(), (*devices)[0].bus,
              (*devices)[0].address);

  UsbLinkOptions o;
  o.serial = "VMTEST60";
  auto link = UsbSyncLink::open(o);
  ASSERT_TRUE(link) << link.status().message();
  EXPECT_EQ((*link)->info().firmware_build, 1u);

  TriggerConfig config;
  config.delay_us = 4000;
  config.width_us = 500;
  ASSERT_TRUE((*link)->configure(config));
  TriggerConfig bad = config;
  bad.delay_us = 20;
  const Status refused = (*link)->configure(bad);
  EXPECT_FALSE(refused);
  EXPECT_NE(refused.message().find("trigger delay"), std::string::npos);
  ASSERT_TRUE((*link)->start());

  const StreamFigures f = readStream(**link, 60s, config.delay_us);
  const ClockEstimate clock = (*link)->clock();
  const UsbLinkCounters c = (*link)->counters();
  std::printf(
      "usb 60 Hz for %.1f s: %zu vsync + %zu trigger events, 0 missing; lost on device %llu, "
      "dropped on host %llu, malformed %llu; event latency (arrival - edge on the host clock) "
      "p50 %.3f ms p99 %.3f ms max %.3f ms; software trigger delay error p50 %+.0f us p99 %+.0f "
      "us\n",
      f.seconds, f.vsyncs, f.triggers, static_cast<unsigned long long>(c.lost_on_device),
      static_cast<unsigned long long>(c.dropped_on_host),
      static_cast<unsigned long long>(c.malformed), f.latency_p50_ms, f.latency_p99_ms,
      f.latency_max_ms, f.trigger_delay_p50_us, f.trigger_delay_p99_us);
  std::printf(
      "usb clock sync after a minute: %d pings fitted, drift %.2f ppm (true 50), residual rms "
      "%.3f ms, best half round trip %.3f ms, uncertainty %.3f ms\n",
      clock.samples, clock.drift_ppm, clock.residual_rms_s * 1e3, clock.best_half_rtt_s * 1e3,
      clock.uncertainty_s * 1e3);
  EXPECT_GT(double(f.vsyncs), 0.9 * 60.0 * f.seconds);
  EXPECT_LE(double(f.vsyncs), 60.0 * f.seconds + 2);
  EXPECT_GE(f.triggers + 2, f.vsyncs);
  EXPECT_EQ(c.lost_on_device, 0u);
  EXPECT_EQ(c.dropped_on_host, 0u);
  EXPECT_EQ(c.malformed, 0u);
  ASSERT_TRUE(clock.valid);
  EXPECT_NEAR(clock.drift_ppm, 50.0, 10.0);
  EXPECT_LT(clock.uncertainty_s, 5e-3);
  EXPECT_LT(f.latency_p50_ms, 10.0);
  ASSERT_TRUE((*link)->stop());
}

TEST(UsbLink, StreamsAt240HzWithoutLoss) {
  GadgetProcess gadget({"--simulate-vsync", "240"});
  ASSERT_TRUE(gadget.waitEnumerated());
  auto link = UsbSyncLink::open(UsbLinkOptions{});
  ASSERT_TRUE(link) << link.status().message();
  TriggerConfig config;
  config.delay_us = 1000;
  config.width_us = 100;
  config.divider = 2;
  ASSERT_TRUE((*link)->configure(config));
  ASSERT_TRUE((*link)->start());
  const StreamFigures f = readStream(**link, 5s, config.delay_us);
  const UsbLinkCounters c = (*link)->counters();
  std::printf(
      "usb 240 Hz for %.1f s: %zu vsync + %zu trigger events (every 2nd), 0 missing; lost on "
      "device %llu, dropped on host %llu; event latency p50 %.3f ms p99 %.3f ms\n",
      f.seconds, f.vsyncs, f.triggers, static_cast<unsigned long long>(c.lost_on_device),
      static_cast<unsigned long long>(c.dropped_on_host), f.latency_p50_ms, f.latency_p99_ms);
  // The simulated edges come from a timer thread of the gadget, which under emulation skips
  // the edges it wakes up too late for (they are never numbered): the rate may fall short, the
  // numbering may not (readStream checks every sequence number).
  EXPECT_GT(double(f.vsyncs), 0.8 * 240.0 * f.seconds);
  EXPECT_LE(double(f.vsyncs), 240.0 * f.seconds + 2);
  EXPECT_NEAR(double(f.triggers), double(f.vsyncs) / 2, 2);
  EXPECT_EQ(c.lost_on_device, 0u);
  EXPECT_EQ(c.dropped_on_host, 0u);
}

TEST(UsbLink, AnUnplugIsNoticedAndTheLinkComesBackOnReplug) {
  GadgetProcess gadget({"--simulate-vsync", "60"});
  ASSERT_TRUE(gadget.waitEnumerated());
  auto link = UsbSyncLink::open(UsbLinkOptions{});
  ASSERT_TRUE(link) << link.status().message();
  ASSERT_TRUE((*link)->configure(TriggerConfig{}));
  ASSERT_TRUE((*link)->start());
  std::vector<SyncEvent> batch;
  (*link)->readEvents(batch, 64, 500ms);
  EXPECT_FALSE(batch.empty());

  const std::string udc = readUdc();
  ASSERT_FALSE(udc.empty());
  const auto unplugged = std::chrono::steady_clock::now();
  writeUdc("");
  while ((*link)->connected() && std::chrono::steady_clock::now() - unplugged < 5s) {
    std::this_thread::sleep_for(10ms);
  }
  const double noticed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - unplugged)
          .count();
  ASSERT_FALSE((*link)->connected()) << "the unplug went unnoticed";
  EXPECT_NE((*link)->lastError().find("unplugged"), std::string::npos) << (*link)->lastError();
  const auto failing = std::chrono::steady_clock::now();
  const Status during = (*link)->start();
  EXPECT_FALSE(during);
  EXPECT_NE(during.message().find("disconnected"), std::string::npos) << during.message();
  EXPECT_LT(std::chrono::steady_clock::now() - failing, 100ms) << "a command waited on a dead link";

  std::this_thread::sleep_for(500ms);
  const auto replugged = std::chrono::steady_clock::now();
  writeUdc(udc);
  while (!(*link)->connected() && std::chrono::steady_clock::now() - replugged < 10s) {
    std::this_thread::sleep_for(10ms);
  }
  const double back_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - replugged)
          .count();
  ASSERT_TRUE((*link)->connected()) << "the link did not come back";
  // It restarted the controller by itself: events flow again, numbered from 0.
  (*link)->readEvents(batch, 64, 200ms);  // what was queued before the unplug
  std::vector<SyncEvent> fresh;
  const auto end = std::chrono::steady_clock::now() + 3s;
  while (fresh.empty() && std::chrono::steady_clock::now() < end) {
    (*link)->readEvents(batch, 64, 200ms);
    for (const auto& e : batch) {
      if (e.kind == SyncEventKind::kVsync && e.received > replugged) fresh.push_back(e);
    }
  }
  ASSERT_FALSE(fresh.empty()) << "no events after the replug";
  EXPECT_LT(fresh.front().sequence, 120u);
  const UsbLinkCounters c = (*link)->counters();
  EXPECT_EQ(c.disconnects, 1u);
  EXPECT_EQ(c.reconnects, 1u);
  EXPECT_GT(c.sync_lost_s, 0.4);
  std::printf(
      "usb unplug (gadget unbound): noticed after %.1f ms, a command on the dead link failed at "
      "once; replug: link back after %.0f ms, controller reconfigured and restarted, %.2f s "
      "without sync\n",
      noticed_ms, back_ms, c.sync_lost_s);
}

TEST(UsbLink, SaysWhatIsWrongWhenNoControllerAnswers) {
  UsbLinkOptions o;
  o.product = 0x7777;
  auto none = UsbSyncLink::open(o);
  ASSERT_FALSE(none);
  EXPECT_NE(none.status().message().find("no sync controller 1209:7777 found"), std::string::npos)
      << none.status().message();
  EXPECT_NE(none.status().message().find("lsusb"), std::string::npos);

  GadgetProcess gadget({"--simulate-vsync", "60", "--serial", "ONE"});
  ASSERT_TRUE(gadget.waitEnumerated());
  UsbLinkOptions wrong_serial;
  wrong_serial.serial = "TWO";
  auto other = UsbSyncLink::open(wrong_serial);
  ASSERT_FALSE(other);
  EXPECT_NE(other.status().message().find("with serial 'TWO'"), std::string::npos)
      << other.status().message();
  gadget.stop();

  GadgetProcess future({"--simulate-vsync", "60", "--protocol-version", "2"});
  ASSERT_TRUE(future.waitEnumerated());
  auto mismatch = UsbSyncLink::open(UsbLinkOptions{});
  ASSERT_FALSE(mismatch);
  EXPECT_NE(
      mismatch.status().message().find("speaks protocol version 2, this Fringe speaks version 1"),
      std::string::npos)
      << mismatch.status().message();
}

// A controller that sends broken messages: each is counted and dropped, the stream goes on.
TEST(UsbLink, MalformedEventsAreCountedAndSkipped) {
  GadgetProcess gadget({"--simulate-vsync", "100", "--corrupt-every", "7"});
  ASSERT_TRUE(gadget.waitEnumerated());
  auto link = UsbSyncLink::open(UsbLinkOptions{});
  ASSERT_TRUE(link) << link.status().message();
  ASSERT_TRUE((*link)->configure(TriggerConfig{}));
  ASSERT_TRUE((*link)->start());
  std::vector<SyncEvent> batch;
  uint64_t received = 0, last_vsync = 0, last_trigger = 0;
  const auto end = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < end) {
    (*link)->readEvents(batch, 256, 100ms);
    for (const auto& e : batch) {
      ++received;
      if (e.kind == SyncEventKind::kVsync) last_vsync = std::max(last_vsync, e.sequence);
      if (e.kind == SyncEventKind::kTrigger) last_trigger = std::max(last_trigger, e.sequence);
    }
  }
  const UsbLinkCounters c = (*link)->counters();
  EXPECT_TRUE((*link)->connected());
  const uint64_t sent = last_vsync + 1 + last_trigger + 1;
  std::printf("usb malformed: %llu events sent, %llu received, %llu malformed counted\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(received),
              static_cast<unsigned long long>(c.malformed));
  EXPECT_GT(c.malformed, 10u);
  EXPECT_NEAR(double(received + c.malformed), double(sent), 3.0)
      << "every event either arrived or was counted as malformed";
  ASSERT_TRUE((*link)->stop()) << "commands still work";
}

// gpio-sim: a chip of simulated lines made through configfs; a line's "pull" attribute drives
// an input as an external signal would (edge events included), "value" shows an output.
class SimulatedGpioChip {
 public:
  SimulatedGpioChip() {
    namespace fs = std::filesystem;
    root_ = "/sys/kernel/config/gpio-sim/fringe";
    fs::create_directory(root_);
    fs::create_directory(root_ + "/bank0");
    write(root_ + "/bank0/num_lines", "4");
    write(root_ + "/live", "1");
    chip_ = read(root_ + "/bank0/chip_name");
    device_ = read(root_ + "/dev_name");
  }
  ~SimulatedGpioChip() {
    write(root_ + "/live", "0");
    std::error_code ec;
    std::filesystem::remove(root_ + "/bank0", ec);
    std::filesystem::remove(root_, ec);
  }
  bool ok() const { return !chip_.empty() && !device_.empty(); }
  std::string devicePath() const { return "/dev/" + chip_; }
  void pull(int line, bool up) { write(lineFile(line, "pull"), up ? "pull-up" : "pull-down"); }
  int value(int line) const { return std::atoi(read(lineFile(line, "value")).c_str()); }

 private:
  std::string lineFile(int line, const char* what) const {
    return "/sys/devices/platform/" + device_ + "/" + chip_ + "/sim_gpio" + std::to_string(line) +
           "/" + what;
  }
  static void write(const std::string& path, const std::string& text) {
    std::ofstream(path) << text << "\n";
  }
  static std::string read(const std::string& path) {
    std::ifstream in(path);
    std::string s;
    std::getline(in, s);
    return s;
  }
  std::string root_, chip_, device_;
};

// The gadget on real (simulated) GPIO lines: VSYNC edges from an input line's events, the
// trigger pulse on an output line, both edges on request.
TEST(UsbLink, TheGadgetReadsVsyncFromAGpioLineAndPulsesTheTriggerLine) {
  SimulatedGpioChip chip;
  ASSERT_TRUE(chip.ok()) << "gpio-sim did not make a chip";
  chip.pull(0, false);
  GadgetProcess gadget({"--gpio-chip", chip.devicePath(), "--vsync-line", "0", "--trigger-line",
                        "1", "--serial", "GPIO"});
  ASSERT_TRUE(gadget.waitEnumerated());
  UsbLinkOptions o;
  o.serial = "GPIO";
  auto link = UsbSyncLink::open(o);
  ASSERT_TRUE(link) << link.status().message();
  EXPECT_EQ((*link)->info().capabilities & 1u, 1u) << "a trigger line was given";
  TriggerConfig config;
  config.delay_us = 2000;
  config.width_us = 8000;  // long enough for this test to see it under emulation
  ASSERT_TRUE((*link)->configure(config));
  ASSERT_TRUE((*link)->start());
  constexpr int kEdges = 20;
  int pulses_seen = 0;
  for (int k = 0; k < kEdges; ++k) {
    chip.pull(0, true);  // the projector's frame edge
    bool high = false;
    const auto until = std::chrono::steady_clock::now() + 30ms;
    while (std::chrono::steady_clock::now() < until) {
      high = high || chip.value(1) == 1;
      std::this_thread::sleep_for(500us);
    }
    pulses_seen += high;
    chip.pull(0, false);
    std::this_thread::sleep_for(10ms);
  }
  std::vector<SyncEvent> batch, all;
  for (int i = 0; i < 10; ++i) {
    (*link)->readEvents(batch, 256, 100ms);
    all.insert(all.end(), batch.begin(), batch.end());
  }
  int vsyncs = 0, triggers = 0;
  std::vector<uint64_t> times;
  for (const auto& e : all) {
    if (e.kind == SyncEventKind::kVsync) {
      EXPECT_EQ(e.sequence, uint64_t(vsyncs)) << "vsync events in order, none missing";
      ++vsyncs;
      times.push_back(e.device_us);
    }
    if (e.kind == SyncEventKind::kTrigger) ++triggers;
  }
  EXPECT_EQ(vsyncs, kEdges) << "one event per rising edge (the falling ones are not frames)";
  EXPECT_EQ(triggers, kEdges);
  EXPECT_GE(pulses_seen, kEdges * 3 / 4) << "the trigger line went high after the edges";
  EXPECT_EQ(chip.value(1), 0) << "the trigger line rests low";
  // Both edges: every pull change is a frame.
  config.both_edges = true;
  ASSERT_TRUE((*link)->configure(config));
  ASSERT_TRUE((*link)->start());
  for (int k = 0; k < 5; ++k) {
    chip.pull(0, true);
    std::this_thread::sleep_for(20ms);
    chip.pull(0, false);
    std::this_thread::sleep_for(20ms);
  }
  int both = 0;
  for (int i = 0; i < 5; ++i) {
    (*link)->readEvents(batch, 256, 100ms);
    for (const auto& e : batch) both += e.kind == SyncEventKind::kVsync;
  }
  EXPECT_EQ(both, 10);
  std::printf(
      "gpio-sim: %d rising edges on the VSYNC line -> %d vsync and %d trigger events; the "
      "trigger line seen high after %d of them; both edges: 10 changes -> %d events\n",
      kEdges, vsyncs, triggers, pulses_seen, both);
}

struct CommandResult {
  int code = -1;
  std::string output;
};
CommandResult fringe(const std::string& args) {
  CommandResult r;
  std::FILE* pipe = ::popen((std::string(FRINGE_BINARY) + " " + args + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(UsbLink, FringeSyncStatusAndTestReportTheController) {
  {
    GadgetProcess gadget({"--simulate-vsync", "60", "--serial", "CLI"});
    ASSERT_TRUE(gadget.waitEnumerated());
    const CommandResult status = fringe("sync status --pings 10");
    std::printf("fringe sync status:\n%s", status.output.c_str());
    EXPECT_EQ(status.code, 0);
    EXPECT_NE(status.output.find("Fringe sync gadget, serial CLI"), std::string::npos);
    EXPECT_NE(status.output.find("ping round trip"), std::string::npos);
    EXPECT_NE(status.output.find("clock: offset"), std::string::npos);
    const CommandResult test = fringe("sync test --seconds 3 --trigger-delay-us 2000");
    std::printf("fringe sync test:\n%s", test.output.c_str());
    EXPECT_EQ(test.code, 0);
    EXPECT_NE(test.output.find(" 0 missing"), std::string::npos);
    EXPECT_NE(test.output.find("vsync: "), std::string::npos);
    EXPECT_NE(test.output.find("trigger: "), std::string::npos);
    const CommandResult bad = fringe("sync test --trigger-width-us 5");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.output.find("--trigger-width-us must be between 10 and 10000"), std::string::npos)
        << bad.output;
  }
  const CommandResult none = fringe("sync test --seconds 1");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.output.find("no sync controller 1209:0001 found"), std::string::npos)
      << none.output;
}

}  // namespace
}  // namespace fringe::sync
