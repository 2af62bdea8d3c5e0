// The host side of a USB sync controller (the ATmega32U4 firmware or fringe-sync-gadget):
// protocol (firmware/include/fringe/sync_protocol.h) over libusb.
//
// open() finds the device by VID:PID (and serial), claims its vendor interface, says hello
// (a controller speaking another protocol version is refused with both versions named) and
// starts two threads: the reader (every event and reply from the IN endpoint, in 100 ms
// bounded transfers) and the pinger (a ping every ping_interval_s for the clock estimate).
// Commands wait for their reply at most command_timeout_s. Every libusb call is bounded; no
// call of this class blocks longer than its timeout.
//
// Events queue: drop-oldest, `event_capacity` events allocated once; drops are counted
// (dropped_on_host). Losses on the device side arrive as EVENT_LOST (lost_on_device).
//
// Unplug: the reader sees the device vanish, marks the link disconnected (events stop; the
// time without a link is counted in sync_lost_s and every flip in it is unknown) and, with
// reconnect set, looks for the device every 200 ms; when it is back it is opened again, said
// hello to, given the last configuration, restarted if it was running, and its clock is
// estimated afresh (a board that reset has a new clock).
//
// Threading: commands and reads from any thread; the link owns its threads and joins them in
// the destructor.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <thread>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/core/result.h"
#include "fringe/sync/clock_sync.h"

struct libusb_context;
struct libusb_device_handle;

namespace fringe::sync {

struct UsbLinkOptions {
  uint16_t vendor = 0x1209;   // FRINGE_SYNC_USB_VID
  uint16_t product = 0x0001;  // FRINGE_SYNC_USB_PID
  std::string serial;         // empty: the first matching device
  double command_timeout_s = 0.5;
  double ping_interval_s = 0.1;  // 0: no background pings
  bool reconnect = true;
  std::size_t event_capacity = 4096;
  std::vector<std::string> check() const;
};

struct TriggerConfig {
  uint32_t delay_us = 1000;  // after the VSYNC edge (50..30000)
  uint32_t width_us = 100;   // 10..10000
  uint32_t divider = 1;      // trigger on every Nth edge (1..255)
  bool vsync_falling = false;
  bool strobe = false;
  bool active_low = false;
  bool both_edges = false;  // every input edge is a frame (a photodiode on a toggling patch)
};

enum class SyncEventKind { kVsync, kTrigger, kStrobe };

struct SyncEvent {
  SyncEventKind kind = SyncEventKind::kVsync;
  uint64_t sequence = 0;      // since START, unwrapped to 64 bits
  uint64_t device_us = 0;     // the controller's clock
  uint64_t vsync = 0;         // triggers: the VSYNC edge it came from
  MonotonicTime host_time{};  // device_us on the host clock (the estimate when read)
  MonotonicTime received{};   // when the host read it
};

struct UsbDeviceInfo {
  std::string manufacturer, product, serial;
  int bus = 0, address = 0;
  std::string speed;  // "full", "high", ...
  int protocol_version = 0;
  uint32_t firmware_build = 0, capabilities = 0;
};

struct UsbLinkCounters {
  uint64_t events = 0, replies = 0;
  uint64_t lost_on_device = 0, dropped_on_host = 0, malformed = 0;
  uint64_t disconnects = 0, reconnects = 0;
  double sync_lost_s = 0;  // time without a link since open()
};

// The matching devices present now (for `fringe sync status` and for errors that say what
// is there). Errors only when libusb itself cannot start.
Result<std::vector<UsbDeviceInfo>> listUsbSyncDevices(uint16_t vendor, uint16_t product);

class UsbSyncLink {
 public:
  static Result<std::unique_ptr<UsbSyncLink>> open(const UsbLinkOptions& options);
  ~UsbSyncLink();
  UsbSyncLink(const UsbSyncLink&) = delete;
  UsbSyncLink& operator=(const UsbSyncLink&) = delete;

  UsbDeviceInfo info() const;
  Status configure(const TriggerConfig& config);
  Status start();
  Status stop();
  // One ping now (also fed to the clock estimate).
  Result<ClockSample> ping();
  ClockEstimate clock() const;

  // Moves up to max queued events into out (cleared first); waits up to `wait` for the first.
  std::size_t readEvents(std::vector<SyncEvent>& out, std::size_t max,
                         std::chrono::milliseconds wait = std::chrono::milliseconds(0));
  // True while the controller is attached and set up (after a replug: once it has been said
  // hello to, reconfigured and restarted).
  bool connected() const { return ready_.load(); }
  UsbLinkCounters counters() const;
  // Why the link is down (empty while connected).
  std::string lastError() const;

 private:
  struct Reply {
    uint8_t kind = 0, token = 0;
    uint32_t sequence = 0, arg = 0;
    uint64_t time_us = 0;
    MonotonicTime received{};
  };
  explicit UsbSyncLink(const UsbLinkOptions& options);
  Status connect();  // find, open, claim, hello; with state_mutex_ held by the caller
  void disconnect(const std::string& why);
  Result<Reply> command(uint8_t kind, uint32_t sequence, uint32_t arg);
  Status commandOk(uint8_t kind, uint32_t sequence, uint32_t arg, const char* what);
  void readerLoop();
  void pingerLoop();

  UsbLinkOptions options_;
  // The handle's lifetime: transfers hold it shared, open/close exclusively. Every transfer is
  // bounded, so the exclusive side waits at most one transfer timeout.
  std::shared_mutex handle_mutex_;
  libusb_context* context_ = nullptr;
  libusb_device_handle* handle_ = nullptr;
  int interface_ = -1;
  uint8_t in_endpoint_ = 0, out_endpoint_ = 0;
  UsbDeviceInfo info_;

  mutable std::mutex state_mutex_;  // handle_, info_, error_, config_, running_
  std::string error_;
  std::optional<TriggerConfig> config_;
  bool running_ = false;
  std::atomic<bool> connected_{false}, stopping_{false};  // connected_: the USB channel is up
  std::atomic<bool> ready_{false};                        // and the controller is set up
  MonotonicTime lost_since_{};

  std::mutex command_mutex_;  // one command at a time
  uint8_t next_token_ = 1;
  std::mutex reply_mutex_;
  std::condition_variable reply_cv_;
  std::optional<Reply> reply_;
  uint8_t awaited_token_ = 0;

  mutable std::mutex event_mutex_;
  std::condition_variable event_cv_;
  std::vector<SyncEvent> events_;  // ring, event_capacity
  std::size_t event_head_ = 0, event_count_ = 0;
  SequenceUnwrapper vsync_unwrap_, trigger_unwrap_, strobe_unwrap_, trigger_vsync_unwrap_;

  mutable std::mutex clock_mutex_;
  ClockSync clock_sync_;

  mutable std::mutex counters_mutex_;
  UsbLinkCounters counters_;

  std::thread reader_, pinger_;
};

}  // namespace fringe::sync
