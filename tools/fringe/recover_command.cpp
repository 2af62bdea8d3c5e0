// `fringe recover`: rebuild a recording that was not closed (crash, kill, full disk) from its
// chunks.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "args.h"
#include "commands.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/mcap.h"
#include "fringe/io/recording.h"
#include "fringe/io/writers.h"
#include "recording_summary.h"

namespace fringe::tools {

int runRecover(int argc, char** argv) {
  ArgParser p(
      "recover", "FILE [-o OUT]",
      "Rebuilds a recording that was not closed (crash, kill -9, power loss, full disk): scans it\n"
      "from the start, keeps every chunk whose CRC checks, and writes OUT with a fresh index and\n"
      "summary. Reports what was kept and what was lost. The input is never modified.");
  // The default depends on FILE: "" (or no -o) is FILE with .recovered.mcap.
  std::string out;
  p.bindWith("output", "OUT", "the rebuilt file", "FILE with .recovered.mcap",
             [&out](const std::string& text) {
               out = text;
               return Status::ok();
             });
  p.alias('o', "output");
  if (const auto code = parseCommandLine(p, "recover", argc, argv, true)) return *code;
  if (p.positionals().size() != 1)
    return reportFailure("recover", invalidArgument("give one recording file"));
  const std::string path = p.positionals()[0];
  if (out.empty()) out = std::filesystem::path(path).replace_extension(".recovered.mcap").string();
  auto contents = io::mcap::read(path, io::mcap::ReadMode::kLinear);
  if (!contents) return reportFailure("recover", contents.status());
  const auto& c = *contents;
  io::mcap::WriterOptions options;
  options.library =
      c.library.empty() ? "fringe 0.1.0 (recovered)" : c.library + " (recovered by fringe)";
  options.preallocate = false;
  auto writer = io::mcap::Writer::create(out, options);
  if (!writer) return reportFailure("recover", writer.status());
  std::map<uint16_t, uint16_t> schema_ids, channel_ids;
  for (const auto& [id, s] : c.schemas)
    schema_ids[id] = (*writer)->addSchema(s.name, s.encoding, s.data);
  for (const auto& [id, ch] : c.channels) {
    const auto it = schema_ids.find(ch.schema_id);
    channel_ids[id] = (*writer)->addChannel(ch.topic, ch.message_encoding,
                                            it == schema_ids.end() ? 0 : it->second, ch.metadata);
  }
  for (const auto& [name, values] : c.metadata) {
    if (Status s = (*writer)->addMetadata(name, values); !s.isOk())
      return reportFailure("recover", s);
  }
  for (const auto& [name, data] : c.attachments) {
    if (Status s = (*writer)->addAttachment(name, "application/octet-stream", 0, data); !s.isOk()) {
      return reportFailure("recover", s);
    }
  }
  // One chunk per frame time, as the recorder wrote them.
  uint64_t last_time = 0;
  bool any = false;
  for (const auto& m : c.messages) {
    const auto it = channel_ids.find(m.channel);
    if (it == channel_ids.end()) continue;
    if (any && m.log_time != last_time) {
      if (Status s = (*writer)->flushChunk(); !s.isOk()) return reportFailure("recover", s);
    }
    (*writer)->addMessage(it->second, m.sequence, m.log_time, m.publish_time, m.data.data(),
                          m.data.size());
    last_time = m.log_time;
    any = true;
  }
  if (Status s = (*writer)->close(); !s.isOk()) return reportFailure("recover", s);
  const Summary s = summarise(c);
  const uint64_t depth = s.per_topic.count("/fringe/depth") ? s.per_topic.at("/fringe/depth") : 0;
  std::printf("recovered %llu depth frames (%llu chunks) from %s -> %s\n",
              static_cast<unsigned long long>(depth),
              static_cast<unsigned long long>(c.report.chunks_ok), path.c_str(), out.c_str());
  if (c.report.chunks_bad_crc) {
    std::printf("lost: %llu chunks that failed their CRC\n",
                static_cast<unsigned long long>(c.report.chunks_bad_crc));
  }
  if (c.report.bytes_readable < c.report.bytes_total) {
    std::printf("lost: the last %llu bytes (%s)\n",
                static_cast<unsigned long long>(c.report.bytes_total - c.report.bytes_readable),
                c.report.stopped_because.c_str());
  } else if (!c.report.stopped_because.empty()) {
    std::printf("note: %s\n", c.report.stopped_because.c_str());
  }
  return 0;
}

}  // namespace fringe::tools
