// Which SIMD target the decode kernels run on. The choice is made once, at first use, from the
// CPU (best compiled target); FRINGE_SIMD=<name> in the environment or selectSimdTarget()
// restricts it, for benchmarks and for the tests that run every target against the reference.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::decode {

// Targets compiled into this build that this CPU can run, best first ("avx512", "avx2",
// "sse4", "neon", "scalar", ...).
std::vector<std::string> availableSimdTargets();

// The target the kernels dispatch to now.
std::string activeSimdTarget();

// Restricts dispatch to one target by name; "auto" restores the best. Not thread-safe: call
// before decoding starts.
Status selectSimdTarget(std::string_view name);

}  // namespace fringe::decode
