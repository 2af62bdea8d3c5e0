// Commands with subcommands (fringe itself, fringe calibrate, fringe bench) are one table each:
// the table both dispatches and writes the help, so a command cannot be reachable but
// unlisted, or listed but unreachable.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "commands.h"

namespace fringe::tools {

struct Command {
  const char* name;
  const char* summary;  // wrapped to the help's width, continuation lines indented
  CommandFunction run;
};

struct CommandTable {
  const char* program;  // "fringe", "fringe calibrate", ...
  const char* header;   // the help above the list ("Usage: ...\n\nCommands:\n")
  const char* footer;   // below it ("" for none)
  const char* kind;     // what a name is, for the unknown-name error: "command", "measurement"
  std::span<const Command> commands;
};

// The help: header, one line per command (name, then its summary wrapped at 96 columns with
// continuation lines under the summary), footer.
std::string tableHelp(const CommandTable& table);

// Runs the command argv[0] names with the arguments after it. No name: the help on stderr and
// exit 2; --help/-h/help: the help on stdout and exit 0; an unknown name: one line and exit 2.
int dispatch(const CommandTable& table, int argc, char** argv);

}  // namespace fringe::tools
