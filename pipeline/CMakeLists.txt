# fringe::pipeline — the real-time pipeline: the stages of capture/, decode/ and io/ wired into
# threads (camera ring, framer, decode workers, in-order fan-out, disk writer, preview slot);
# the timeline assigner that gives frames their patterns from the projector's flips; and the
# run loop every live command shares (runner.h: signals, statistics, preview and projector
# ticks, summaries).
fringe_library(pipeline
  SOURCES src/pipeline.cpp src/order_chain.cpp src/timeline_assigner.cpp src/runner.cpp
  PUBLIC fringe::core fringe::decode fringe::io fringe::capture fringe::sync Threads::Threads
    nlohmann_json::nlohmann_json
  PRIVATE fringe::render)
