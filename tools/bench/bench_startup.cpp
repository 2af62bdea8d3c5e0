// `fringe bench startup`: what a fringe process costs to start, and what opening OpenCV's image
// codecs and video reader adds (the plugin of io/opencv_codecs.h; linked into the program, as
// they were before, every start paid it).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "args.h"
#include "bench_stats.h"
#include "commands.h"
#include "fringe/core/clock.h"
#include "fringe/io/opencv_codecs.h"
#include "option_checks.h"

extern char** environ;

namespace fringe::tools {
namespace {

// Runs this program with `args` (its output dropped) and returns the wall time in ms, or a
// negative number when it could not run or failed.
double timedRun(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string self = "/proc/self/exe";
  argv.push_back(self.data());
  std::vector<std::string> copies = args;
  for (auto& a : copies) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  Stopwatch sw;
  pid_t child = 0;
  const int spawned =
      posix_spawn(&child, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  if (waitpid(child, &status, 0) != child) return -1;
  const double ms = sw.elapsedMs();
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? ms : -1;
}

// How `fringe bench startup` runs; ranges in check().
struct StartupBenchOptions {
  int runs = 11;             // starts of each kind
  bool open_codecs = false;  // this process is the timed child
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    checkRange(problems, "runs", runs, 1, 1000);
    return problems;
  }
};

}  // namespace

int benchStartup(int argc, char** argv) {
  ArgParser p("bench startup", "[--runs N]",
              "Starts `fringe --help` --runs times, and as often a fringe that also opens\n"
              "OpenCV's image codecs and video reader (the plugin the first image or video read\n"
              "opens; before it was a plugin, every start paid for it). Medians of wall time.");
  StartupBenchOptions o;
  p.bind("runs", o.runs, "N", "starts of each kind");
  p.bindFlag("open-codecs", o.open_codecs, "(the timed child: open the codecs plugin and exit)");
  if (const auto code = parseCommandLine(p, "bench startup", argc, argv, false)) return *code;
  if (o.open_codecs) {
    const Status loaded = io::codecs::load();
    return loaded.isOk() ? 0 : reportFailure("bench startup", loaded);
  }
  if (auto problems = o.check(); !problems.empty())
    return reportFailure("bench startup", invalidArgument(joinProblems(problems)));
  std::vector<double> bare, with_codecs;
  for (int i = 0; i < o.runs; ++i) {
    bare.push_back(timedRun({"--help"}));
    with_codecs.push_back(timedRun({"bench", "startup", "--open-codecs"}));
  }
  if (*std::min_element(bare.begin(), bare.end()) < 0 ||
      *std::min_element(with_codecs.begin(), with_codecs.end()) < 0)
    return reportFailure("bench startup", ioError("a timed fringe run failed"));
  std::printf("startup  fringe --help                           %7.1f ms  (median of %d)\n",
              median(bare), o.runs);
  std::printf(
      "startup  fringe + opening OpenCV's codecs plugin  %7.1f ms  (every start before the "
      "plugin)\n",
      median(with_codecs));
  return 0;
}

}  // namespace fringe::tools
