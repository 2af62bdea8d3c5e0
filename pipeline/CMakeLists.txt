# fringe::pipeline — the real-time pipeline: the stages of capture/, decode/ and io/ wired into
# threads (camera ring, framer, decode workers, in-order fan-out, disk writer, preview slot),
# and the timeline assigner that gives frames their patterns from the projector's flips.
fringe_library(pipeline
  SOURCES src/pipeline.cpp src/timeline_assigner.cpp
  PUBLIC fringe::core fringe::decode fringe::io fringe::capture fringe::sync Threads::Threads)
