// See usb_link.h.
#include "fringe/sync/usb_link.h"

#include <libusb-1.0/libusb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fringe/sync/protocol.h"

namespace fringe::sync {
namespace {

std::string hexId(uint16_t vendor, uint16_t product) {
  char b[16];
  std::snprintf(b, sizeof b, "%04x:%04x", vendor, product);
  return b;
}

std::string speedName(int speed) {
  switch (speed) {
    case LIBUSB_SPEED_LOW:
      return "low (1.5 Mbit/s)";
    case LIBUSB_SPEED_FULL:
      return "full (12 Mbit/s)";
    case LIBUSB_SPEED_HIGH:
      return "high (480 Mbit/s)";
    case LIBUSB_SPEED_SUPER:
      return "super (5 Gbit/s)";
    default:
      return "unknown";
  }
}

std::string stringDescriptor(libusb_device_handle* h, uint8_t index) {
  if (index == 0) return "";
  unsigned char text[256];
  const int n = libusb_get_string_descriptor_ascii(h, index, text, sizeof text);
  if (n < 0) return "";
  return std::string(reinterpret_cast<const char*>(text), std::size_t(n));
}

std::string udevHint() {
  return "install the udev rule (sudo cp tools/udev/60-fringe-sync.rules /etc/udev/rules.d/ && "
         "sudo udevadm control --reload-rules), then unplug and replug the controller";
}

unsigned timeoutMs(double s) {
  return unsigned(std::max(1.0, std::ceil(s * 1000.0)));
}

}  // namespace

std::vector<std::string> UsbLinkOptions::check() const {
  std::vector<std::string> errors;
  if (!(command_timeout_s >= 0.01 && command_timeout_s <= 10)) {
    errors.push_back("the command timeout must be 10 ms to 10 s");
  }
  if (!(ping_interval_s == 0 || (ping_interval_s >= 0.01 && ping_interval_s <= 10))) {
    errors.push_back("the ping interval must be 0 (none) or 10 ms to 10 s");
  }
  if (event_capacity < 16 || event_capacity > (1u << 20)) {
    errors.push_back("the event queue must hold 16 to 1048576 events");
  }
  return errors;
}

Result<std::vector<UsbDeviceInfo>> listUsbSyncDevices(uint16_t vendor, uint16_t product) {
  libusb_context* context = nullptr;
  if (int r = libusb_init(&context); r != 0) {
    return ioError(std::string("cannot start libusb: ") + libusb_strerror(r));
  }
  std::vector<UsbDeviceInfo> found;
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(context, &list);
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0) continue;
    if (d.idVendor != vendor || d.idProduct != product) continue;
    UsbDeviceInfo info;
    info.bus = libusb_get_bus_number(list[i]);
    info.address = libusb_get_device_address(list[i]);
    info.speed = speedName(libusb_get_device_speed(list[i]));
    info.protocol_version = d.bcdDevice >> 8;
    libusb_device_handle* h = nullptr;
    if (libusb_open(list[i], &h) == 0) {
      info.manufacturer = stringDescriptor(h, d.iManufacturer);
      info.product = stringDescriptor(h, d.iProduct);
      info.serial = stringDescriptor(h, d.iSerialNumber);
      libusb_close(h);
    } else {
      info.product = "(no permission to open it)";
    }
    found.push_back(info);
  }
  if (n >= 0) libusb_free_device_list(list, 1);
  libusb_exit(context);
  return found;
}

UsbSyncLink::UsbSyncLink(const UsbLinkOptions& options)
    : options_(options), events_(options.event_capacity) {}

Result<std::unique_ptr<UsbSyncLink>> UsbSyncLink::open(const UsbLinkOptions& options) {
  const auto errors = options.check();
  if (!errors.empty()) return invalidArgument("sync controller: " + joinProblems(errors));
  std::unique_ptr<UsbSyncLink> link(new UsbSyncLink(options));
  {
    std::unique_lock<std::shared_mutex> lock(link->handle_mutex_);
    if (Status s = link->connect(); !s) return s;
  }
  link->connected_.store(true);
  link->reader_ = std::thread([l = link.get()] { l->readerLoop(); });
  auto hello = link->command(FRINGE_SYNC_CMD_HELLO, 0, 0);
  if (!hello) return hello.status();
  {
    std::lock_guard<std::mutex> lock(link->state_mutex_);
    link->info_.firmware_build = hello->sequence;
    link->info_.capabilities = hello->arg;
  }
  link->ready_.store(true);
  if (options.ping_interval_s > 0 || options.reconnect) {
    link->pinger_ = std::thread([l = link.get()] { l->pingerLoop(); });
  }
  return link;
}

UsbSyncLink::~UsbSyncLink() {
  stopping_.store(true);
  reply_cv_.notify_all();
  event_cv_.notify_all();
  if (pinger_.joinable()) pinger_.join();
  if (reader_.joinable()) reader_.join();
  std::unique_lock<std::shared_mutex> lock(handle_mutex_);
  if (handle_ != nullptr) {
    libusb_release_interface(handle_, interface_);
    libusb_close(handle_);
    handle_ = nullptr;
  }
  if (context_ != nullptr) libusb_exit(context_);
}

// Called with handle_mutex_ held exclusively and no handle open. A fresh libusb context each
// time: its device list is then read from sysfs anew, so a device that came back is found even
// where no udev daemon announces it.
Status UsbSyncLink::connect() {
  if (context_ != nullptr) libusb_exit(context_);
  context_ = nullptr;
  if (int r = libusb_init(&context_); r != 0) {
    context_ = nullptr;
    return ioError(std::string("cannot start libusb: ") + libusb_strerror(r));
  }
  const std::string id = hexId(options_.vendor, options_.product);
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(context_, &list);
  if (n < 0) return ioError(std::string("cannot list USB devices: ") + libusb_strerror(int(n)));
  libusb_device_handle* handle = nullptr;
  std::string problems;
  int matching = 0;
  libusb_device_descriptor chosen{};
  for (ssize_t i = 0; i < n && handle == nullptr; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0) continue;
    if (d.idVendor != options_.vendor || d.idProduct != options_.product) continue;
    ++matching;
    libusb_device_handle* h = nullptr;
    const int r = libusb_open(list[i], &h);
    if (r != 0) {
      char where[64];
      std::snprintf(where, sizeof where, "bus %d device %d", libusb_get_bus_number(list[i]),
                    libusb_get_device_address(list[i]));
      problems = std::string("cannot open the sync controller ") + id + " at " + where + ": " +
                 (r == LIBUSB_ERROR_ACCESS ? "permission denied; " + udevHint()
                                           : std::string(libusb_strerror(r)));
      continue;
    }
    if (!options_.serial.empty() && stringDescriptor(h, d.iSerialNumber) != options_.serial) {
      libusb_close(h);
      continue;
    }
    handle = h;
    chosen = d;
  }
  libusb_free_device_list(list, 1);
  if (handle == nullptr) {
    if (!problems.empty()) return ioError(problems);
    if (matching > 0) {
      return notFound("no sync controller " + id + " with serial '" + options_.serial + "' (" +
                      std::to_string(matching) + " other" + (matching > 1 ? "s" : "") +
                      " found; `fringe sync status` lists them)");
    }
    return notFound("no sync controller " + id + " found: check the cable, that `lsusb -d " + id +
                    "` lists it, that the board runs Fringe's firmware (or fringe-sync-gadget "
                    "runs on it); give another id with --sync-usb VID:PID");
  }
  // The vendor interface and its two bulk endpoints.
  libusb_config_descriptor* config = nullptr;
  int interface = -1;
  uint8_t in = 0, out = 0;
  if (libusb_get_active_config_descriptor(libusb_get_device(handle), &config) == 0) {
    for (int i = 0; i < config->bNumInterfaces && interface < 0; ++i) {
      if (config->interface[i].num_altsetting < 1) continue;
      const libusb_interface_descriptor& alt = config->interface[i].altsetting[0];
      if (alt.bInterfaceClass != 0xFF) continue;
      uint8_t found_in = 0, found_out = 0;
      for (int e = 0; e < alt.bNumEndpoints; ++e) {
        const libusb_endpoint_descriptor& ep = alt.endpoint[e];
        if ((ep.bmAttributes & 3) != LIBUSB_TRANSFER_TYPE_BULK) continue;
        if (ep.bEndpointAddress & LIBUSB_ENDPOINT_IN) {
          found_in = found_in ? found_in : ep.bEndpointAddress;
        } else {
          found_out = found_out ? found_out : ep.bEndpointAddress;
        }
      }
      if (found_in && found_out) {
        interface = alt.bInterfaceNumber;
        in = found_in;
        out = found_out;
      }
    }
    libusb_free_config_descriptor(config);
  }
  if (interface < 0) {
    libusb_close(handle);
    return badInput("the USB device " + id +
                    " has no vendor interface with a bulk IN and a bulk OUT endpoint: it is not "
                    "a Fringe sync controller");
  }
  libusb_set_auto_detach_kernel_driver(handle, 1);
  if (int r = libusb_claim_interface(handle, interface); r != 0) {
    libusb_close(handle);
    return ioError(
        "cannot claim the sync controller's interface: " +
        std::string(r == LIBUSB_ERROR_BUSY ? "another program is using it" : libusb_strerror(r)));
  }
  // Whatever the device queued before this host came (a gadget keeps its last messages).
  unsigned char stale[512];
  for (int i = 0; i < 64; ++i) {
    int got = 0;
    if (libusb_bulk_transfer(handle, in, stale, sizeof stale, &got, 20) != 0) break;
  }
  UsbDeviceInfo info;
  libusb_device* device = libusb_get_device(handle);
  info.bus = libusb_get_bus_number(device);
  info.address = libusb_get_device_address(device);
  info.speed = speedName(libusb_get_device_speed(device));
  info.manufacturer = stringDescriptor(handle, chosen.iManufacturer);
  info.product = stringDescriptor(handle, chosen.iProduct);
  info.serial = stringDescriptor(handle, chosen.iSerialNumber);
  info.protocol_version = chosen.bcdDevice >> 8;
  handle_ = handle;
  interface_ = interface;
  in_endpoint_ = in;
  out_endpoint_ = out;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    info_ = info;
    error_.clear();
  }
  {
    std::lock_guard<std::mutex> lock(event_mutex_);
    vsync_unwrap_.reset();
    trigger_unwrap_.reset();
    strobe_unwrap_.reset();
    trigger_vsync_unwrap_.reset();
  }
  {
    std::lock_guard<std::mutex> lock(clock_mutex_);
    clock_sync_.reset();
  }
  return Status::ok();
}

void UsbSyncLink::disconnect(const std::string& why) {
  ready_.store(false);
  if (!connected_.exchange(false)) return;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    error_ = why;
    lost_since_ = monotonicNow();
  }
  {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    ++counters_.disconnects;
  }
  reply_cv_.notify_all();
  event_cv_.notify_all();
}

UsbDeviceInfo UsbSyncLink::info() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return info_;
}

std::string UsbSyncLink::lastError() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return ready_.load() ? std::string() : error_;
}

UsbLinkCounters UsbSyncLink::counters() const {
  UsbLinkCounters c;
  {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    c = counters_;
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (!ready_.load() && lost_since_ != MonotonicTime{}) {
    c.sync_lost_s += std::chrono::duration<double>(monotonicNow() - lost_since_).count();
  }
  return c;
}

ClockEstimate UsbSyncLink::clock() const {
  std::lock_guard<std::mutex> lock(clock_mutex_);
  return clock_sync_.estimate();
}

Result<UsbSyncLink::Reply> UsbSyncLink::command(uint8_t kind, uint32_t sequence, uint32_t arg) {
  std::lock_guard<std::mutex> one_at_a_time(command_mutex_);
  if (!connected_.load()) {
    return ioError("the sync controller is disconnected (" + lastError() + ")");
  }
  uint8_t token = next_token_++;
  if (token == 0) token = next_token_++;
  {
    std::lock_guard<std::mutex> lock(reply_mutex_);
    reply_.reset();
    awaited_token_ = token;
  }
  fringe_sync_message m{FRINGE_SYNC_PROTOCOL_VERSION, kind, token, sequence, 0, arg};
  uint8_t bytes[FRINGE_SYNC_MESSAGE_SIZE];
  fringe_sync_encode(&m, bytes);
  const unsigned timeout = timeoutMs(options_.command_timeout_s);
  {
    std::shared_lock<std::shared_mutex> lock(handle_mutex_);
    if (handle_ == nullptr) return ioError("the sync controller is disconnected");
    int sent = 0;
    const int r = libusb_bulk_transfer(handle_, out_endpoint_, bytes, sizeof bytes, &sent, timeout);
    if (r != 0 || sent != int(sizeof bytes)) {
      return ioError(std::string("cannot send a command to the sync controller: ") +
                     (r == LIBUSB_ERROR_TIMEOUT
                          ? "it did not take it within " + std::to_string(timeout) + " ms"
                          : std::string(libusb_strerror(r))));
    }
  }
  std::unique_lock<std::mutex> lock(reply_mutex_);
  const bool answered = reply_cv_.wait_for(lock, std::chrono::milliseconds(timeout), [&] {
    return reply_.has_value() || stopping_.load() || !connected_.load();
  });
  if (!answered || !reply_) {
    if (!connected_.load()) return ioError("the sync controller disconnected during a command");
    return ioError("the sync controller did not answer within " + std::to_string(timeout) +
                   " ms (is it running Fringe's firmware?)");
  }
  Reply reply = *reply_;
  reply_.reset();
  awaited_token_ = 0;
  if (reply.kind == FRINGE_SYNC_REPLY_ACK && reply.arg == FRINGE_SYNC_STATUS_VERSION) {
    return badInput("the sync controller speaks protocol version " +
                    std::to_string(reply.sequence) + ", this Fringe speaks version " +
                    std::to_string(FRINGE_SYNC_PROTOCOL_VERSION) +
                    ": flash the firmware built with this Fringe (build/release/firmware/)");
  }
  return reply;
}

Status UsbSyncLink::commandOk(uint8_t kind, uint32_t sequence, uint32_t arg, const char* what) {
  auto reply = command(kind, sequence, arg);
  if (!reply) return reply.status();
  if (reply->kind != FRINGE_SYNC_REPLY_ACK) {
    return badInput(std::string("the sync controller answered ") + what + " with message kind " +
                    std::to_string(reply->kind));
  }
  if (reply->arg == FRINGE_SYNC_STATUS_BAD_ARGUMENT) {
    return invalidArgument(std::string("the sync controller refused ") + what +
                           ": an argument is outside its limits");
  }
  if (reply->arg != FRINGE_SYNC_STATUS_OK) {
    return badInput(std::string("the sync controller refused ") + what + " (status " +
                    std::to_string(reply->arg) + ")");
  }
  return Status::ok();
}

Status UsbSyncLink::configure(const TriggerConfig& c) {
  if (c.delay_us < FRINGE_SYNC_MIN_DELAY_US || c.delay_us > FRINGE_SYNC_MAX_DELAY_US) {
    return invalidArgument("the trigger delay must be " + std::to_string(FRINGE_SYNC_MIN_DELAY_US) +
                           " to " + std::to_string(FRINGE_SYNC_MAX_DELAY_US) + " us");
  }
  if (c.width_us < FRINGE_SYNC_MIN_WIDTH_US || c.width_us > FRINGE_SYNC_MAX_WIDTH_US) {
    return invalidArgument("the trigger pulse width must be " +
                           std::to_string(FRINGE_SYNC_MIN_WIDTH_US) + " to " +
                           std::to_string(FRINGE_SYNC_MAX_WIDTH_US) + " us");
  }
  if (c.divider < 1 || c.divider > 255)
    return invalidArgument("the trigger divider must be 1 to 255");
  if (c.delay_us + c.width_us >= 32000) {
    return invalidArgument("the trigger delay plus width must stay under 32 ms");
  }
  uint32_t flags = 0;
  if (c.vsync_falling) flags |= FRINGE_SYNC_FLAG_VSYNC_FALLING;
  if (c.strobe) flags |= FRINGE_SYNC_FLAG_STROBE;
  if (c.active_low) flags |= FRINGE_SYNC_FLAG_TRIGGER_ACTIVE_LOW;
  if (c.both_edges) flags |= FRINGE_SYNC_FLAG_BOTH_EDGES;
  const uint32_t arg = c.width_us | (c.divider << 16) | (flags << 24);
  if (Status s = commandOk(FRINGE_SYNC_CMD_CONFIGURE, c.delay_us, arg, "the configuration"); !s) {
    return s;
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  config_ = c;
  return Status::ok();
}

Status UsbSyncLink::start() {
  if (Status s = commandOk(FRINGE_SYNC_CMD_START, 0, 0, "start"); !s) return s;
  {
    std::lock_guard<std::mutex> lock(event_mutex_);
    vsync_unwrap_.reset();
    trigger_unwrap_.reset();
    strobe_unwrap_.reset();
    trigger_vsync_unwrap_.reset();
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  running_ = true;
  return Status::ok();
}

Status UsbSyncLink::stop() {
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    running_ = false;
  }
  return commandOk(FRINGE_SYNC_CMD_STOP, 0, 0, "stop");
}

Result<ClockSample> UsbSyncLink::ping() {
  const MonotonicTime sent = monotonicNow();
  auto reply = command(FRINGE_SYNC_CMD_PING, 0, 0);
  if (!reply) return reply.status();
  if (reply->kind != FRINGE_SYNC_REPLY_PONG) {
    return badInput("the sync controller answered a ping with message kind " +
                    std::to_string(reply->kind));
  }
  ClockSample sample{sent, reply->received, reply->time_us};
  std::lock_guard<std::mutex> lock(clock_mutex_);
  clock_sync_.add(sample);
  return sample;
}

std::size_t UsbSyncLink::readEvents(std::vector<SyncEvent>& out, std::size_t max,
                                    std::chrono::milliseconds wait) {
  out.clear();
  const ClockEstimate estimate = clock();
  std::unique_lock<std::mutex> lock(event_mutex_);
  if (event_count_ == 0 && wait.count() > 0) {
    event_cv_.wait_for(lock, wait, [&] { return event_count_ > 0 || stopping_.load(); });
  }
  while (event_count_ > 0 && out.size() < max) {
    const std::size_t tail = (event_head_ + events_.size() - event_count_) % events_.size();
    SyncEvent e = events_[tail];
    --event_count_;
    if (estimate.valid) e.host_time = estimate.toHost(e.device_us);
    out.push_back(e);
  }
  return out.size();
}

void UsbSyncLink::readerLoop() {
  unsigned char buffer[512];
  while (!stopping_.load()) {
    int got = 0, r = 0;
    {
      std::shared_lock<std::shared_mutex> lock(handle_mutex_);
      if (handle_ == nullptr || !connected_.load()) {
        lock.unlock();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      r = libusb_bulk_transfer(handle_, in_endpoint_, buffer, sizeof buffer, &got, 100);
    }
    if (r == LIBUSB_ERROR_TIMEOUT) continue;
    if (r != 0) {
      disconnect(r == LIBUSB_ERROR_NO_DEVICE
                     ? "the sync controller was unplugged"
                     : std::string("the sync controller stopped answering (USB: ") +
                           libusb_strerror(r) + "): unplugged or reset");
      continue;
    }
    const MonotonicTime received = monotonicNow();
    fringe_sync_message m{};
    if (auto decoded = decodeMessage(buffer, std::size_t(got))) {
      m = *decoded;
    } else if (fringe_sync_decode(buffer, std::size_t(got), &m) != FRINGE_SYNC_ERROR_VERSION ||
               m.kind != FRINGE_SYNC_REPLY_ACK) {
      // Only a version refusal from another protocol version is read (command() reports it).
      std::lock_guard<std::mutex> lock(counters_mutex_);
      ++counters_.malformed;
      continue;
    }
    if (m.kind >= FRINGE_SYNC_REPLY_HELLO && m.kind <= FRINGE_SYNC_REPLY_ACK) {
      {
        std::lock_guard<std::mutex> lock(counters_mutex_);
        ++counters_.replies;
      }
      std::lock_guard<std::mutex> lock(reply_mutex_);
      if (m.token != 0 && m.token == awaited_token_) {
        reply_ = Reply{m.kind, m.token, m.sequence, m.arg, m.time_us, received};
        reply_cv_.notify_all();
      }
      continue;
    }
    if (m.kind == FRINGE_SYNC_EVENT_LOST) {
      std::lock_guard<std::mutex> lock(counters_mutex_);
      counters_.lost_on_device += m.arg;
      continue;
    }
    if (m.kind > FRINGE_SYNC_EVENT_LOST) {  // a command from the device: not ours to take
      std::lock_guard<std::mutex> lock(counters_mutex_);
      ++counters_.malformed;
      continue;
    }
    bool dropped = false;
    {
      std::lock_guard<std::mutex> lock(event_mutex_);
      SyncEvent e;
      e.device_us = m.time_us;
      e.received = received;
      e.host_time = received;
      if (m.kind == FRINGE_SYNC_EVENT_VSYNC) {
        e.kind = SyncEventKind::kVsync;
        e.sequence = vsync_unwrap_.unwrap(m.sequence);
      } else if (m.kind == FRINGE_SYNC_EVENT_TRIGGER) {
        e.kind = SyncEventKind::kTrigger;
        e.sequence = trigger_unwrap_.unwrap(m.sequence);
        e.vsync = trigger_vsync_unwrap_.unwrap(m.arg);
      } else {
        e.kind = SyncEventKind::kStrobe;
        e.sequence = strobe_unwrap_.unwrap(m.sequence);
      }
      events_[event_head_] = e;
      event_head_ = (event_head_ + 1) % events_.size();
      if (event_count_ == events_.size()) {
        dropped = true;  // the oldest was overwritten
      } else {
        ++event_count_;
      }
    }
    event_cv_.notify_one();
    std::lock_guard<std::mutex> lock(counters_mutex_);
    ++counters_.events;
    if (dropped) ++counters_.dropped_on_host;
  }
}

void UsbSyncLink::pingerLoop() {
  auto next = monotonicNow();
  const auto interval = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(options_.ping_interval_s > 0 ? options_.ping_interval_s : 0.2));
  while (!stopping_.load()) {
    next += connected_.load() ? interval : std::chrono::nanoseconds(200000000);
    while (!stopping_.load() && monotonicNow() < next) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (stopping_.load()) break;
    if (connected_.load()) {
      if (options_.ping_interval_s > 0) (void)ping();  // failures show as a disconnect
      continue;
    }
    if (!options_.reconnect) continue;
    {
      std::unique_lock<std::shared_mutex> lock(handle_mutex_);
      if (handle_ != nullptr) {
        libusb_release_interface(handle_, interface_);
        libusb_close(handle_);
        handle_ = nullptr;
      }
      if (!connect()) continue;
    }
    connected_.store(true);
    auto hello = command(FRINGE_SYNC_CMD_HELLO, 0, 0);
    if (!hello) {
      disconnect(hello.status().message());
      continue;
    }
    std::optional<TriggerConfig> config;
    bool running;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      info_.firmware_build = hello->sequence;
      info_.capabilities = hello->arg;
      config = config_;
      running = running_;
    }
    if (config && !configure(*config)) continue;
    if (running && !start()) continue;
    {
      std::lock_guard<std::mutex> state(state_mutex_);
      std::lock_guard<std::mutex> lock(counters_mutex_);
      ++counters_.reconnects;
      counters_.sync_lost_s += std::chrono::duration<double>(monotonicNow() - lost_since_).count();
    }
    ready_.store(true);
  }
}

}  // namespace fringe::sync
