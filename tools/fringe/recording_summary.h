// What `fringe info` and `fringe recover` say about a recording: messages per topic, its time
// span, gaps and drops from the events channel, the stop reason, the run totals.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "fringe/io/mcap.h"

namespace fringe::tools {

struct Summary {
  std::map<std::string, uint64_t> per_topic;
  uint64_t first_ns = 0, last_ns = 0;
  uint64_t gap_frames = 0, gap_events = 0, recorder_drops = 0, raw_drops = 0;
  std::string stop_reason, write_error, next_segment;
  nlohmann::json totals;
};

Summary summarise(const io::mcap::Contents& c);

}  // namespace fringe::tools
