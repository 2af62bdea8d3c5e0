// The projector's flips as they happen: which pattern went to the screen at which projector
// frame, and when. The projector loop (render/) publishes every flip here; frame<->pattern
// matching reads it to assign camera frames to patterns by time.
//
// Queue policy: latest-N. A fixed ring of `capacity` flips allocated once; publishing
// overwrites the oldest and never waits for readers (a reader holds the lock only to copy
// entries out). A reader that falls behind by more than the capacity learns it from the first
// frame still held, and can count what it lost.
//
// Threading: one publisher (the projector thread) and any number of readers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

#include "fringe/core/clock.h"

namespace fringe::sync {

struct ProjectorFlip {
  uint64_t frame = 0;    // projector frames since the loop started, from 0
  int pattern = 0;       // the pattern shown from this flip on
  MonotonicTime time{};  // when the flip was known done (after swap + finish)
  bool missed = false;   // came later than 1.5 display periods after the previous flip
};

class FlipTimeline {
 public:
  explicit FlipTimeline(std::size_t capacity = 1024);

  // Flips must come in frame order (gaps allowed: a projector that restarts its count is a
  // new timeline). Publisher thread only.
  void publish(const ProjectorFlip& flip);

  // The flip of projector frame `frame`, if it is still held.
  std::optional<ProjectorFlip> at(uint64_t frame) const;
  std::optional<ProjectorFlip> latest() const;
  // The last flip at or before `time` (the pattern on screen then), if still held.
  std::optional<ProjectorFlip> onScreenAt(MonotonicTime time) const;
  // Copies the held flips with frame >= from_frame, oldest first, up to out.capacity() of them
  // (out is cleared; it never grows, so a reader that reserved once never allocates). Returns
  // the oldest frame still held (> from_frame: frames were overwritten before this read).
  uint64_t readSince(uint64_t from_frame, std::vector<ProjectorFlip>& out) const;

  uint64_t published() const;
  std::size_t capacity() const { return ring_.size(); }

 private:
  // The logical index of the first held flip for which `before` is false (`before` holds for a
  // prefix of them); published_ when it holds for all. Call with the mutex held.
  template <typename Before>
  uint64_t firstHeldFailing(const Before& before) const;  // defined and used in the .cpp

  mutable std::mutex mutex_;
  std::vector<ProjectorFlip> ring_;  // published flip i at ring_[i % capacity]
  uint64_t published_ = 0;           // flips published so far
};

}  // namespace fringe::sync
