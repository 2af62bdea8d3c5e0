// See pattern_sequence.h.
#include "fringe/sync/pattern_sequence.h"

#include <string>

namespace fringe::sync {

Result<PatternSequence> PatternSequence::create(int pattern_count, int hold) {
  if (pattern_count < 1)
    return invalidArgument("a pattern sequence needs at least one pattern (got " +
                           std::to_string(pattern_count) + ")");
  if (hold < 1 || hold > 64)
    return invalidArgument("each pattern is held for 1 to 64 display frames (got " +
                           std::to_string(hold) + ")");
  return PatternSequence(pattern_count, hold);
}

}  // namespace fringe::sync
