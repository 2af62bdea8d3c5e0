// A build configured without OpenCV contrib (structured_light, phase_unwrapping): the baseline
// row says why it is missing instead of a figure.
#include "baselines.h"

namespace fringe::bench {

OpenCvTimings runOpenCvBaseline(const uint8_t*, const uint8_t*, const uint8_t*, int, int, int,
                                bool) {
  OpenCvTimings t;
  t.ok = false;
  t.error = "OpenCV contrib (structured_light) was not found when Fringe was configured";
  return t;
}

}  // namespace fringe::bench
