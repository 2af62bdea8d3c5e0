// Helpers shared by the tests: temporary folders, running the fringe binary, comparing phase
// maps with a known truth up to the per-region offset that spatial unwrapping leaves.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

namespace fringe::test {

// A fresh folder under the system temp dir, removed (recursively) on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs the built fringe binary with `args` (shell-quoted here), capturing both streams.
CommandResult runFringe(const std::vector<std::string>& args);

// Runs `command` in the shell and returns its stdout, trailing newlines and spaces removed.
std::string shellOutput(const std::string& command);

// Path of ../shared/data/real/<set>, or "" when the shared data is absent.
std::string realDataDir(const std::string& set);

// Unwrapping errors against a truth (radians; NaN = no truth): per connected label of
// `labels` (0 = ignore), the most common whole-turn offset between `unwrapped` and `truth` is
// removed, and pixels still more than pi off are counted. Pixels with NaN `unwrapped` are
// counted in `missing`.
struct PhaseComparison {
  uint64_t compared = 0;
  uint64_t wrong = 0;    // off by at least one fringe
  uint64_t missing = 0;  // truth exists, no unwrapped phase
  double rms = 0.0;      // radians, over the pixels that are not wrong
};
PhaseComparison comparePhase(ImageView<const float> unwrapped, ImageView<const float> truth,
                             ImageView<const uint8_t> labels);

// Wraps an unwrapped phase into [-pi, pi].
float wrapPhase(float phase);

// A display for the OpenGL tests: the one in $DISPLAY, or else an Xvfb (with Mesa's software
// OpenGL) started here on a free display number and stopped when the process exits. Returns
// the display name, or an error naming what is missing. Tests that need it do not skip.
Result<std::string> ensureDisplay();

}  // namespace fringe::test
