// The sync controller protocol (firmware/include/fringe/sync_protocol.h, compiled here as
// C++ as the host and the gadget use it; the firmware compiles the same header as C): every
// kind round trips with extreme field values, and every malformed message is refused with
// the reason.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "fringe/sync/protocol.h"

namespace fringe::sync {
namespace {

Message message(uint8_t kind, uint8_t token, uint32_t sequence, uint64_t time_us, uint32_t arg) {
  return Message{FRINGE_SYNC_PROTOCOL_VERSION, kind, token, sequence, time_us, arg};
}

TEST(SyncProtocol, EveryKindRoundTripsWithExtremeValues) {
  const uint8_t kinds[] = {
      FRINGE_SYNC_EVENT_VSYNC, FRINGE_SYNC_EVENT_TRIGGER, FRINGE_SYNC_EVENT_STROBE,
      FRINGE_SYNC_EVENT_LOST,  FRINGE_SYNC_REPLY_HELLO,   FRINGE_SYNC_REPLY_PONG,
      FRINGE_SYNC_REPLY_ACK,   FRINGE_SYNC_CMD_HELLO,     FRINGE_SYNC_CMD_START,
      FRINGE_SYNC_CMD_STOP,    FRINGE_SYNC_CMD_PING};
  const uint64_t times[] = {0, 1, 0xFFFFFFFFull, 0x100000000ull,
                            std::numeric_limits<uint64_t>::max()};
  for (uint8_t kind : kinds) {
    const bool event = kind <= FRINGE_SYNC_EVENT_LOST;
    for (uint64_t t : times) {
      const Message m = message(kind, event ? 0 : 0xFE, 0xFFFFFFFFu, t, 0x80000001u);
      const MessageBytes bytes = encodeMessage(m);
      auto back = decodeMessage(bytes.data(), bytes.size());
      ASSERT_TRUE(back) << messageKindName(kind) << ": " << back.status().message();
      EXPECT_EQ(back->kind, kind);
      EXPECT_EQ(back->token, m.token);
      EXPECT_EQ(back->sequence, m.sequence);
      EXPECT_EQ(back->time_us, t);
      EXPECT_EQ(back->arg, m.arg);
    }
  }
  // The byte layout itself (little-endian, documented offsets), so the firmware's C build and
  // this one cannot disagree without a test noticing.
  const MessageBytes b = encodeMessage(
      message(FRINGE_SYNC_EVENT_TRIGGER, 0, 0x04030201u, 0x0C0B0A0908070605ull, 0x100F0E0Du));
  const uint8_t expected[FRINGE_SYNC_MESSAGE_SIZE] = {FRINGE_SYNC_MAGIC,
                                                      FRINGE_SYNC_PROTOCOL_VERSION,
                                                      FRINGE_SYNC_EVENT_TRIGGER,
                                                      0,
                                                      1,
                                                      2,
                                                      3,
                                                      4,
                                                      5,
                                                      6,
                                                      7,
                                                      8,
                                                      9,
                                                      10,
                                                      11,
                                                      12,
                                                      13,
                                                      14,
                                                      15,
                                                      16};
  EXPECT_EQ(std::memcmp(b.data(), expected, sizeof expected), 0);
}

TEST(SyncProtocol, ConfigureIsCheckedAgainstTheFirmwareLimits) {
  auto configure = [](uint32_t delay, uint32_t width, uint32_t divider) {
    const MessageBytes b =
        encodeMessage(message(FRINGE_SYNC_CMD_CONFIGURE, 1, delay, 0, width | (divider << 16)));
    return decodeMessage(b.data(), b.size());
  };
  EXPECT_TRUE(configure(50, 10, 1));
  EXPECT_TRUE(configure(30000, 1000, 255));
  EXPECT_FALSE(configure(49, 100, 1));
  EXPECT_FALSE(configure(30001, 100, 1));
  EXPECT_FALSE(configure(1000, 9, 1));
  EXPECT_FALSE(configure(1000, 10001, 1));
  EXPECT_FALSE(configure(1000, 100, 0));
  auto too_long = configure(25000, 7000, 1);  // 32 ms: past the firmware's 16-bit timer
  ASSERT_FALSE(too_long);
  EXPECT_EQ(too_long.status().message(), "sync configure with a field outside its limits");
}

TEST(SyncProtocol, MalformedMessagesAreRefusedWithTheReason) {
  MessageBytes b = encodeMessage(message(FRINGE_SYNC_CMD_PING, 3, 0, 0, 0));
  auto short_one = decodeMessage(b.data(), 7);
  ASSERT_FALSE(short_one);
  EXPECT_EQ(short_one.status().message(), "sync message of 7 bytes (a message is 20)");
  uint8_t longer[21] = {};
  std::memcpy(longer, b.data(), b.size());
  EXPECT_FALSE(decodeMessage(longer, sizeof longer));

  MessageBytes magic = b;
  magic[0] = 0x00;
  EXPECT_NE(decodeMessage(magic.data(), magic.size()).status().message().find("magic"),
            std::string::npos);

  MessageBytes future = b;
  future[1] = FRINGE_SYNC_PROTOCOL_VERSION + 1;
  EXPECT_EQ(decodeMessage(future.data(), future.size()).status().message(),
            "sync message of protocol version 2 (this Fringe speaks 1)");
  // The raw decoder still fills the version and kind in, so a device can answer in kind.
  fringe_sync_message raw{};
  EXPECT_EQ(fringe_sync_decode(future.data(), future.size(), &raw), FRINGE_SYNC_ERROR_VERSION);
  EXPECT_EQ(raw.kind, FRINGE_SYNC_CMD_PING);
  EXPECT_EQ(raw.token, 3);

  for (int kind : {0, 5, 15, 19, 31, 37, 255}) {
    MessageBytes unknown = b;
    unknown[2] = uint8_t(kind);
    auto r = decodeMessage(unknown.data(), unknown.size());
    ASSERT_FALSE(r) << kind;
    EXPECT_EQ(r.status().message(), "sync message of unknown kind " + std::to_string(kind));
  }
  MessageBytes event_with_token = encodeMessage(message(FRINGE_SYNC_EVENT_VSYNC, 0, 1, 2, 0));
  event_with_token[3] = 9;
  EXPECT_FALSE(decodeMessage(event_with_token.data(), event_with_token.size()));
}

}  // namespace
}  // namespace fringe::sync

namespace fringe::sync {
namespace {

// The shipped udev rule must name the id the firmware and the gadget enumerate with.
TEST(SyncProtocol, TheUdevRuleNamesTheProtocolsUsbId) {
  std::ifstream in(FRINGE_SOURCE_DIR "/tools/udev/60-fringe-sync.rules");
  ASSERT_TRUE(in) << "tools/udev/60-fringe-sync.rules is missing";
  std::string rule, line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') rule += line;
  }
  char vid[64], pid[64];
  std::snprintf(vid, sizeof vid, "ATTR{idVendor}==\"%04x\"", FRINGE_SYNC_USB_VID);
  std::snprintf(pid, sizeof pid, "ATTR{idProduct}==\"%04x\"", FRINGE_SYNC_USB_PID);
  EXPECT_NE(rule.find(vid), std::string::npos) << rule;
  EXPECT_NE(rule.find(pid), std::string::npos) << rule;
  EXPECT_NE(rule.find("SUBSYSTEM==\"usb\""), std::string::npos);
  EXPECT_NE(rule.find("TAG+=\"uaccess\""), std::string::npos);
}

}  // namespace
}  // namespace fringe::sync
