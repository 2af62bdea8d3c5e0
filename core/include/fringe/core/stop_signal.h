// Ctrl-C and SIGTERM turned into a clean stop: while a StopSignals lives, SIGINT and SIGTERM
// only set a flag that the run loops poll (so a recording is closed and every frame accounted
// for instead of the process dying mid-write); the handlers from before are put back when it
// goes. One at a time per process: the handler writes one process-wide atomic.
//
// Threading: construct and destroy on the main thread; caught() from any thread.
#pragma once

namespace fringe {

class StopSignals {
 public:
  StopSignals();   // installs the handlers; nothing caught yet
  ~StopSignals();  // restores the handlers from before
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // SIGINT or SIGTERM once one arrived (the last one), kOtherStop after requestStop(), else 0.
  int caught() const;
  bool stopRequested() const { return caught() != 0; }
  // A stop for another reason (a window closed) that the same loops should see.
  void requestStop();
  // "interrupted (SIGINT)", "terminated (SIGTERM)", or "" for none or another reason.
  const char* reason() const;

  static constexpr int kOtherStop = -1;

 private:
  using Handler = void (*)(int);
  Handler old_int_ = nullptr, old_term_ = nullptr;
};

}  // namespace fringe
