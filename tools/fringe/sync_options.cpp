// See sync_options.h.
#include "sync_options.h"

#include <cstdio>

#include "fringe/sync_protocol.h"

namespace fringe::tools {

void addSyncUsbOptions(ArgParser& p) {
  p.option("sync-usb", "VID:PID", "the sync controller's USB id (hex)", "1209:0001");
  p.option("sync-serial", "TEXT", "the controller with this serial number (several attached)");
  p.option("sync-timeout-s", "S", "how long a command waits for the controller's answer", "0.5");
}

Result<sync::UsbLinkOptions> syncUsbOptions(const ArgParser& p) {
  sync::UsbLinkOptions o;
  if (auto id = p.get("sync-usb")) {
    unsigned vendor = 0, product = 0;
    char extra = 0;
    if (std::sscanf(id->c_str(), "%x:%x%c", &vendor, &product, &extra) != 2 || vendor > 0xFFFF ||
        product > 0xFFFF) {
      return invalidArgument("--sync-usb wants VID:PID in hex (e.g. 1209:0001), not '" + *id + "'");
    }
    o.vendor = uint16_t(vendor);
    o.product = uint16_t(product);
  }
  if (auto serial = p.get("sync-serial")) o.serial = *serial;
  auto timeout = p.getDouble("sync-timeout-s", 0.5, 0.01, 10.0);
  if (!timeout) return timeout.status();
  o.command_timeout_s = *timeout;
  return o;
}

void addTriggerOptions(ArgParser& p) {
  p.option("trigger-delay-us", "US", "camera trigger this long after the VSYNC edge (50-30000)",
           "1000");
  p.option("trigger-width-us", "US", "trigger pulse width (10-10000)", "100");
  p.option("trigger-divider", "N", "trigger on every Nth VSYNC edge (1-255)", "1");
  p.flag("vsync-falling", "the frame edge is VSYNC's falling edge (active-low VSYNC)");
  p.flag("strobe", "report the camera's strobe output (wired to the strobe input)");
  p.flag("trigger-active-low", "the camera triggers on a low pulse");
  p.flag("sync-both-edges",
         "every input edge is a frame: a photodiode on the projector's sync patch\n"
         "(--sync-patch), which toggles each flip");
}

Result<sync::TriggerConfig> triggerConfig(const ArgParser& p) {
  sync::TriggerConfig c;
  auto delay =
      p.getInt("trigger-delay-us", 1000, FRINGE_SYNC_MIN_DELAY_US, FRINGE_SYNC_MAX_DELAY_US);
  if (!delay) return delay.status();
  auto width =
      p.getInt("trigger-width-us", 100, FRINGE_SYNC_MIN_WIDTH_US, FRINGE_SYNC_MAX_WIDTH_US);
  if (!width) return width.status();
  auto divider = p.getInt("trigger-divider", 1, 1, 255);
  if (!divider) return divider.status();
  if (*delay + *width >= 32000) {
    return invalidArgument("--trigger-delay-us plus --trigger-width-us must stay under 32000");
  }
  c.delay_us = uint32_t(*delay);
  c.width_us = uint32_t(*width);
  c.divider = uint32_t(*divider);
  c.vsync_falling = p.has("vsync-falling");
  c.strobe = p.has("strobe");
  c.active_low = p.has("trigger-active-low");
  c.both_edges = p.has("sync-both-edges");
  return c;
}

}  // namespace fringe::tools
