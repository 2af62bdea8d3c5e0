// See stop_signal.h.
#include "fringe/core/stop_signal.h"

#include <atomic>
#include <csignal>

namespace fringe {
namespace {

std::atomic<int> g_caught{0};
static_assert(std::atomic<int>::is_always_lock_free, "written from a signal handler");

extern "C" void onStopSignal(int signal) {
  g_caught.store(signal);
}

}  // namespace

StopSignals::StopSignals() {
  g_caught.store(0);
  old_int_ = std::signal(SIGINT, onStopSignal);
  old_term_ = std::signal(SIGTERM, onStopSignal);
}

StopSignals::~StopSignals() {
  std::signal(SIGINT, old_int_ == SIG_ERR ? SIG_DFL : old_int_);
  std::signal(SIGTERM, old_term_ == SIG_ERR ? SIG_DFL : old_term_);
}

int StopSignals::caught() const {
  return g_caught.load();
}

void StopSignals::requestStop() {
  g_caught.store(kOtherStop);
}

const char* StopSignals::reason() const {
  switch (g_caught.load()) {
    case SIGINT:
      return "interrupted (SIGINT)";
    case SIGTERM:
      return "terminated (SIGTERM)";
    default:
      return "";
  }
}

}  // namespace fringe
