// See command_table.h.
#include "command_table.h"

#include <cstdio>

namespace fringe::tools {
namespace {

constexpr int kNameColumn = 2, kSummaryColumn = 13, kWidth = 96;

// `text` wrapped at word boundaries to kWidth columns, lines after the first indented to
// `indent`.
std::string wrapped(std::string_view text, int indent) {
  std::string out;
  int column = indent;
  while (!text.empty()) {
    const std::size_t space = text.find(' ');
    const std::string_view word = text.substr(0, space);
    if (column > indent && column + 1 + int(word.size()) > kWidth) {
      out += "\n" + std::string(std::size_t(indent), ' ');
      column = indent;
    } else if (column > indent) {
      out += ' ';
      ++column;
    }
    out += word;
    column += int(word.size());
    text = space == std::string_view::npos ? std::string_view() : text.substr(space + 1);
  }
  return out;
}

}  // namespace

std::string tableHelp(const CommandTable& table) {
  std::string help = table.header;
  for (const Command& c : table.commands) {
    std::string line(std::size_t(kNameColumn), ' ');
    line += c.name;
    if (line.size() + 1 > std::size_t(kSummaryColumn)) {
      line += "\n";
      line += std::string(std::size_t(kSummaryColumn), ' ');
    } else {
      line.resize(std::size_t(kSummaryColumn), ' ');
    }
    help += line + wrapped(c.summary, kSummaryColumn) + "\n";
  }
  help += table.footer;
  return help;
}

int dispatch(const CommandTable& table, int argc, char** argv) {
  if (argc < 1) {
    std::fputs(tableHelp(table).c_str(), stderr);
    return 2;
  }
  const std::string name = argv[0];
  if (name == "--help" || name == "-h" || name == "help") {
    std::fputs(tableHelp(table).c_str(), stdout);
    return 0;
  }
  for (const Command& c : table.commands) {
    if (name == c.name) return c.run(argc - 1, argv + 1);
  }
  std::string names;
  for (std::size_t i = 0; i < table.commands.size(); ++i) {
    if (i > 0) names += i + 1 == table.commands.size() ? " or " : ", ";
    names += table.commands[i].name;
  }
  std::fprintf(stderr, "%s: unknown %s '%s' (%s; see %s --help)\n", table.program, table.kind,
               name.c_str(), names.c_str(), table.program);
  return 2;
}

}  // namespace fringe::tools
