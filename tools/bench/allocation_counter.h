// Heap allocation counting for the benchmarks: the fringe binary replaces the global
// operator new with one that counts calls (a relaxed atomic increment: no measurable cost),
// so `fringe bench pipeline` can report allocations per frame in steady state.
#pragma once

#include <cstdint>

namespace fringe::bench {

// Calls of any global operator new so far, in every thread.
uint64_t heapAllocations();

}  // namespace fringe::bench
