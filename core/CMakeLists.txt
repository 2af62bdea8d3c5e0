# fringe::core — frames and image views, the frame pool, bounded queues and rings, the clock,
# Result/Status, logging, counters.
fringe_library(core SOURCES src/error.cpp src/log.cpp src/counters.cpp src/stop_signal.cpp)
