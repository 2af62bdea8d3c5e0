// One-thread fringe-order tracking; see order_track.h.
#include "fringe/decode/order_track.h"

#include <algorithm>

namespace fringe::decode {

void SequentialOrderTrack::publish(ImageView<const float> coordinate) {
  if (coordinate.empty()) {
    has_ = false;
    return;
  }
  last_.reset(coordinate.width(), coordinate.height());
  for (int y = 0; y < coordinate.height(); ++y)
    std::copy_n(coordinate.row(y), coordinate.width(), last_.row(y));
  has_ = true;
}

}  // namespace fringe::decode
