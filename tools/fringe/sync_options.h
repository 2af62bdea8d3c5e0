// The sync controller options shared by `fringe sync status|test` and `fringe run --sync usb`.
#pragma once

#include <string>
#include <vector>

#include "args.h"
#include "fringe/core/result.h"
#include "fringe/sync/usb_link.h"

namespace fringe::tools {

// --sync-usb VID:PID, --sync-serial TEXT, --sync-timeout-s S, bound to `o`'s fields (their
// defaults are UsbLinkOptions' own; the ranges are its check()'s).
void addSyncUsbOptions(ArgParser& p, sync::UsbLinkOptions& o);

// The camera trigger as the command line sets it: TriggerConfig's fields (its defaults), with
// the firmware's ranges (sync_protocol.h) named as typed.
struct TriggerOptions {
  sync::TriggerConfig config;
  std::vector<std::string> check() const;
};
// --trigger-delay-us, --trigger-width-us, --trigger-divider, --vsync-falling, --strobe,
// --trigger-active-low, --sync-both-edges, bound to `o.config`'s fields.
void addTriggerOptions(ArgParser& p, TriggerOptions& o);

}  // namespace fringe::tools
