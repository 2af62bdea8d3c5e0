// See recording_summary.h.
#include "recording_summary.h"

#include <algorithm>

namespace fringe::tools {

Summary summarise(const io::mcap::Contents& c) {
  Summary s;
  bool first = true;
  for (const auto& m : c.messages) {
    const auto it = c.channels.find(m.channel);
    const std::string topic =
        it == c.channels.end() ? "channel " + std::to_string(m.channel) : it->second.topic;
    ++s.per_topic[topic];
    if (topic != "/fringe/events") {
      if (first || m.log_time < s.first_ns) s.first_ns = m.log_time;
      s.last_ns = std::max(s.last_ns, m.log_time);
      first = false;
      continue;
    }
    const auto event =
        nlohmann::json::parse(std::string(m.data.begin(), m.data.end()), nullptr, false);
    if (event.is_discarded()) continue;
    const std::string kind = event.value("kind", "");
    if (kind == "gap") {
      ++s.gap_events;
      s.gap_frames += event.value("count", uint64_t(0));
    } else if (kind == "recorder_drop") {
      s.recorder_drops += event.value("count", uint64_t(0));
    } else if (kind == "raw_drop") {
      s.raw_drops += event.value("count", uint64_t(0));
    } else if (kind == "write_error") {
      s.write_error = event.value("reason", "");
    } else if (kind == "segment_end") {
      s.next_segment = event.value("next", "");
    } else if (kind == "stop") {
      s.stop_reason = event.value("reason", "");
      if (event.contains("totals")) s.totals = event["totals"];
    }
  }
  return s;
}

}  // namespace fringe::tools
