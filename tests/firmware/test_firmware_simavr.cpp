// The ATmega32U4 sync firmware, run unmodified in simavr (the ELF that CI cross-compiles):
// USB enumeration and the vendor protocol through simavr's USB device model, projector VSYNC
// edges driven on the input-capture pin, and the trigger pin's edges timed to the cycle.
//
// What simavr covers: the CPU, Timer 1 (input capture, output compare driving OC1A), INT6, and
// the USB controller's endpoint registers and FIFOs as the firmware sees them. What it does
// not: USB signalling and timing (packets go straight into the endpoint banks, no SOFs, no
// bus-level NAK timing), the PLL, the input-capture noise canceller's delay, and electrical
// pin behaviour. Those are only covered on a real board.
#include <avr_ioport.h>
#include <avr_usb.h>
#include <gtest/gtest.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "fringe/sync_protocol.h"

namespace {

constexpr uint64_t kHz = 16000000;  // the 16 MHz build
constexpr uint64_t kCyclesPerUs = kHz / 1000000;
constexpr uint64_t kPollCycles = 16000;  // the simulated host reads the endpoints every 1 ms

struct Edge {
  uint64_t cycle;
  bool level;
};

// One simulated board with its firmware loaded and running, and a minimal USB host.
class Board {
 public:
  explicit Board(const char* elf_path) {
    elf_firmware_t firmware{};
    if (elf_read_firmware(elf_path, &firmware) != 0) {
      ADD_FAILURE() << "cannot read the firmware " << elf_path;
      return;
    }
    avr_ = avr_make_mcu_by_name("atmega32u4");
    if (avr_ == nullptr) {
      ADD_FAILURE() << "simavr has no atmega32u4";
      return;
    }
    avr_init(avr_);
    avr_->frequency = uint32_t(kHz);
    avr_->log = LOG_ERROR;
    avr_load_firmware(avr_, &firmware);
    // The loader copied them; what elf_read_firmware allocated is ours to free.
    std::free(firmware.flash);
    std::free(firmware.eeprom);
    std::free(firmware.fuse);
    std::free(firmware.lockbits);
    trigger_pin_ = avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN5);
    vsync_pin_ = avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('D'), IOPORT_IRQ_PIN4);
    strobe_pin_ = avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('E'), IOPORT_IRQ_PIN6);
    avr_irq_register_notify(trigger_pin_, &Board::onTriggerPin, this);
    run(2000 * kCyclesPerUs);  // boot: clocks, timers, USB attach
    uint32_t size = 0;
    usb(AVR_IOCTL_USB_RESET, 0, nullptr, size);
    run(100 * kCyclesPerUs);
  }
  ~Board() {
    if (avr_ != nullptr) {
      avr_terminate(avr_);  // frees the core's memories and I/O modules, not the core itself
      std::free(avr_);
    }
  }
  Board(const Board&) = delete;
  Board& operator=(const Board&) = delete;

  bool ok() const { return avr_ != nullptr; }
  uint64_t cycle() const { return avr_->cycle; }

  void runUntil(uint64_t target) {
    while (avr_->cycle < target) {
      const int state = avr_run(avr_);
      if (state == cpu_Done || state == cpu_Crashed) {
        ADD_FAILURE() << "the firmware stopped (state " << state << ") at cycle " << avr_->cycle;
        return;
      }
    }
  }
  void run(uint64_t cycles) { runUntil(avr_->cycle + cycles); }

  void setVsync(bool level) { avr_raise_irq(vsync_pin_, level ? 1 : 0); }
  void setStrobe(bool level) { avr_raise_irq(strobe_pin_, level ? 1 : 0); }
  const std::vector<Edge>& triggerEdges() const { return trigger_edges_; }

  // ---- USB host side ----
  int usb(uint32_t ioctl, uint8_t pipe, uint8_t* data, uint32_t& size) {
    avr_io_usb io{};
    io.pipe = pipe;
    io.sz = size;
    io.buf = data;
    const int result = avr_ioctl(avr_, ioctl, &io);
    size = io.sz;
    return result;
  }

  // A control transfer with an IN data stage (or none when `length` is 0): the setup packet,
  // IN packets until a short one, then the status stage. Empty optional: stalled or timed out.
  std::optional<std::vector<uint8_t>> control(uint8_t request_type, uint8_t request, uint16_t value,
                                              uint16_t index, uint16_t length) {
    uint8_t setup[8] = {request_type,    request,
                        uint8_t(value),  uint8_t(value >> 8),
                        uint8_t(index),  uint8_t(index >> 8),
                        uint8_t(length), uint8_t(length >> 8)};
    uint32_t size = 8;
    if (usb(AVR_IOCTL_USB_SETUP, 0, setup, size) != 0) return std::nullopt;
    std::vector<uint8_t> data;
    for (int tries = 0; tries < 2000; ++tries) {
      run(200);
      uint8_t packet[64];
      size = sizeof packet;
      const int result = usb(AVR_IOCTL_USB_READ, 0, packet, size);
      if (result == AVR_IOCTL_USB_NAK) continue;
      if (result != 0) return std::nullopt;  // stalled
      data.insert(data.end(), packet, packet + size);
      if (length == 0) return data;  // the IN status stage of a no-data request
      if (size < 64 || data.size() >= length) {
        size = 0;
        usb(AVR_IOCTL_USB_WRITE, 0, nullptr, size);  // OUT status stage
        run(2000);
        return data;
      }
    }
    return std::nullopt;
  }

  // Sends one protocol message on the command endpoint (retrying while the device NAKs).
  bool send(const uint8_t* bytes, uint32_t count) {
    std::vector<uint8_t> copy(bytes, bytes + count);
    for (int tries = 0; tries < 1000; ++tries) {
      uint32_t size = count;
      const int result =
          usb(AVR_IOCTL_USB_WRITE, FRINGE_SYNC_EP_COMMANDS & 0x7F, copy.data(), size);
      if (result == 0) return true;
      if (result != AVR_IOCTL_USB_NAK) return false;
      run(1000);
    }
    return false;
  }
  bool send(uint8_t kind, uint8_t token, uint32_t sequence = 0, uint32_t arg = 0) {
    fringe_sync_message m{FRINGE_SYNC_PROTOCOL_VERSION, kind, token, sequence, 0, arg};
    uint8_t bytes[FRINGE_SYNC_MESSAGE_SIZE];
    fringe_sync_encode(&m, bytes);
    return send(bytes, sizeof bytes);
  }

  // Reads what the event endpoint holds now (one message per transfer); nothing: empty.
  std::optional<std::vector<uint8_t>> readRaw() {
    uint8_t packet[64];
    uint32_t size = sizeof packet;
    const int result = usb(AVR_IOCTL_USB_READ, FRINGE_SYNC_EP_EVENTS & 0x7F, packet, size);
    if (result != 0 || size == 0) return std::nullopt;
    return std::vector<uint8_t>(packet, packet + size);
  }

  // Polls for the reply to a command (events that come first are kept in `events`).
  std::optional<fringe_sync_message> reply(uint8_t token, uint64_t timeout_cycles = 400000) {
    const uint64_t end = cycle() + timeout_cycles;
    while (cycle() < end) {
      run(2000);
      while (auto raw = readRaw()) {
        fringe_sync_message m{};
        const int result = fringe_sync_decode(raw->data(), raw->size(), &m);
        EXPECT_EQ(result, FRINGE_SYNC_OK) << "the device sent a malformed message";
        if (m.kind >= FRINGE_SYNC_REPLY_HELLO && m.token == token) return m;
        events.push_back(m);
      }
    }
    return std::nullopt;
  }

  void pollEvents() {
    while (auto raw = readRaw()) {
      fringe_sync_message m{};
      ASSERT_EQ(fringe_sync_decode(raw->data(), raw->size(), &m), FRINGE_SYNC_OK);
      events.push_back(m);
    }
  }

  bool enumerate() {
    auto device = control(0x80, 6, 0x0100, 0, 18);
    if (!device || device->size() != 18) return false;
    device_descriptor = *device;
    if (!control(0x00, 5, 7, 0, 0)) return false;  // SET_ADDRESS 7
    auto head = control(0x80, 6, 0x0200, 0, 9);
    if (!head || head->size() != 9) return false;
    auto config = control(0x80, 6, 0x0200, 0, uint16_t((*head)[2] | ((*head)[3] << 8)));
    if (!config) return false;
    configuration_descriptor = *config;
    return bool(control(0x00, 9, 1, 0, 0));  // SET_CONFIGURATION 1
  }

  std::string stringDescriptor(uint8_t index) {
    auto d = control(0x80, 6, uint16_t(0x0300 | index), 0x0409, 255);
    if (!d || d->size() < 2) return "(none)";
    std::string text;
    for (std::size_t i = 2; i + 1 < d->size(); i += 2) text += char((*d)[i]);
    return text;
  }

  std::vector<fringe_sync_message> events;
  std::vector<uint8_t> device_descriptor, configuration_descriptor;

 private:
  static void onTriggerPin(avr_irq_t*, uint32_t value, void* param) {
    auto* self = static_cast<Board*>(param);
    const bool level = value != 0;
    if (self->trigger_edges_.empty() ? level : self->trigger_edges_.back().level != level) {
      self->trigger_edges_.push_back({self->avr_->cycle, level});
    }
  }

  avr_t* avr_ = nullptr;
  avr_irq_t* trigger_pin_ = nullptr;
  avr_irq_t* vsync_pin_ = nullptr;
  avr_irq_t* strobe_pin_ = nullptr;
  std::vector<Edge> trigger_edges_;
};

uint32_t configureArg(uint32_t width_us, uint32_t divider, uint32_t flags) {
  return width_us | (divider << 16) | (flags << 24);
}

// Runs the board to `target`, reading the event endpoint every millisecond on the way.
void runPolling(Board& board, uint64_t target, uint64_t& next_poll, bool poll) {
  while (board.cycle() < target) {
    board.runUntil(std::min(target, next_poll));
    if (board.cycle() >= next_poll) {
      if (poll) board.pollEvents();
      next_poll += kPollCycles;
    }
  }
}

// Drives `count` VSYNC pulses (high for 100 us) with the given period in cycles, then lets the
// last trigger pulse finish and the queue drain; returns the cycles of the rising edges.
std::vector<uint64_t> driveVsync(Board& board, uint64_t period_cycles, int count,
                                 bool poll = true) {
  std::vector<uint64_t> edges;
  const uint64_t start = board.cycle() + 5000;
  uint64_t next_poll = board.cycle() + kPollCycles;
  for (int k = 0; k < count; ++k) {
    const uint64_t rise = start + uint64_t(k) * period_cycles;
    runPolling(board, rise, next_poll, poll);
    board.setVsync(true);
    edges.push_back(board.cycle());
    runPolling(board, rise + 100 * kCyclesPerUs, next_poll, poll);
    board.setVsync(false);
  }
  runPolling(board, board.cycle() + 40 * kPollCycles, next_poll, poll);
  return edges;
}

class FirmwareTest : public ::testing::Test {
 protected:
  void SetUp() override {
    board_ = std::make_unique<Board>(FRINGE_FIRMWARE_ELF);
    ASSERT_TRUE(board_->ok());
    ASSERT_TRUE(board_->enumerate()) << "USB enumeration failed";
  }
  Board& board() { return *board_; }

  void configureAndStart(uint32_t delay_us, uint32_t width_us, uint32_t divider,
                         uint32_t flags = 0) {
    ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_CONFIGURE, 1, delay_us,
                             configureArg(width_us, divider, flags)));
    auto ack = board().reply(1);
    ASSERT_TRUE(ack);
    ASSERT_EQ(ack->kind, FRINGE_SYNC_REPLY_ACK);
    ASSERT_EQ(ack->arg, uint32_t(FRINGE_SYNC_STATUS_OK));
    ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_START, 2));
    auto started = board().reply(2);
    ASSERT_TRUE(started);
    ASSERT_EQ(started->arg, uint32_t(FRINGE_SYNC_STATUS_OK));
  }

  std::unique_ptr<Board> board_;
};

TEST_F(FirmwareTest, EnumeratesAsTheVendorInterfaceOfTheProtocolHeader) {
  const auto& d = board().device_descriptor;
  EXPECT_EQ(d[4], 0xFF);  // vendor-specific class
  EXPECT_EQ(d[8] | (d[9] << 8), FRINGE_SYNC_USB_VID);
  EXPECT_EQ(d[10] | (d[11] << 8), FRINGE_SYNC_USB_PID);
  EXPECT_EQ(d[13], FRINGE_SYNC_PROTOCOL_VERSION);  // bcdDevice's major byte
  const auto& c = board().configuration_descriptor;
  ASSERT_EQ(c.size(), 32u);
  EXPECT_EQ(c[9 + 5], 0xFF);                    // interface class
  EXPECT_EQ(c[18 + 2], FRINGE_SYNC_EP_EVENTS);  // first endpoint address
  EXPECT_EQ(c[18 + 3], 2);                      // bulk
  EXPECT_EQ(c[25 + 2], FRINGE_SYNC_EP_COMMANDS);
  EXPECT_EQ(c[25 + 3], 2);
  EXPECT_EQ(board().stringDescriptor(1), "Fringe");
  EXPECT_EQ(board().stringDescriptor(2), "Fringe sync ATmega32U4");
  EXPECT_EQ(board().stringDescriptor(3), "FSAVR001");
  // An unknown request is stalled, and the device keeps working after it.
  EXPECT_FALSE(board().control(0x80, 6, 0x0600, 0, 10));  // device qualifier: full speed only
  EXPECT_TRUE(board().control(0x80, 0, 0, 0, 2));         // GET_STATUS
}

TEST_F(FirmwareTest, AnswersHelloPingAndRejectsBadCommands) {
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_HELLO, 9));
  auto hello = board().reply(9);
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->kind, FRINGE_SYNC_REPLY_HELLO);
  EXPECT_EQ(hello->arg & FRINGE_SYNC_CAP_HARDWARE_CAPTURE,
            uint32_t(FRINGE_SYNC_CAP_HARDWARE_CAPTURE));

  // Pings: the device clock advances with simulated time, in microseconds.
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_PING, 10));
  auto first = board().reply(10);
  const uint64_t first_cycle = board().cycle();
  board().run(50000 * kCyclesPerUs);  // 50 ms
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_PING, 11));
  auto second = board().reply(11);
  const uint64_t second_cycle = board().cycle();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(second->kind, FRINGE_SYNC_REPLY_PONG);
  const double device_us = double(second->time_us - first->time_us);
  const double true_us = double(second_cycle - first_cycle) / double(kCyclesPerUs);
  EXPECT_NEAR(device_us, true_us, 300.0);  // the replies are found by 125 us polls

  // A newer host: answered with the device's version.
  fringe_sync_message future{FRINGE_SYNC_PROTOCOL_VERSION + 1, FRINGE_SYNC_CMD_HELLO, 12, 0, 0, 0};
  uint8_t bytes[FRINGE_SYNC_MESSAGE_SIZE];
  fringe_sync_encode(&future, bytes);
  ASSERT_TRUE(board().send(bytes, sizeof bytes));
  auto version = board().reply(12);
  ASSERT_TRUE(version);
  EXPECT_EQ(version->kind, FRINGE_SYNC_REPLY_ACK);
  EXPECT_EQ(version->arg, uint32_t(FRINGE_SYNC_STATUS_VERSION));
  EXPECT_EQ(version->sequence, uint32_t(FRINGE_SYNC_PROTOCOL_VERSION));

  // A delay outside the limits.
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_CONFIGURE, 13, 40000, configureArg(100, 1, 0)));
  auto bad = board().reply(13);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->arg, uint32_t(FRINGE_SYNC_STATUS_BAD_ARGUMENT));

  // Garbage: wrong magic, short message.
  uint8_t garbage[FRINGE_SYNC_MESSAGE_SIZE] = {0x00, FRINGE_SYNC_PROTOCOL_VERSION,
                                               FRINGE_SYNC_CMD_PING};
  ASSERT_TRUE(board().send(garbage, sizeof garbage));
  auto rejected = board().reply(0);
  ASSERT_TRUE(rejected);
  EXPECT_EQ(rejected->arg, uint32_t(FRINGE_SYNC_STATUS_UNKNOWN_COMMAND));
  ASSERT_TRUE(board().send(bytes, 7));
  auto short_one = board().reply(0);
  ASSERT_TRUE(short_one);
  EXPECT_EQ(short_one->arg, uint32_t(FRINGE_SYNC_STATUS_UNKNOWN_COMMAND));

  // Still alive.
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_PING, 14));
  EXPECT_TRUE(board().reply(14));
}

struct TimingFigures {
  double delay_mean_us = 0;
  int64_t delay_min_cycles = 0, delay_max_cycles = 0;
  int64_t width_min_cycles = 0, width_max_cycles = 0;
};

// Pairs each trigger pulse with the vsync edge it follows; checks every figure per pulse.
TimingFigures checkPulses(const std::vector<uint64_t>& vsync, const std::vector<Edge>& edges,
                          uint32_t delay_us, uint32_t width_us, int divider) {
  TimingFigures f;
  std::vector<int64_t> delays, widths;
  for (std::size_t i = 0; i + 1 < edges.size(); i += 2) {
    EXPECT_TRUE(edges[i].level && !edges[i + 1].level) << "pulse " << i / 2 << " is not high-low";
    const std::size_t k = (i / 2) * std::size_t(divider);
    if (k >= vsync.size()) break;
    delays.push_back(int64_t(edges[i].cycle) - int64_t(vsync[k]));
    widths.push_back(int64_t(edges[i + 1].cycle) - int64_t(edges[i].cycle));
  }
  EXPECT_EQ(delays.size(), (vsync.size() + std::size_t(divider) - 1) / std::size_t(divider));
  if (delays.empty()) return f;
  f.delay_min_cycles = *std::min_element(delays.begin(), delays.end());
  f.delay_max_cycles = *std::max_element(delays.begin(), delays.end());
  f.width_min_cycles = *std::min_element(widths.begin(), widths.end());
  f.width_max_cycles = *std::max_element(widths.begin(), widths.end());
  double sum = 0;
  for (auto d : delays) sum += double(d);
  f.delay_mean_us = sum / double(delays.size()) / double(kCyclesPerUs);
  // The edge is captured to a 0.5 us (8-cycle) timer tick and the pulse is generated on
  // ticks, its edge one tick after the match: the delay is the nominal one plus 8 less the
  // edge's phase within its tick, i.e. nominal + 1..8 cycles (+1 for the simulated host's
  // edge landing after an instruction). Nothing else may vary: no interrupt latency.
  const int64_t nominal = int64_t(delay_us) * int64_t(kCyclesPerUs);
  EXPECT_GE(f.delay_min_cycles, nominal);
  EXPECT_LE(f.delay_max_cycles, nominal + 10);
  EXPECT_LE(f.delay_max_cycles - f.delay_min_cycles, 9) << "jitter beyond one timer tick";
  const int64_t width = int64_t(width_us) * int64_t(kCyclesPerUs);
  EXPECT_GE(f.width_min_cycles, width - 2);
  EXPECT_LE(f.width_max_cycles, width + 2);
  return f;
}

void printFigures(const char* what, uint32_t delay_us, uint32_t width_us, const TimingFigures& f) {
  std::printf(
      "simavr %s: trigger delay nominal %u us, measured mean %.3f us, range %+lld..%+lld cycles "
      "(%.3f us peak-to-peak jitter); width nominal %u us, measured %lld..%lld cycles\n",
      what, delay_us, f.delay_mean_us,
      static_cast<long long>(f.delay_min_cycles - int64_t(delay_us * kCyclesPerUs)),
      static_cast<long long>(f.delay_max_cycles - int64_t(delay_us * kCyclesPerUs)),
      double(f.delay_max_cycles - f.delay_min_cycles) / double(kCyclesPerUs), width_us,
      static_cast<long long>(f.width_min_cycles), static_cast<long long>(f.width_max_cycles));
}

// Checks the event stream against the driven edges: every vsync and trigger reported once, in
// order, numbered from 0, with device times that match the simulated clock.
void checkEvents(const std::vector<fringe_sync_message>& events, const std::vector<uint64_t>& vsync,
                 uint32_t delay_us, int divider) {
  std::vector<fringe_sync_message> vs, triggers;
  for (const auto& e : events) {
    EXPECT_NE(e.kind, FRINGE_SYNC_EVENT_LOST) << "events were lost";
    if (e.kind == FRINGE_SYNC_EVENT_VSYNC) vs.push_back(e);
    if (e.kind == FRINGE_SYNC_EVENT_TRIGGER) triggers.push_back(e);
  }
  ASSERT_EQ(vs.size(), vsync.size());
  // The device clock's zero, in cycles, from the first edge.
  const double zero = double(vsync[0]) - double(vs[0].time_us) * double(kCyclesPerUs);
  for (std::size_t k = 0; k < vs.size(); ++k) {
    EXPECT_EQ(vs[k].sequence, uint32_t(k));
    const double expected_us = (double(vsync[k]) - zero) / double(kCyclesPerUs);
    EXPECT_NEAR(double(vs[k].time_us), expected_us, 1.0) << "vsync " << k;
  }
  ASSERT_EQ(triggers.size(), (vsync.size() + std::size_t(divider) - 1) / std::size_t(divider));
  for (std::size_t k = 0; k < triggers.size(); ++k) {
    EXPECT_EQ(triggers[k].sequence, uint32_t(k));
    EXPECT_EQ(triggers[k].arg, uint32_t(k * std::size_t(divider)));
    const auto& from = vs[k * std::size_t(divider)];
    EXPECT_NEAR(double(triggers[k].time_us), double(from.time_us + delay_us), 1.0);
  }
}

TEST_F(FirmwareTest, TriggersAFixedDelayAfterEachVsyncAt60Hz) {
  configureAndStart(2000, 500, 1);
  board().events.clear();
  // 60 Hz: 266,666.7 cycles; an odd period walks the edge through every phase of a tick.
  const auto vsync = driveVsync(board(), 266667, 60);
  const auto f = checkPulses(vsync, board().triggerEdges(), 2000, 500, 1);
  printFigures("60 Hz", 2000, 500, f);
  checkEvents(board().events, vsync, 2000, 1);
}

TEST_F(FirmwareTest, TriggersEveryOtherVsyncAt240Hz) {
  configureAndStart(1000, 100, 2);
  board().events.clear();
  const auto vsync = driveVsync(board(), 66667, 240);
  const auto f = checkPulses(vsync, board().triggerEdges(), 1000, 100, 2);
  printFigures("240 Hz, every 2nd", 1000, 100, f);
  checkEvents(board().events, vsync, 1000, 2);
}

// A photodiode on the projector's sync patch (white on even flips, black on odd ones): the
// input toggles once per flip, and with BOTH_EDGES every edge is a frame.
TEST_F(FirmwareTest, BothEdgesMakeEveryToggleOfASyncPatchAFrame) {
  configureAndStart(2000, 200, 1, FRINGE_SYNC_FLAG_BOTH_EDGES);
  board().events.clear();
  std::vector<uint64_t> edges;
  uint64_t next_poll = board().cycle() + kPollCycles;
  const uint64_t start = board().cycle() + 5000;
  bool level = false;
  for (int k = 0; k < 40; ++k) {
    runPolling(board(), start + uint64_t(k) * 266667, next_poll, true);
    level = !level;
    board().setVsync(level);
    edges.push_back(board().cycle());
  }
  runPolling(board(), board().cycle() + 40 * kPollCycles, next_poll, true);
  const auto f = checkPulses(edges, board().triggerEdges(), 2000, 200, 1);
  printFigures("sync patch, both edges", 2000, 200, f);
  checkEvents(board().events, edges, 2000, 1);
}

TEST_F(FirmwareTest, StopsTriggeringOnStopAndRestartsCountsOnStart) {
  configureAndStart(1000, 100, 1);
  driveVsync(board(), 266667, 5);
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_STOP, 3));
  ASSERT_TRUE(board().reply(3));
  const std::size_t pulses_before = board().triggerEdges().size();
  EXPECT_EQ(pulses_before, 10u);
  board().events.clear();
  driveVsync(board(), 266667, 5);
  EXPECT_EQ(board().triggerEdges().size(), pulses_before) << "pulses while stopped";
  EXPECT_TRUE(board().events.empty()) << "events while stopped";
  ASSERT_TRUE(board().send(FRINGE_SYNC_CMD_START, 4));
  ASSERT_TRUE(board().reply(4));
  board().events.clear();
  const auto vsync = driveVsync(board(), 266667, 3);
  checkEvents(board().events, vsync, 1000, 1);
}

TEST_F(FirmwareTest, ReportsStrobeEdgesWhenAsked) {
  configureAndStart(1000, 100, 1, FRINGE_SYNC_FLAG_STROBE);
  board().events.clear();
  std::vector<uint64_t> strobes;
  for (int k = 0; k < 5; ++k) {
    board().run(3000 * kCyclesPerUs);
    board().setStrobe(true);
    strobes.push_back(board().cycle());
    board().run(200 * kCyclesPerUs);
    board().setStrobe(false);
    board().pollEvents();
  }
  for (int i = 0; i < 10; ++i) {
    board().run(kPollCycles);
    board().pollEvents();
  }
  std::vector<fringe_sync_message> seen;
  for (const auto& e : board().events) {
    if (e.kind == FRINGE_SYNC_EVENT_STROBE) seen.push_back(e);
  }
  ASSERT_EQ(seen.size(), strobes.size());
  for (std::size_t k = 1; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].sequence, uint32_t(k));
    const double true_us = double(strobes[k] - strobes[0]) / double(kCyclesPerUs);
    EXPECT_NEAR(double(seen[k].time_us - seen[0].time_us), true_us, 3.0);  // interrupt latency
  }
}

TEST_F(FirmwareTest, CountsEventsLostWhileTheHostDoesNotRead) {
  configureAndStart(1000, 100, 1);
  board().events.clear();
  // 40 edges at 240 Hz with nobody reading: the 16-entry queue (plus one in the endpoint)
  // overflows and the device says how many it dropped.
  const auto vsync = driveVsync(board(), 66667, 40, /*poll=*/false);
  for (int i = 0; i < 200; ++i) {
    board().run(kPollCycles / 4);
    board().pollEvents();
  }
  uint32_t lost = 0;
  std::size_t delivered = 0;
  for (const auto& e : board().events) {
    if (e.kind == FRINGE_SYNC_EVENT_LOST) lost += e.arg;
    if (e.kind == FRINGE_SYNC_EVENT_VSYNC || e.kind == FRINGE_SYNC_EVENT_TRIGGER) ++delivered;
  }
  EXPECT_GT(lost, 0u);
  EXPECT_EQ(delivered + lost, vsync.size() * 2) << "every event is either delivered or counted";
}

}  // namespace
