// Category logging. Levels per category come from FRINGE_LOG (e.g. "decode=debug,io=warn" or
// "debug" for all) or setLogLevel(); messages go to stderr as one line each. Thread-safe.
#pragma once

#include <sstream>
#include <string>
#include <string_view>

namespace fringe {

enum class LogCategory { kCore, kCapture, kSync, kDecode, kIo, kRender, kTool, kCount };
enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kOff = 4 };

void setLogLevel(LogCategory category, LogLevel level);
void setAllLogLevels(LogLevel level);
// Parses a FRINGE_LOG-style spec; returns false (and changes nothing) when it does not parse.
bool configureLogging(std::string_view spec);
bool logEnabled(LogCategory category, LogLevel level);
void logMessage(LogCategory category, LogLevel level, std::string_view message);

}  // namespace fringe

#define FRINGE_LOG(category, level, expr)                                              \
  do {                                                                                 \
    if (::fringe::logEnabled(::fringe::LogCategory::category, ::fringe::LogLevel::level)) { \
      std::ostringstream fringe_log_stream_;                                           \
      fringe_log_stream_ << expr;                                                      \
      ::fringe::logMessage(::fringe::LogCategory::category, ::fringe::LogLevel::level, \
                           fringe_log_stream_.str());                                  \
    }                                                                                  \
  } while (false)
