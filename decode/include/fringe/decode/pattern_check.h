// The image self-check: which pattern a camera frame shows, read from the frame itself, so a
// dropped, doubled or hidden frame that the timing (or a free-running count) assigned to the
// wrong pattern is caught, excluded and the sequence realigned — without any marker in the
// patterns.
//
// How: a three-phase frame of pattern k is A + B cos(phi + 2 pi k / 3) per pixel. With the last
// verified frame of each pattern as references R_0..R_2, their per-pixel mean is A, and
// R_k - A = B cos(phi + 2 pi k / 3). The new frame minus A correlates (Pearson, over a sparse
// grid of well-modulated pixels) with R_k - A at about 1 for its own pattern and -0.5 for the
// two others; a frame exposed across a flip (a mix of two patterns) gives about 0.5 with both,
// a dark or wildly moving one nothing clear. The references are relabelled by nothing: their
// labels are the ones verified when they were taken, so absolute labels come from the timing at
// the start and are carried on by the check.
//
// Buffers are allocated once (create); check() allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/frame.h"
#include "fringe/core/result.h"

namespace fringe::decode {

struct PatternCheckOptions {
  int step = 4;                       // sample every step-th pixel in x and y
  double min_modulation = 6.0 / 255;  // reference modulation B below this: pixel not used
  int min_pixels = 64;                // fewer usable samples: no verdict
  double accept_correlation = 0.75;   // the best pattern's correlation must reach this ...
  double min_margin = 0.4;            // ... and exceed the second best by this much
  int realign_after = 2;              // consecutive frames agreeing on a shift before realigning
  bool exclude_unclear = false;       // frames the check cannot read: excluded (else trusted)
  std::vector<std::string> check() const;
};

enum class CheckVerdict { kConfirmed, kContradicted, kUnclear, kLearning, kUnassigned };
const char* checkVerdictName(CheckVerdict verdict);

struct PatternCheckResult {
  CheckVerdict verdict = CheckVerdict::kUnassigned;
  int assigned = -1;  // the pattern the frame came with (after earlier realignments)
  int seen = -1;      // the pattern the content says (-1: not clear)
  int pattern = -1;   // what the frame carries on with (-1: excluded)
  std::array<double, 3> correlation{};
  int pixels = 0;  // samples used
};

struct SelfCheckStats {
  uint64_t checked = 0, confirmed = 0, contradicted = 0, unclear = 0, excluded = 0;
  uint64_t realignments = 0;
};

class PatternSelfCheck {
 public:
  static Result<PatternSelfCheck> create(int width, int height, const PatternCheckOptions& options);

  // Checks one frame (three-phase, pattern_count 3) in capture order and sets its
  // info.pattern_index to the checked pattern, or -1 when it is excluded.
  PatternCheckResult check(Frame& frame);
  // Forget the references (after a camera restart, a sync loss or a scene cut).
  void reset();
  const SelfCheckStats& stats() const { return stats_; }
  int offset() const { return offset_; }

 private:
  PatternSelfCheck(int width, int height, const PatternCheckOptions& options);
  void sample(const Frame& frame, std::vector<float>& out) const;
  void classify(PatternCheckResult& r) const;

  int width_ = 0, height_ = 0;
  PatternCheckOptions options_;
  std::vector<float> current_;
  std::array<std::vector<float>, 3> references_;
  std::array<bool, 3> have_reference_{};
  int offset_ = 0;  // added (mod 3) to incoming assignments since the last realignment
  int pending_shift_ = 0, pending_count_ = 0;
  SelfCheckStats stats_;
};

}  // namespace fringe::decode
