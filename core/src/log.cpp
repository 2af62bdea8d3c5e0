// Category logging to stderr, configured once from FRINGE_LOG.
#include "fringe/core/log.h"

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace fringe {
namespace {

constexpr std::array<const char*, std::size_t(LogCategory::kCount)> kCategoryNames = {
    "core", "capture", "sync", "decode", "io", "render", "tool"};
constexpr std::array<const char*, 5> kLevelNames = {"debug", "info", "warn", "error", "off"};

struct LogState {
  std::array<std::atomic<int>, std::size_t(LogCategory::kCount)> levels;
  std::mutex write_mutex;
  LogState() {
    for (auto& l : levels) l.store(int(LogLevel::kWarn));
  }
};

LogState& state() {
  static LogState s;
  static const bool configured = [] {
    if (const char* env = std::getenv("FRINGE_LOG")) {
      if (!configureLogging(env)) {
        std::fprintf(stderr, "fringe: ignoring FRINGE_LOG='%s' (expected e.g. decode=debug,warn)\n",
                     env);
      }
    }
    return true;
  }();
  (void)configured;
  return s;
}

bool parseLevel(std::string_view text, LogLevel* level) {
  for (std::size_t i = 0; i < kLevelNames.size(); ++i) {
    if (text == kLevelNames[i]) {
      *level = LogLevel(i);
      return true;
    }
  }
  return false;
}

}  // namespace

void setLogLevel(LogCategory category, LogLevel level) {
  state().levels[std::size_t(category)].store(int(level));
}

void setAllLogLevels(LogLevel level) {
  for (auto& l : state().levels) l.store(int(level));
}

bool configureLogging(std::string_view spec) {
  std::array<int, std::size_t(LogCategory::kCount)> levels{};
  for (std::size_t i = 0; i < levels.size(); ++i) levels[i] = state().levels[i].load();
  while (!spec.empty()) {
    const std::size_t comma = spec.find(',');
    std::string_view item = spec.substr(0, comma);
    spec = comma == std::string_view::npos ? std::string_view{} : spec.substr(comma + 1);
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    LogLevel level;
    if (eq == std::string_view::npos) {
      if (!parseLevel(item, &level)) return false;
      levels.fill(int(level));
      continue;
    }
    if (!parseLevel(item.substr(eq + 1), &level)) return false;
    const std::string_view name = item.substr(0, eq);
    bool found = false;
    for (std::size_t i = 0; i < kCategoryNames.size(); ++i) {
      if (name == kCategoryNames[i]) {
        levels[i] = int(level);
        found = true;
      }
    }
    if (!found) return false;
  }
  for (std::size_t i = 0; i < levels.size(); ++i) state().levels[i].store(levels[i]);
  return true;
}

bool logEnabled(LogCategory category, LogLevel level) {
  return int(level) >= state().levels[std::size_t(category)].load(std::memory_order_relaxed);
}

void logMessage(LogCategory category, LogLevel level, std::string_view message) {
  std::lock_guard<std::mutex> lock(state().write_mutex);
  std::fprintf(stderr, "[%s] %s: %.*s\n", kCategoryNames[std::size_t(category)],
               kLevelNames[std::size_t(level)], int(message.size()), message.data());
}

}  // namespace fringe
