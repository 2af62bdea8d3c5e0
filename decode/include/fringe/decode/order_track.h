// Temporal fringe-order tracking for the tracked method (pattern_set.h, kTracked): a depth
// frame's absolute projector coordinates are the prior for the next frame's fringe orders.
//
// At 60 fps a surface moves a small fraction of a fine fringe between consecutive camera frames
// (a head turning at 60 deg/s: about 1 projector pixel a frame against a 20 px period), so the
// previous frame's coordinate u_prev predicts the current one to well within half a fringe.
// The decoder unwraps each frame spatially into regions (each with one unknown fringe order);
// every pixel of a region that had a coordinate one frame earlier votes for the order that puts
// it nearest u_prev. A region is resolved by a clear majority of votes, or by the marker stripe
// where it sees it; where the two disagree, or the votes do, the region gets no depth. So the
// marker seeds a surface once and tracking carries its order on while it stays in view; a pixel
// uncovered by motion joins a tracked region through spatial unwrapping, or waits for the marker.
//
// The link between consecutive windows is this interface: MetricDecoder::decode() calls
// previous() once it has its regions, and publish() once its coordinates are final (before
// triangulation). A pipeline decoding windows on several threads implements it so that window
// n's previous() returns what window n - 1 published (pipeline.cpp); SequentialOrderTrack is the
// one-thread version (tests, tools decoding a sequence in order).
#pragma once

#include <cstdint>

#include "fringe/core/image.h"

namespace fringe::decode {

class OrderTrackLink {
 public:
  virtual ~OrderTrackLink() = default;
  // The previous window's absolute coordinates (NaN where it had none), or an empty view when
  // there is no usable previous window (the first one, or frames lost between them). Valid
  // until publish() returns.
  virtual ImageView<const float> previous() = 0;
  // This window's coordinates (NaN where none); an empty view: none at all.
  virtual void publish(ImageView<const float> coordinate) = 0;
};

// One thread, windows in order: keeps the last published coordinates. forget() drops them (a
// gap in the stream: the next window starts untracked).
class SequentialOrderTrack final : public OrderTrackLink {
 public:
  ImageView<const float> previous() override {
    return has_ ? last_.cview() : ImageView<const float>{};
  }
  void publish(ImageView<const float> coordinate) override;
  void forget() { has_ = false; }

 private:
  Image<float> last_;
  bool has_ = false;
};

}  // namespace fringe::decode
