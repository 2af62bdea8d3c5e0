// Shared test helpers.
#include "test_support.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

namespace fringe::test {

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "fringe-test-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) std::abort();
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  // Restore write permission on anything a test locked, so removal succeeds.
  for (auto& entry : std::filesystem::recursive_directory_iterator(path_, ec)) {
    std::filesystem::permissions(entry.path(), std::filesystem::perms::owner_all,
                                 std::filesystem::perm_options::add, ec);
  }
  std::filesystem::permissions(path_, std::filesystem::perms::owner_all,
                               std::filesystem::perm_options::add, ec);
  std::filesystem::remove_all(path_, ec);
}

namespace {
std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

CommandResult runFringe(const std::vector<std::string>& args) {
  TempDir capture;
  std::string command = quote(FRINGE_BINARY);
  for (const auto& a : args) command += " " + quote(a);
  command += " >" + quote(capture.file("out")) + " 2>" + quote(capture.file("err")) + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(capture.file("out"));
  r.err = slurp(capture.file("err"));
  return r;
}

std::string shellOutput(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[256];
  while (std::size_t n = fread(buffer, 1, sizeof(buffer), pipe)) out.append(buffer, n);
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string realDataDir(const std::string& set) {
  const std::filesystem::path dir =
      std::filesystem::path(FRINGE_SHARED_DIR) / "data" / "real" / set;
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir.string() : "";
}

float wrapPhase(float phase) {
  const double two_pi = 2.0 * std::numbers::pi;
  return float(phase - two_pi * std::floor((phase + std::numbers::pi) / two_pi));
}

PhaseComparison comparePhase(ImageView<const float> unwrapped, ImageView<const float> truth,
                             ImageView<const uint8_t> labels) {
  const double two_pi = 2.0 * std::numbers::pi;
  std::map<int, std::map<long, uint64_t>> offsets;  // label -> turns -> count
  for (int y = 0; y < truth.height(); ++y) {
    for (int x = 0; x < truth.width(); ++x) {
      const float t = truth.at(x, y);
      const float u = unwrapped.at(x, y);
      if (labels.at(x, y) == 0 || std::isnan(t) || std::isnan(u)) continue;
      ++offsets[labels.at(x, y)][std::lround((double(u) - double(t)) / two_pi)];
    }
  }
  std::map<int, long> best;
  for (auto& [label, histogram] : offsets) {
    uint64_t top = 0;
    for (auto& [turns, count] : histogram) {
      if (count > top) {
        top = count;
        best[label] = turns;
      }
    }
  }
  PhaseComparison c;
  double sq = 0.0;
  uint64_t good = 0;
  for (int y = 0; y < truth.height(); ++y) {
    for (int x = 0; x < truth.width(); ++x) {
      const float t = truth.at(x, y);
      const uint8_t label = labels.at(x, y);
      if (label == 0 || std::isnan(t)) continue;
      const float u = unwrapped.at(x, y);
      if (std::isnan(u)) {
        ++c.missing;
        continue;
      }
      ++c.compared;
      const double e = double(u) - double(t) - double(best[label]) * two_pi;
      if (std::fabs(e) > std::numbers::pi) {
        ++c.wrong;
      } else {
        sq += e * e;
        ++good;
      }
    }
  }
  c.rms = good ? std::sqrt(sq / double(good)) : 0.0;
  return c;
}

namespace {
pid_t g_xvfb = 0;
void stopXvfb() {
  if (g_xvfb > 0) {
    kill(g_xvfb, SIGTERM);
    waitpid(g_xvfb, nullptr, 0);
    g_xvfb = 0;
  }
}
}  // namespace

Result<std::string> ensureDisplay() {
  if (const char* d = std::getenv("DISPLAY"); d && *d) return std::string(d);
  for (int n = 90; n < 140; ++n) {
    const std::string lock = "/tmp/.X" + std::to_string(n) + "-lock";
    if (std::filesystem::exists(lock)) continue;
    const std::string name = ":" + std::to_string(n);
    const pid_t pid = fork();
    if (pid < 0) return ioError("fork failed");
    if (pid == 0) {
      const int null_fd = ::open("/dev/null", O_WRONLY);
      if (null_fd >= 0) {
        dup2(null_fd, 1);
        dup2(null_fd, 2);
      }
      execlp("Xvfb", "Xvfb", name.c_str(), "-screen", "0", "1920x1080x24", "-nolisten", "tcp",
             static_cast<char*>(nullptr));
      _exit(127);
    }
    // Ready when its socket appears (or it died: try the next number).
    const std::string socket = "/tmp/.X11-unix/X" + std::to_string(n);
    for (int i = 0; i < 100; ++i) {
      if (std::filesystem::exists(socket)) {
        g_xvfb = pid;
        std::atexit(stopXvfb);
        setenv("DISPLAY", name.c_str(), 1);
        return name;
      }
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
          return notFound("no display and no Xvfb to start (scripts/setup installs xvfb)");
        break;
      }
      usleep(50000);
    }
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  }
  return ioError("could not start Xvfb on any display :90-:139");
}

}  // namespace fringe::test
