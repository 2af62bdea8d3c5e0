/* The sync controller protocol, shared by the firmware (firmware/avr, C99 on an ATmega32U4),
 * the Linux gadget controller (sync/gadget) and the host link (sync/usb_link).
 *
 * Transport: one USB vendor interface (class 0xFF) with two bulk endpoints. The device sends
 * events and replies on FRINGE_SYNC_EP_EVENTS (IN); the host sends commands on
 * FRINGE_SYNC_EP_COMMANDS (OUT). Every message is exactly FRINGE_SYNC_MESSAGE_SIZE bytes, one
 * message per transfer: the size is below every endpoint's packet size, so each message is
 * one short packet and no zero-length packets are ever needed.
 *
 * Layout (all little-endian):
 *   [0]      magic    FRINGE_SYNC_MAGIC
 *   [1]      version  FRINGE_SYNC_PROTOCOL_VERSION of the sender
 *   [2]      kind     FRINGE_SYNC_EVENT_*, FRINGE_SYNC_REPLY_* or FRINGE_SYNC_CMD_*
 *   [3]      token    commands: chosen by the host; replies echo it; events: 0
 *   [4..7]   sequence u32, meaning per kind
 *   [8..15]  time_us  u64, the device's free-running microsecond clock (from power-up)
 *   [16..19] arg      u32, meaning per kind
 *
 * Kinds and their fields:
 *   EVENT_VSYNC     sequence: projector frame edges seen since START (from 0); time_us: the
 *                   edge, captured in hardware (timer input capture).
 *   EVENT_TRIGGER   sequence: trigger pulses since START; time_us: the pulse's leading edge;
 *                   arg: the vsync sequence it was scheduled from.
 *   EVENT_STROBE    sequence: camera strobe edges since START; time_us: the edge.
 *   EVENT_LOST      arg: events the device dropped because the host did not read them (its
 *                   queue was full); sequence numbers above show which.
 *   REPLY_HELLO     sequence: firmware build number; arg: FRINGE_SYNC_CAP_* bits; time_us: now.
 *   REPLY_PONG      time_us: the device clock when the ping was handled (for clock sync).
 *   REPLY_ACK       arg: FRINGE_SYNC_STATUS_*; sequence: the version the device speaks.
 *   CMD_HELLO       (no fields)
 *   CMD_CONFIGURE   sequence: trigger delay after the vsync edge, us; arg: bits 0-15 pulse
 *                   width in us, bits 16-23 divider (trigger on every Nth vsync, 1-255), bits
 *                   24-31 FRINGE_SYNC_FLAG_* bits.
 *   CMD_START       starts counting edges and triggering (counters restart at 0).
 *   CMD_STOP        stops; the trigger output is left inactive.
 *   CMD_PING        (no fields); answered at once with REPLY_PONG.
 * A message whose version differs from the device's is answered with REPLY_ACK carrying
 * FRINGE_SYNC_STATUS_VERSION and the device's version, and is otherwise ignored.
 *
 * The functions below compile warning-free as C and as C++ (FRINGE_SYNC_U8/U32 are the
 * narrowing conversions, spelled for each language). */
#ifndef FRINGE_SYNC_PROTOCOL_H
#define FRINGE_SYNC_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#define FRINGE_SYNC_PROTOCOL_VERSION 1
#define FRINGE_SYNC_MAGIC 0xF5
#define FRINGE_SYNC_MESSAGE_SIZE 20

/* pid.codes' open-source VID with its test PID; override on the host with --sync-usb VID:PID. */
#define FRINGE_SYNC_USB_VID 0x1209
#define FRINGE_SYNC_USB_PID 0x0001
#define FRINGE_SYNC_EP_EVENTS 0x81
#define FRINGE_SYNC_EP_COMMANDS 0x02

#define FRINGE_SYNC_EVENT_VSYNC 1
#define FRINGE_SYNC_EVENT_TRIGGER 2
#define FRINGE_SYNC_EVENT_STROBE 3
#define FRINGE_SYNC_EVENT_LOST 4
#define FRINGE_SYNC_REPLY_HELLO 16
#define FRINGE_SYNC_REPLY_PONG 17
#define FRINGE_SYNC_REPLY_ACK 18
#define FRINGE_SYNC_CMD_HELLO 32
#define FRINGE_SYNC_CMD_CONFIGURE 33
#define FRINGE_SYNC_CMD_START 34
#define FRINGE_SYNC_CMD_STOP 35
#define FRINGE_SYNC_CMD_PING 36

#define FRINGE_SYNC_STATUS_OK 0
#define FRINGE_SYNC_STATUS_BAD_ARGUMENT 1
#define FRINGE_SYNC_STATUS_UNKNOWN_COMMAND 2
#define FRINGE_SYNC_STATUS_VERSION 3

#define FRINGE_SYNC_FLAG_VSYNC_FALLING \
  0x01 /* the frame edge is the falling one (VGA VSYNC is often active low) */
#define FRINGE_SYNC_FLAG_STROBE 0x02 /* report the camera's strobe output */
#define FRINGE_SYNC_FLAG_TRIGGER_ACTIVE_LOW 0x04
#define FRINGE_SYNC_FLAG_BOTH_EDGES 0x08 /* every edge is a frame (a photodiode on a patch that toggles each flip) */

#define FRINGE_SYNC_CAP_TRIGGER 0x01
#define FRINGE_SYNC_CAP_STROBE 0x02
#define FRINGE_SYNC_CAP_HARDWARE_CAPTURE \
  0x04 /* edges timed by a hardware timer (not by software) */

/* Limits the firmware enforces (REPLY_ACK with BAD_ARGUMENT outside them). */
#define FRINGE_SYNC_MIN_DELAY_US 50
#define FRINGE_SYNC_MAX_DELAY_US 30000
#define FRINGE_SYNC_MIN_WIDTH_US 10
#define FRINGE_SYNC_MAX_WIDTH_US 10000

/* fringe_sync_decode's results. */
#define FRINGE_SYNC_OK 0
#define FRINGE_SYNC_ERROR_SIZE (-1)
#define FRINGE_SYNC_ERROR_MAGIC (-2)
#define FRINGE_SYNC_ERROR_VERSION (-3)
#define FRINGE_SYNC_ERROR_KIND (-4)
#define FRINGE_SYNC_ERROR_FIELD (-5)

struct fringe_sync_message {
  uint8_t version;
  uint8_t kind;
  uint8_t token;
  uint32_t sequence;
  uint64_t time_us;
  uint32_t arg;
};

#ifdef __cplusplus
#define FRINGE_SYNC_U8(x) static_cast<uint8_t>(x)
#define FRINGE_SYNC_U32(x) static_cast<uint32_t>(x)
#else
#define FRINGE_SYNC_U8(x) ((uint8_t)(x))
#define FRINGE_SYNC_U32(x) ((uint32_t)(x))
#endif

static inline void fringe_sync_put32(uint8_t* p, uint32_t v) {
  p[0] = FRINGE_SYNC_U8(v & 0xFFu);
  p[1] = FRINGE_SYNC_U8((v >> 8) & 0xFFu);
  p[2] = FRINGE_SYNC_U8((v >> 16) & 0xFFu);
  p[3] = FRINGE_SYNC_U8((v >> 24) & 0xFFu);
}

static inline uint32_t fringe_sync_get32(const uint8_t* p) {
  return p[0] | (p[1] * 0x100u) | (p[2] * 0x10000u) | (p[3] * 0x1000000u);
}

/* Writes the message into out[FRINGE_SYNC_MESSAGE_SIZE]; the version written is the
 * message's own (set it to FRINGE_SYNC_PROTOCOL_VERSION). */
static inline void fringe_sync_encode(const struct fringe_sync_message* m, uint8_t* out) {
  uint32_t low = FRINGE_SYNC_U32(m->time_us & 0xFFFFFFFFu);
  uint32_t high = FRINGE_SYNC_U32(m->time_us >> 32);
  out[0] = FRINGE_SYNC_MAGIC;
  out[1] = m->version;
  out[2] = m->kind;
  out[3] = m->token;
  fringe_sync_put32(out + 4, m->sequence);
  fringe_sync_put32(out + 8, low);
  fringe_sync_put32(out + 12, high);
  fringe_sync_put32(out + 16, m->arg);
}

static inline int fringe_sync_known_kind(uint8_t kind) {
  return (kind >= FRINGE_SYNC_EVENT_VSYNC && kind <= FRINGE_SYNC_EVENT_LOST) ||
         (kind >= FRINGE_SYNC_REPLY_HELLO && kind <= FRINGE_SYNC_REPLY_ACK) ||
         (kind >= FRINGE_SYNC_CMD_HELLO && kind <= FRINGE_SYNC_CMD_PING);
}

/* Decodes one message. The fields are filled as far as they were read; on
 * FRINGE_SYNC_ERROR_VERSION the version and kind are valid (so a peer can answer in kind).
 * Field checks: events carry token 0; CONFIGURE's delay, width and divider within the limits
 * above (FRINGE_SYNC_ERROR_FIELD otherwise). */
static inline int fringe_sync_decode(const uint8_t* in, size_t size,
                                     struct fringe_sync_message* m) {
  uint64_t high;
  uint32_t width, divider;
  if (size != FRINGE_SYNC_MESSAGE_SIZE) return FRINGE_SYNC_ERROR_SIZE;
  if (in[0] != FRINGE_SYNC_MAGIC) return FRINGE_SYNC_ERROR_MAGIC;
  m->version = in[1];
  m->kind = in[2];
  m->token = in[3];
  m->sequence = fringe_sync_get32(in + 4);
  high = fringe_sync_get32(in + 12);
  m->time_us = fringe_sync_get32(in + 8) | (high << 32);
  m->arg = fringe_sync_get32(in + 16);
  if (m->version != FRINGE_SYNC_PROTOCOL_VERSION) return FRINGE_SYNC_ERROR_VERSION;
  if (!fringe_sync_known_kind(m->kind)) return FRINGE_SYNC_ERROR_KIND;
  if (m->kind <= FRINGE_SYNC_EVENT_LOST && m->token != 0) return FRINGE_SYNC_ERROR_FIELD;
  if (m->kind == FRINGE_SYNC_CMD_CONFIGURE) {
    width = m->arg & 0xFFFFu;
    divider = (m->arg >> 16) & 0xFFu;
    if (m->sequence < FRINGE_SYNC_MIN_DELAY_US || m->sequence > FRINGE_SYNC_MAX_DELAY_US ||
        width < FRINGE_SYNC_MIN_WIDTH_US || width > FRINGE_SYNC_MAX_WIDTH_US || divider < 1 ||
        m->sequence + width >= 32000u) {
      return FRINGE_SYNC_ERROR_FIELD;
    }
  }
  return FRINGE_SYNC_OK;
}

#endif /* FRINGE_SYNC_PROTOCOL_H */
