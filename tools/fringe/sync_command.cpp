// `fringe sync status` (which sync controllers are attached, what they are, how their clock
// relates to this host's) and `fringe sync test` (the projector's VSYNC edges and the camera
// trigger pulses for a few seconds: rate, jitter, gaps, delay, latency).
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <thread>

#include "args.h"
#include "command_table.h"
#include "commands.h"
#include "fringe/sync/usb_link.h"
#include "fringe/sync_protocol.h"
#include "option_checks.h"
#include "sync_options.h"

namespace fringe::tools {
namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5))];
}

std::string capabilities(uint32_t caps) {
  std::string s;
  auto add = [&](const char* what) { s += s.empty() ? what : std::string(", ") + what; };
  if (caps & FRINGE_SYNC_CAP_TRIGGER) add("camera trigger");
  if (caps & FRINGE_SYNC_CAP_STROBE) add("strobe input");
  add(caps & FRINGE_SYNC_CAP_HARDWARE_CAPTURE ? "edges timed in hardware"
                                              : "edges timed by the kernel (GPIO events)");
  return s;
}

void printClock(const sync::ClockEstimate& c) {
  if (!c.valid) {
    std::printf("  clock: not enough pings answered to estimate it\n");
    return;
  }
  std::printf(
      "  clock: offset %.6f s (host - device at device time %.3f s), drift %+.1f ppm%s, "
      "uncertainty %.3f ms (fit residual %.3f ms, best half round trip %.3f ms, %d pings)\n",
      c.offset_s, double(c.reference_us) * 1e-6, c.drift_ppm,
      c.drift_ppm == 0 ? " (needs 5 s of pings)" : "", c.uncertainty_s * 1e3,
      c.residual_rms_s * 1e3, c.best_half_rtt_s * 1e3, c.samples);
}

struct StatusOptions {
  sync::UsbLinkOptions link;
  int pings = 20;  // for the clock estimate
  std::vector<std::string> check() const {
    std::vector<std::string> problems = link.check();
    checkRange(problems, "pings", pings, 1, 10000);
    return problems;
  }
};

struct TestOptions {
  sync::UsbLinkOptions link;
  TriggerOptions trigger;
  double seconds = 5.0;  // how long to watch
  std::vector<std::string> check() const {
    std::vector<std::string> problems = link.check();
    for (auto& p : trigger.check()) problems.push_back(std::move(p));
    checkRange(problems, "seconds", seconds, 0.5, 3600.0);
    return problems;
  }
};

}  // namespace

int runSyncStatus(int argc, char** argv) {
  StatusOptions o;
  ArgParser p("sync status", "[--sync-usb VID:PID] [--sync-serial TEXT] [--pings N]",
              "Lists the USB sync controllers attached (Fringe's ATmega32U4 firmware or\n"
              "fringe-sync-gadget), opens one, says what it is, and pings it to relate its\n"
              "clock to this host's. It does not start triggering.");
  addSyncUsbOptions(p, o.link);
  p.bind("pings", o.pings, "N", "pings for the clock estimate");
  if (const auto code = parseCommandLine(p, "sync status", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("sync status", invalidArgument(joinProblems(problems)));
  auto devices = sync::listUsbSyncDevices(o.link.vendor, o.link.product);
  if (!devices) return reportFailure("sync status", devices.status());
  char id[16];
  std::snprintf(id, sizeof id, "%04x:%04x", o.link.vendor, o.link.product);
  std::printf("sync controllers %s: %zu\n", id, devices->size());
  for (const auto& d : *devices) {
    std::printf("  bus %d device %d: %s %s, serial %s, %s speed, protocol %d\n", d.bus, d.address,
                d.manufacturer.c_str(), d.product.c_str(), d.serial.c_str(), d.speed.c_str(),
                d.protocol_version);
  }
  o.link.ping_interval_s = 0;  // the pings below, and no others
  o.link.reconnect = false;
  auto link = sync::UsbSyncLink::open(o.link);
  if (!link) return reportFailure("sync status", link.status());
  const auto info = (*link)->info();
  std::printf("opened %s %s (serial %s): firmware build %u, protocol %d; %s\n",
              info.manufacturer.c_str(), info.product.c_str(), info.serial.c_str(),
              info.firmware_build, info.protocol_version, capabilities(info.capabilities).c_str());
  std::vector<double> rtt_ms;
  for (int i = 0; i < o.pings; ++i) {
    auto sample = (*link)->ping();
    if (!sample) return reportFailure("sync status", sample.status());
    rtt_ms.push_back(double((sample->host_received - sample->host_sent).count()) * 1e-6);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::printf("  ping round trip: p50 %.3f ms, max %.3f ms\n", percentile(rtt_ms, 0.5),
              *std::max_element(rtt_ms.begin(), rtt_ms.end()));
  printClock((*link)->clock());
  return 0;
}

int runSyncTest(int argc, char** argv) {
  TestOptions o;
  ArgParser p("sync test", "[--seconds S] [trigger options] [--sync-usb VID:PID]",
              "Starts the sync controller and watches it for a while: the projector's VSYNC\n"
              "edges (rate, period jitter, missing edges), the camera trigger pulses (count,\n"
              "delay), the camera's strobe if wired, event latency and the clock estimate.\n"
              "Exit 1 when no VSYNC edge arrives (the wiring or the edge polarity).");
  addSyncUsbOptions(p, o.link);
  addTriggerOptions(p, o.trigger);
  p.bind("seconds", o.seconds, "S", "how long to watch");
  if (const auto code = parseCommandLine(p, "sync test", argc, argv, false)) return *code;
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("sync test", invalidArgument(joinProblems(problems)));
  const sync::TriggerConfig& trigger = o.trigger.config;
  auto link = sync::UsbSyncLink::open(o.link);
  if (!link) return reportFailure("sync test", link.status());
  if (Status s = (*link)->configure(trigger); !s) return reportFailure("sync test", s);
  if (Status s = (*link)->start(); !s) return reportFailure("sync test", s);
  const auto info = (*link)->info();
  std::printf(
      "watching %s (serial %s) for %.1f s: trigger %u us after each %s VSYNC edge%s, "
      "%u us wide\n",
      info.product.c_str(), info.serial.c_str(), o.seconds, trigger.delay_us,
      trigger.vsync_falling ? "falling" : "rising",
      trigger.divider > 1 ? (" (every " + std::to_string(trigger.divider) + ")").c_str() : "",
      trigger.width_us);
  std::vector<sync::SyncEvent> batch;
  batch.reserve(1024);
  std::vector<uint64_t> vsync_us;
  std::vector<double> latency_ms, trigger_error_us, strobe_after_trigger_us;
  uint64_t expected_vsync = 0, missing = 0, triggers = 0, strobes = 0;
  uint64_t last_trigger_us = 0;
  const auto end = monotonicNow() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::duration<double>(o.seconds));
  while (monotonicNow() < end) {
    (*link)->readEvents(batch, batch.capacity(), std::chrono::milliseconds(100));
    const bool clock_valid = (*link)->clock().valid;
    for (const auto& e : batch) {
      if (e.kind == sync::SyncEventKind::kVsync) {
        if (e.sequence > expected_vsync) missing += e.sequence - expected_vsync;
        expected_vsync = e.sequence + 1;
        vsync_us.push_back(e.device_us);
        if (clock_valid) latency_ms.push_back(double((e.received - e.host_time).count()) * 1e-6);
      } else if (e.kind == sync::SyncEventKind::kTrigger) {
        ++triggers;
        last_trigger_us = e.device_us;
        if (!vsync_us.empty() && e.vsync + 1 == expected_vsync) {
          trigger_error_us.push_back(double(e.device_us) - double(vsync_us.back()) -
                                     double(trigger.delay_us));
        }
      } else {
        ++strobes;
        if (last_trigger_us)
          strobe_after_trigger_us.push_back(double(e.device_us - last_trigger_us));
      }
    }
    if (!(*link)->connected()) break;
  }
  const Status stopped = (*link)->stop();
  const auto counters = (*link)->counters();
  if (!(*link)->connected() && counters.reconnects == 0 && counters.disconnects > 0) {
    return reportFailure("sync test", ioError((*link)->lastError()));
  }
  if (vsync_us.empty()) {
    return reportFailure(
        "sync test",
        ioError("no VSYNC edge in " + std::to_string(int(o.seconds)) +
                " s: check the wiring (VSYNC or the photodiode to the controller's input pin, "
                "a common ground) and the edge (--vsync-falling for an active-low VSYNC)"));
  }
  std::vector<double> periods;
  for (std::size_t i = 1; i < vsync_us.size(); ++i) {
    periods.push_back(double(vsync_us[i] - vsync_us[i - 1]));
  }
  double mean = 0;
  for (double v : periods) mean += v;
  mean = periods.empty() ? 0 : mean / double(periods.size());
  double var = 0;
  for (double v : periods) var += (v - mean) * (v - mean);
  const double sd = periods.empty() ? 0 : std::sqrt(var / double(periods.size()));
  std::printf("  vsync: %zu edges, %.3f Hz (period %.1f us, sd %.1f us, p-p %.1f us), %" PRIu64
              " missing\n",
              vsync_us.size(), mean > 0 ? 1e6 / mean : 0.0, mean, sd,
              periods.empty() ? 0.0
                              : *std::max_element(periods.begin(), periods.end()) -
                                    *std::min_element(periods.begin(), periods.end()),
              missing);
  std::printf("  trigger: %" PRIu64 " pulses; delay error p50 %+.1f us, p99 %+.1f us\n", triggers,
              percentile(trigger_error_us, 0.5), percentile(trigger_error_us, 0.99));
  if (trigger.strobe) {
    std::printf("  strobe: %" PRIu64 " edges; %.1f us after the trigger (p50)\n", strobes,
                percentile(strobe_after_trigger_us, 0.5));
  }
  std::printf("  event latency (arrival - edge on the host clock): p50 %.3f ms, p99 %.3f ms\n",
              percentile(latency_ms, 0.5), percentile(latency_ms, 0.99));
  std::printf("  lost on the controller %" PRIu64 ", dropped on the host %" PRIu64
              ", malformed %" PRIu64 ", disconnects %" PRIu64 "\n",
              counters.lost_on_device, counters.dropped_on_host, counters.malformed,
              counters.disconnects);
  printClock((*link)->clock());
  if (!stopped) return reportFailure("sync test", stopped);
  return 0;
}

int runSync(int argc, char** argv) {
  static const Command kSyncCommands[] = {
      {"status", "the sync controllers attached, what they are, their clock", runSyncStatus},
      {"test", "VSYNC edges and trigger pulses for a few seconds: rate, jitter, gaps, delay",
       runSyncTest},
  };
  const CommandTable table{"fringe sync",
                           "Usage: fringe sync status|test [options]   (fringe sync <command> "
                           "--help)\n\nCommands:\n",
                           "", "command", kSyncCommands};
  return dispatch(table, argc, argv);
}

}  // namespace fringe::tools
