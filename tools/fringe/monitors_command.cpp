// `fringe monitors`: the displays a projector window can use.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "args.h"
#include "commands.h"
#include "fringe/core/stop_signal.h"
#include "fringe/io/image_io.h"
#include "fringe/render/projector_window.h"

namespace fringe::tools {

int runMonitors(int argc, char** argv) {
  ArgParser p("monitors", "",
              "Lists the monitors a projector window can open on (--projector-monitor N).");
  if (const auto code = parseCommandLine(p, "monitors", argc, argv, false)) return *code;
  auto monitors = render::listMonitors();
  if (!monitors) return reportFailure("monitors", monitors.status());
  if (monitors->empty()) return reportFailure("monitors", notFound("no monitors connected"));
  for (const auto& m : *monitors) {
    std::printf("%d  %-20s %dx%d @ %d Hz at (%d, %d)%s\n", m.index, m.name.c_str(), m.width,
                m.height, m.refresh_hz, m.x, m.y, m.primary ? "  primary" : "");
  }
  return 0;
}

}  // namespace fringe::tools
