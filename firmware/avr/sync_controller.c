/* Fringe sync controller for the ATmega32U4 (Arduino Leonardo, Pro Micro, ...).
 *
 * What it does: timestamps every projector frame edge on the VSYNC pin with Timer 1's input
 * capture (no software latency in the timestamp), schedules a camera trigger pulse a fixed
 * delay after it with Timer 1's output compare (both pulse edges are set by the timer
 * hardware, so delay and width carry no interrupt jitter), optionally timestamps the
 * camera's strobe output, and reports everything over a USB vendor interface in the protocol
 * of fringe/sync_protocol.h. Commands: hello, configure, start, stop, ping (clock sync).
 *
 * Pins (Leonardo / Pro Micro labels):
 *   VSYNC in   PD4 / ICP1   digital 4   projector VGA VSYNC (through a 1k resistor) or a
 *                                       photodiode comparator on the pattern's marker patch
 *   TRIGGER    PB5 / OC1A   digital 9   to the camera's trigger input (opto-isolated if the
 *                                       camera wants more than 5 V logic)
 *   STROBE in  PE6 / INT6   digital 7   the camera's exposure/strobe output (optional)
 *   GND        common ground with the projector's VGA ground and the camera's I/O ground
 *
 * Clock: Timer 1 runs at F_CPU/8 (2 MHz at 16 MHz: 0.5 us ticks), extended to 48 bits by its
 * overflow interrupt; reported times are microseconds since power-up.
 *
 * USB is polled from the main loop (no USB interrupts), so the timer interrupts are the only
 * ones and their latency only delays the bookkeeping, never the captured or generated edges. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <stdint.h>

#include "fringe/sync_protocol.h"

#ifndef F_CPU
#error "F_CPU must be defined (16000000 for a 5 V board, 8000000 for a 3.3 V Pro Micro)"
#endif
#if F_CPU == 16000000
#define TICKS_PER_US 2u
#define TICK_SHIFT 1
#elif F_CPU == 8000000
#define TICKS_PER_US 1u
#define TICK_SHIFT 0
#else
#error "F_CPU must be 16000000 or 8000000"
#endif

#ifndef FRINGE_FIRMWARE_BUILD
#define FRINGE_FIRMWARE_BUILD 1
#endif

/* ---- Event queue: filled by the interrupts, drained by the main loop ---------------------- */

struct event {
  uint8_t kind;
  uint32_t sequence;
  uint64_t ticks;
  uint32_t arg;
};

#define QUEUE_SIZE 16 /* a power of two; 16 events is over 100 ms of edges at 60 Hz */
static struct event queue[QUEUE_SIZE];
static volatile uint8_t queue_head, queue_tail; /* head: next to write (ISR); tail: next to read */
static volatile uint32_t events_lost;

/* Call with interrupts disabled (from an ISR). */
static void push_event(uint8_t kind, uint32_t sequence, uint64_t ticks, uint32_t arg) {
  uint8_t next = (queue_head + 1) & (QUEUE_SIZE - 1);
  if (next == queue_tail) {
    ++events_lost;
    return;
  }
  queue[queue_head].kind = kind;
  queue[queue_head].sequence = sequence;
  queue[queue_head].ticks = ticks;
  queue[queue_head].arg = arg;
  queue_head = next;
}

/* ---- Timer 1: clock, capture, trigger ------------------------------------------------------ */

static volatile uint32_t overflows; /* the high 32 bits of the 48-bit tick count */

static uint8_t running;
static uint8_t flags;
static uint16_t delay_ticks = 1000u * TICKS_PER_US; /* 1 ms */
static uint16_t width_ticks = 100u * TICKS_PER_US;
static uint8_t divider = 1;
static uint8_t divider_count;
static uint32_t vsync_sequence, trigger_sequence, strobe_sequence;

enum pulse_state { PULSE_IDLE, PULSE_LEADING, PULSE_TRAILING };
static volatile uint8_t pulse;
static uint32_t pulse_vsync;
static uint64_t pulse_start_ticks;

ISR(TIMER1_OVF_vect) {
  ++overflows;
}

/* The full tick count of a 16-bit timer value read in an interrupt, allowing for an overflow
 * that is pending but not yet counted (the value then belongs to the next period). */
static uint64_t extend(uint16_t value) {
  uint32_t high = overflows;
  if ((TIFR1 & _BV(TOV1)) && value < 0x8000u) ++high;
  return ((uint64_t)high << 16) | value;
}

static uint64_t now_ticks(void) {
  uint8_t sreg = SREG;
  cli();
  uint16_t value = TCNT1;
  uint64_t ticks = extend(value);
  SREG = sreg;
  return ticks;
}

/* The trigger pulse is two compare matches in toggle mode: the first drives the pin active,
 * the second (OCR1A moved on by the width) back to inactive; then the compare unit is
 * disconnected and PORTB5 holds the inactive level until the next pulse. Toggle mode (rather
 * than set/clear) leaves the output latch where it started after every pulse, and a
 * disconnected unit ignores the matches that come round with every timer wrap. */
static void compare_output(uint8_t connected) {
  if (connected) {
    TCCR1A = (TCCR1A & (uint8_t) ~(_BV(COM1A1) | _BV(COM1A0))) | _BV(COM1A0);
  } else {
    TCCR1A &= (uint8_t) ~(_BV(COM1A1) | _BV(COM1A0));
  }
}

static void trigger_idle(void) {
  TIMSK1 &= (uint8_t)~_BV(OCIE1A);
  compare_output(0);
  if (flags & FRINGE_SYNC_FLAG_TRIGGER_ACTIVE_LOW) {
    PORTB |= _BV(PB5);
  } else {
    PORTB &= (uint8_t)~_BV(PB5);
  }
  pulse = PULSE_IDLE;
}

/* Puts the output latch at the inactive level (after reset it is 0: right for active high). A
 * forced compare in toggle mode flips it without waiting for a match. */
static void set_latch_inactive(void) {
  static uint8_t latch_high;
  uint8_t want_high = (flags & FRINGE_SYNC_FLAG_TRIGGER_ACTIVE_LOW) != 0;
  if (latch_high != want_high) {
    compare_output(1);
    TCCR1C = _BV(FOC1A);
    compare_output(0);
    latch_high = want_high;
  }
}

ISR(TIMER1_CAPT_vect) {
  uint16_t captured = ICR1;
  uint64_t ticks = extend(captured);
  if (flags & FRINGE_SYNC_FLAG_BOTH_EDGES) {
    /* Catch the opposite edge next: a changed edge select must be followed by clearing ICF1. */
    TCCR1B ^= _BV(ICES1);
    TIFR1 = _BV(ICF1);
  }
  if (!running) return;
  uint32_t sequence = vsync_sequence++;
  push_event(FRINGE_SYNC_EVENT_VSYNC, sequence, ticks, 0);
  if (++divider_count < divider) return;
  divider_count = 0;
  if (pulse != PULSE_IDLE) return; /* the previous pulse is still going: this edge is skipped */
  OCR1A = captured + delay_ticks;  /* written while the unit is disconnected */
  compare_output(1);
  TIFR1 = _BV(OCF1A);
  TIMSK1 |= _BV(OCIE1A);
  pulse = PULSE_LEADING;
  pulse_vsync = sequence;
  pulse_start_ticks = ticks + delay_ticks;
}

ISR(TIMER1_COMPA_vect) {
  if (pulse == PULSE_LEADING) {
    /* The timer has just driven the leading edge; schedule the trailing one. */
    OCR1A += width_ticks;
    pulse = PULSE_TRAILING;
    push_event(FRINGE_SYNC_EVENT_TRIGGER, trigger_sequence++, pulse_start_ticks, pulse_vsync);
  } else {
    trigger_idle();
  }
}

ISR(INT6_vect) {
  uint16_t value = TCNT1;
  if (running && (flags & FRINGE_SYNC_FLAG_STROBE)) {
    push_event(FRINGE_SYNC_EVENT_STROBE, strobe_sequence++, extend(value), 0);
  }
}

static void apply_edge_selection(void) {
  /* ICNC1: the noise canceller (4 samples, a constant 4-cycle delay) rejects VSYNC glitches. */
  if (flags & FRINGE_SYNC_FLAG_VSYNC_FALLING) {
    TCCR1B = _BV(ICNC1) | _BV(CS11);
  } else {
    TCCR1B = _BV(ICNC1) | _BV(ICES1) | _BV(CS11);
  }
}

static void timers_init(void) {
  DDRB |= _BV(PB5);
  PORTB &= (uint8_t)~_BV(PB5);
  DDRD &= (uint8_t)~_BV(PD4);
  DDRE &= (uint8_t)~_BV(PE6);
  TCCR1A = 0;
  apply_edge_selection();
  trigger_idle();
  TIMSK1 = _BV(TOIE1) | _BV(ICIE1);
  EICRB = _BV(ISC61) | _BV(ISC60); /* INT6 on the rising edge */
  EIMSK |= _BV(INT6);
}

/* ---- USB device -------------------------------------------------------------------------- */

#define EP0_SIZE 64
#define EP_EVENTS 1
#define EP_COMMANDS 2
#define EP_BULK_SIZE 64

static const uint8_t device_descriptor[] PROGMEM = {
    18,
    1, /* bLength, DEVICE */
    0x00,
    0x02, /* USB 2.0 */
    0xFF,
    0,
    0,        /* class: vendor specific */
    EP0_SIZE, /* bMaxPacketSize0 */
    FRINGE_SYNC_USB_VID & 0xFF,
    FRINGE_SYNC_USB_VID >> 8,
    FRINGE_SYNC_USB_PID & 0xFF,
    FRINGE_SYNC_USB_PID >> 8,
    FRINGE_SYNC_PROTOCOL_VERSION,
    0x01, /* bcdDevice: protocol.1 */
    1,
    2,
    3, /* manufacturer, product, serial string indices */
    1, /* one configuration */
};

static const uint8_t configuration_descriptor[] PROGMEM = {
    9,
    2,
    32,
    0, /* CONFIGURATION, total length 32 */
    1,
    1,
    0, /* one interface, configuration value 1, no string */
    0x80,
    50, /* bus powered, 100 mA */
    9,
    4,
    0,
    0,
    2,
    0xFF,
    0,
    0,
    0, /* INTERFACE 0: two endpoints, vendor specific */
    7,
    5,
    FRINGE_SYNC_EP_EVENTS,
    2,
    EP_BULK_SIZE,
    0,
    0, /* bulk IN, events */
    7,
    5,
    FRINGE_SYNC_EP_COMMANDS,
    2,
    EP_BULK_SIZE,
    0,
    0, /* bulk OUT, commands */
};

static const uint8_t string_language[] PROGMEM = {4, 3, 0x09, 0x04};
#define STRING(name, ...) static const uint16_t name[] PROGMEM = {__VA_ARGS__}
STRING(string_manufacturer, 0x0300 | (2 + 2 * 6), 'F', 'r', 'i', 'n', 'g', 'e');
STRING(string_product, 0x0300 | (2 + 2 * 22), 'F', 'r', 'i', 'n', 'g', 'e', ' ', 's', 'y', 'n', 'c',
       ' ', 'A', 'T', 'm', 'e', 'g', 'a', '3', '2', 'U', '4');
STRING(string_serial, 0x0300 | (2 + 2 * 8), 'F', 'S', 'A', 'V', 'R', '0', '0', '1');

static uint8_t configured;

static void endpoint_configure(uint8_t number, uint8_t cfg0, uint8_t cfg1) {
  UENUM = number;
  UECONX = _BV(EPEN);
  UECFG0X = cfg0;
  UECFG1X = cfg1;
}

static void usb_reset_endpoints(void) {
  endpoint_configure(0, 0, _BV(EPSIZE1) | _BV(EPSIZE0) | _BV(ALLOC));
  configured = 0;
}

static void usb_init(void) {
  UHWCON = _BV(UVREGE);
  USBCON = _BV(USBE) | _BV(FRZCLK);
#if F_CPU == 16000000
  PLLCSR = _BV(PINDIV) | _BV(PLLE);
#else
  PLLCSR = _BV(PLLE);
#endif
  while (!(PLLCSR & _BV(PLOCK))) {
  }
  USBCON = _BV(USBE) | _BV(OTGPADE);
  UDCON = 0; /* attach */
}

static void ep0_stall(void) {
  UECONX = _BV(STALLRQ) | _BV(EPEN);
}

/* Waits for the IN bank or the status stage; returns 0 when the host ended the data stage. */
static uint8_t ep0_wait_in(void) {
  uint8_t state;
  do {
    state = UEINTX;
  } while (!(state & (_BV(TXINI) | _BV(RXOUTI))));
  return (state & _BV(RXOUTI)) == 0;
}

/* The IN data stage of a control read from program memory, then its status stage. A reply
 * shorter than requested that ends on a full packet is terminated by a zero-length packet. */
static void ep0_send_pgm(const uint8_t* data, uint16_t size, uint16_t requested) {
  uint16_t remaining = size < requested ? size : requested;
  uint8_t zero_length_needed = remaining < requested && remaining % EP0_SIZE == 0;
  for (;;) {
    if (!ep0_wait_in()) break; /* the host ended the data stage early */
    uint8_t chunk = remaining > EP0_SIZE ? EP0_SIZE : (uint8_t)remaining;
    for (uint8_t i = 0; i < chunk; ++i) UEDATX = pgm_read_byte(data++);
    remaining -= chunk;
    UEINTX = (uint8_t)~_BV(TXINI);
    if (remaining > 0) continue;
    if (chunk == EP0_SIZE && zero_length_needed) {
      zero_length_needed = 0;
      continue;
    }
    break;
  }
  while (!(UEINTX & _BV(RXOUTI))) {
  }
  UEINTX = (uint8_t)~_BV(RXOUTI);
}

static void ep0_send_status(void) {
  UEINTX = (uint8_t)~_BV(TXINI);
}

static void ep0_send_small(const uint8_t* data, uint8_t size) {
  if (!ep0_wait_in()) return;
  for (uint8_t i = 0; i < size; ++i) UEDATX = data[i];
  UEINTX = (uint8_t)~_BV(TXINI);
  while (!(UEINTX & _BV(RXOUTI))) {
  }
  UEINTX = (uint8_t)~_BV(RXOUTI);
}

static void handle_setup(void) {
  uint8_t request_type = UEDATX;
  uint8_t request = UEDATX;
  uint16_t value = UEDATX;
  value |= (uint16_t)UEDATX << 8;
  uint16_t index = UEDATX;
  index |= (uint16_t)UEDATX << 8;
  uint16_t length = UEDATX;
  length |= (uint16_t)UEDATX << 8;
  (void)index;
  UEINTX = (uint8_t) ~(_BV(RXSTPI) | _BV(RXOUTI) | _BV(TXINI));

  if (request == 6 && request_type == 0x80) { /* GET_DESCRIPTOR */
    uint8_t type = value >> 8, number = value & 0xFF;
    if (type == 1) {
      ep0_send_pgm(device_descriptor, sizeof device_descriptor, length);
    } else if (type == 2 && number == 0) {
      ep0_send_pgm(configuration_descriptor, sizeof configuration_descriptor, length);
    } else if (type == 3 && number <= 3) {
      const uint8_t* s = number == 0   ? string_language
                         : number == 1 ? (const uint8_t*)string_manufacturer
                         : number == 2 ? (const uint8_t*)string_product
                                       : (const uint8_t*)string_serial;
      ep0_send_pgm(s, pgm_read_byte(s), length);
    } else {
      ep0_stall();
    }
  } else if (request == 5 && request_type == 0x00) { /* SET_ADDRESS */
    UDADDR = value & 0x7F;
    ep0_send_status();
    while (!(UEINTX & _BV(TXINI))) {
    }
    UDADDR |= _BV(ADDEN);
  } else if (request == 9 && request_type == 0x00) { /* SET_CONFIGURATION */
    configured = value & 0xFF;
    ep0_send_status();
    if (configured) {
      endpoint_configure(EP_EVENTS, _BV(EPTYPE1) | _BV(EPDIR),
                         _BV(EPSIZE1) | _BV(EPSIZE0) | _BV(ALLOC));
      endpoint_configure(EP_COMMANDS, _BV(EPTYPE1), _BV(EPSIZE1) | _BV(EPSIZE0) | _BV(ALLOC));
      UERST = _BV(EP_EVENTS) | _BV(EP_COMMANDS);
      UERST = 0;
    }
  } else if (request == 8 && request_type == 0x80) { /* GET_CONFIGURATION */
    ep0_send_small(&configured, 1);
  } else if (request == 0 && (request_type & 0x9F) == 0x80) { /* GET_STATUS */
    static const uint8_t zero[2] = {0, 0};
    ep0_send_small(zero, 2);
  } else if (request == 11 && request_type == 0x01) { /* SET_INTERFACE 0 alt 0 */
    ep0_send_status();
  } else {
    ep0_stall();
  }
}

/* ---- Protocol ---------------------------------------------------------------------------- */

static uint8_t send_message(const struct fringe_sync_message* m) {
  uint8_t bytes[FRINGE_SYNC_MESSAGE_SIZE];
  UENUM = EP_EVENTS;
  if (!(UEINTX & _BV(TXINI))) return 0; /* the host has not read the last one yet */
  fringe_sync_encode(m, bytes);
  UEINTX = (uint8_t)~_BV(TXINI);
  for (uint8_t i = 0; i < FRINGE_SYNC_MESSAGE_SIZE; ++i) UEDATX = bytes[i];
  UEINTX = (uint8_t)~_BV(FIFOCON);
  return 1;
}

static struct fringe_sync_message reply;
static uint8_t reply_pending;

static void set_reply(uint8_t kind, uint8_t token, uint32_t sequence, uint32_t arg) {
  reply.version = FRINGE_SYNC_PROTOCOL_VERSION;
  reply.kind = kind;
  reply.token = token;
  reply.sequence = sequence;
  reply.time_us = now_ticks() >> TICK_SHIFT;
  reply.arg = arg;
  reply_pending = 1;
}

static void handle_command(const uint8_t* bytes, uint8_t size) {
  struct fringe_sync_message m;
  int result = fringe_sync_decode(bytes, size, &m);
  if (result == FRINGE_SYNC_ERROR_VERSION) {
    set_reply(FRINGE_SYNC_REPLY_ACK, m.token, FRINGE_SYNC_PROTOCOL_VERSION,
              FRINGE_SYNC_STATUS_VERSION);
    return;
  }
  if (result == FRINGE_SYNC_ERROR_FIELD && m.kind == FRINGE_SYNC_CMD_CONFIGURE) {
    set_reply(FRINGE_SYNC_REPLY_ACK, m.token, FRINGE_SYNC_PROTOCOL_VERSION,
              FRINGE_SYNC_STATUS_BAD_ARGUMENT);
    return;
  }
  if (result != FRINGE_SYNC_OK || m.kind < FRINGE_SYNC_CMD_HELLO) {
    set_reply(FRINGE_SYNC_REPLY_ACK, result == FRINGE_SYNC_OK ? m.token : 0,
              FRINGE_SYNC_PROTOCOL_VERSION, FRINGE_SYNC_STATUS_UNKNOWN_COMMAND);
    return;
  }
  switch (m.kind) {
    case FRINGE_SYNC_CMD_HELLO:
      set_reply(
          FRINGE_SYNC_REPLY_HELLO, m.token, FRINGE_FIRMWARE_BUILD,
          FRINGE_SYNC_CAP_TRIGGER | FRINGE_SYNC_CAP_STROBE | FRINGE_SYNC_CAP_HARDWARE_CAPTURE);
      break;
    case FRINGE_SYNC_CMD_PING:
      set_reply(FRINGE_SYNC_REPLY_PONG, m.token, 0, 0);
      break;
    case FRINGE_SYNC_CMD_CONFIGURE:
      cli();
      delay_ticks = (uint16_t)(m.sequence * TICKS_PER_US);
      width_ticks = (uint16_t)((m.arg & 0xFFFFu) * TICKS_PER_US);
      divider = (m.arg >> 16) & 0xFF;
      flags = (m.arg >> 24) & 0xFF;
      divider_count = divider - 1; /* the first edge after START triggers */
      trigger_idle();
      set_latch_inactive();
      apply_edge_selection();
      sei();
      set_reply(FRINGE_SYNC_REPLY_ACK, m.token, FRINGE_SYNC_PROTOCOL_VERSION,
                FRINGE_SYNC_STATUS_OK);
      break;
    case FRINGE_SYNC_CMD_START:
      cli();
      vsync_sequence = trigger_sequence = strobe_sequence = 0;
      divider_count = divider - 1;
      queue_tail = queue_head;
      events_lost = 0;
      TIFR1 = _BV(ICF1);
      EIFR = _BV(INTF6);
      running = 1;
      sei();
      set_reply(FRINGE_SYNC_REPLY_ACK, m.token, FRINGE_SYNC_PROTOCOL_VERSION,
                FRINGE_SYNC_STATUS_OK);
      break;
    case FRINGE_SYNC_CMD_STOP:
      cli();
      running = 0;
      trigger_idle();
      sei();
      set_reply(FRINGE_SYNC_REPLY_ACK, m.token, FRINGE_SYNC_PROTOCOL_VERSION,
                FRINGE_SYNC_STATUS_OK);
      break;
  }
}

static void poll_commands(void) {
  uint8_t bytes[EP_BULK_SIZE];
  if (reply_pending) return; /* one reply in flight at a time: the host waits for it */
  UENUM = EP_COMMANDS;
  if (!(UEINTX & _BV(RXOUTI))) return;
  UEINTX = (uint8_t)~_BV(RXOUTI);
  uint8_t size = UEBCLX;
  for (uint8_t i = 0; i < size && i < sizeof bytes; ++i) bytes[i] = UEDATX;
  UEINTX = (uint8_t)~_BV(FIFOCON);
  handle_command(bytes, size);
}

static void poll_events(void) {
  struct fringe_sync_message m;
  m.version = FRINGE_SYNC_PROTOCOL_VERSION;
  m.token = 0;
  if (reply_pending) {
    if (send_message(&reply)) reply_pending = 0;
    return;
  }
  uint32_t lost;
  cli();
  lost = events_lost;
  sei();
  if (lost) {
    m.kind = FRINGE_SYNC_EVENT_LOST;
    m.sequence = 0;
    m.time_us = now_ticks() >> TICK_SHIFT;
    m.arg = lost;
    if (send_message(&m)) {
      cli();
      events_lost -= lost;
      sei();
    }
    return;
  }
  if (queue_tail == queue_head) return;
  const struct event* e = &queue[queue_tail];
  cli(); /* the ISR writes whole entries ahead of the head; copy ours consistently */
  m.kind = e->kind;
  m.sequence = e->sequence;
  m.time_us = e->ticks >> TICK_SHIFT;
  m.arg = e->arg;
  sei();
  if (send_message(&m)) queue_tail = (queue_tail + 1) & (QUEUE_SIZE - 1);
}

int main(void) {
  timers_init();
  usb_init();
  usb_reset_endpoints();
  sei();
  for (;;) {
    if (UDINT & _BV(EORSTI)) {
      UDINT &= (uint8_t)~_BV(EORSTI);
      usb_reset_endpoints();
    }
    UENUM = 0;
    if (UEINTX & _BV(RXSTPI)) handle_setup();
    if (configured) {
      poll_commands();
      poll_events();
    }
  }
}
