// The sync controller options shared by `fringe sync status|test` and `fringe run --sync usb`.
#pragma once

#include "args.h"
#include "fringe/core/result.h"
#include "fringe/sync/usb_link.h"

namespace fringe::tools {

// --sync-usb VID:PID, --sync-serial TEXT, --sync-timeout-s S
void addSyncUsbOptions(ArgParser& p);
Result<sync::UsbLinkOptions> syncUsbOptions(const ArgParser& p);

// --trigger-delay-us, --trigger-width-us, --trigger-divider, --vsync-falling, --strobe,
// --trigger-active-low
void addTriggerOptions(ArgParser& p);
Result<sync::TriggerConfig> triggerConfig(const ArgParser& p);

}  // namespace fringe::tools
