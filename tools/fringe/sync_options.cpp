// See sync_options.h.
#include "sync_options.h"

#include <charconv>
#include <cstdio>

#include "fringe/sync_protocol.h"
#include "option_checks.h"

namespace fringe::tools {
namespace {

// A whole number of microseconds (or a count) into one of TriggerConfig's unsigned fields.
void bindUnsigned(ArgParser& p, const std::string& name, uint32_t& field,
                  const std::string& value_name, const std::string& help) {
  p.bindWith(
      name, value_name, help, std::to_string(field), [&field, name](const std::string& text) {
        uint32_t value = 0;
        const char* end = text.data() + text.size();
        const auto r = std::from_chars(text.data(), end, value);
        if (text.empty() || r.ec != std::errc() || r.ptr != end)
          return invalidArgument("--" + name + " must be a whole number >= 0, got '" + text + "'");
        field = value;
        return Status::ok();
      });
}

}  // namespace

void addSyncUsbOptions(ArgParser& p, sync::UsbLinkOptions& o) {
  char id[16];
  std::snprintf(id, sizeof id, "%04x:%04x", o.vendor, o.product);
  p.bindWith("sync-usb", "VID:PID", "the sync controller's USB id (hex)", id,
             [&o](const std::string& text) {
               unsigned vendor = 0, product = 0;
               char extra = 0;
               if (std::sscanf(text.c_str(), "%x:%x%c", &vendor, &product, &extra) != 2 ||
                   vendor > 0xFFFF || product > 0xFFFF) {
                 return invalidArgument("--sync-usb wants VID:PID in hex (e.g. 1209:0001), not '" +
                                        text + "'");
               }
               o.vendor = uint16_t(vendor);
               o.product = uint16_t(product);
               return Status::ok();
             });
  p.bind("sync-serial", o.serial, "TEXT",
         "the controller with this serial number (several attached)");
  p.bind("sync-timeout-s", o.command_timeout_s, "S",
         "how long a command waits for the controller's answer");
}

std::vector<std::string> TriggerOptions::check() const {
  std::vector<std::string> problems;
  checkRange(problems, "trigger-delay-us", config.delay_us, FRINGE_SYNC_MIN_DELAY_US,
             FRINGE_SYNC_MAX_DELAY_US);
  checkRange(problems, "trigger-width-us", config.width_us, FRINGE_SYNC_MIN_WIDTH_US,
             FRINGE_SYNC_MAX_WIDTH_US);
  checkRange(problems, "trigger-divider", config.divider, 1u, 255u);
  // Checked apart from the ranges only when both are in range (their sum cannot wrap then).
  if (problems.empty() && config.delay_us + config.width_us >= 32000)
    problems.push_back("--trigger-delay-us plus --trigger-width-us must stay under 32000");
  return problems;
}

void addTriggerOptions(ArgParser& p, TriggerOptions& o) {
  sync::TriggerConfig& c = o.config;
  bindUnsigned(p, "trigger-delay-us", c.delay_us, "US",
               "camera trigger this long after the VSYNC edge (50-30000)");
  bindUnsigned(p, "trigger-width-us", c.width_us, "US", "trigger pulse width (10-10000)");
  bindUnsigned(p, "trigger-divider", c.divider, "N", "trigger on every Nth VSYNC edge (1-255)");
  p.bindFlag("vsync-falling", c.vsync_falling,
             "the frame edge is VSYNC's falling edge (active-low VSYNC)");
  p.bindFlag("strobe", c.strobe, "report the camera's strobe output (wired to the strobe input)");
  p.bindFlag("trigger-active-low", c.active_low, "the camera triggers on a low pulse");
  p.bindFlag("sync-both-edges", c.both_edges,
             "every input edge is a frame: a photodiode on the projector's sync patch\n"
             "(--sync-patch), which toggles each flip");
}

}  // namespace fringe::tools
