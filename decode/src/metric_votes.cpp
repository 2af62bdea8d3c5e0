// MetricDecoder, tracked method: the previous window's votes for each region's fringe order
// and the split of regions whose votes disagree (see metric_decoder.h, order_track.h).
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/types.h"
#include "metric_decoder_internal.h"

namespace fringe::decode {

using detail::kMaxTrackedShift;

void MetricDecoder::trackOrders(int regions) {
  MetricResult& r = result_;
  const ImageView<const float> previous = order_track_->previous();
  track_previous_ = {};
  if (previous.empty() || previous.width() != r.width || previous.height() != r.height) return;
  track_previous_ = previous;
  const double period = levels_.back();
  const double inverse_period = 1.0 / period;
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  // A vote is the order that puts the pixel nearest its previous coordinate; a pixel that moved
  // by more than kMaxShift of a fringe since (or whose region's unwrapping disagrees with it by
  // that much) is no evidence either way.
  constexpr double kMaxShift = kMaxTrackedShift;
  constexpr uint32_t kMinVotes = 16;
  constexpr double kMajority = 0.95;
  // Pass 1: each region's candidate (Boyer-Moore majority vote); pass 2: its support. Both in
  // row bands, each band's share of a region's votes apart, merged in band order.
  const int bands = bandCount();
  const std::size_t region_count = std::size_t(regions);
  band_votes_.assign(std::size_t(bands) * region_count, RegionVote{});
  region_vote_.assign(region_count, RegionVote{});
  constexpr int32_t kNoVote = std::numeric_limits<int32_t>::min();
  pixel_vote_.reset(r.width, r.height);
  forBands(r.height, [&](int band, int y0, int y1) {
    for (int y = y0; y < y1; ++y) std::fill(pixel_vote_.row(y), pixel_vote_.row(y) + r.width, kNoVote);
    RegionVote* shares = band_votes_.data() + std::size_t(band) * region_count;
    // The runs hold every labelled, unwrapped pixel, in raster order (the vote's order).
    const auto [first, last] = runsOfRows(y0, y1);
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      RegionVote& share = shares[std::size_t(labels_.row(run.y)[run.x_begin])];
      const float* before = previous.row(run.y);
      const float* unwrapped = unwrapped_.row(run.y);
      int32_t* votes = pixel_vote_.row(run.y);
      // The region's vote state in registers for the run (written back after it).
      int64_t candidate = share.candidate;
      uint32_t weight = share.weight, total = share.total;
      for (int x = run.x_begin; x <= run.x_end; ++x) {
        const float b = before[x];
        if (!(b == b)) continue;  // NaN: no coordinate a frame ago (never infinite)
        const double d = double(b) * inverse_period + double(unwrapped[x]) * detail::kInverseTwoPi;
        // The nearest order (ties, half a fringe off, fail the shift test either way).
        const int64_t order = detail::floorToInt(d + 0.5);
        if (std::fabs(d - double(order)) > kMaxShift) continue;
        votes[x] = int32_t(order);
        ++total;
        if (weight == 0) {
          candidate = order;
          weight = 1;
        } else if (candidate == order) {
          ++weight;
        } else {
          --weight;
        }
      }
      share.candidate = candidate;
      share.weight = weight;
      share.total = total;
    }
  });
  for (int band = 0; band < bands; ++band) {
    const RegionVote* shares = band_votes_.data() + std::size_t(band) * region_count;
    for (std::size_t k = 0; k < region_count; ++k) {
      RegionVote& v = region_vote_[k];
      const RegionVote& b = shares[k];
      v.total += b.total;
      if (b.weight == 0) continue;
      if (v.weight == 0 || v.candidate == b.candidate) {
        v.weight += b.weight;
        v.candidate = b.candidate;
      } else if (v.weight >= b.weight) {
        v.weight -= b.weight;
      } else {
        v.weight = b.weight - v.weight;
        v.candidate = b.candidate;
      }
    }
  }
  forBands(r.height, [&](int band, int y0, int y1) {
    RegionVote* shares = band_votes_.data() + std::size_t(band) * region_count;
    const auto [first, last] = runsOfRows(y0, y1);
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      const std::size_t region = std::size_t(labels_.row(run.y)[run.x_begin]);
      const int32_t* votes = pixel_vote_.row(run.y);
      const int64_t candidate = region_vote_[region].candidate;
      uint32_t support = 0;
      for (int x = run.x_begin; x <= run.x_end; ++x) support += votes[x] != kNoVote && votes[x] == candidate;
      shares[region].support += support;
    }
  });
  for (int band = 0; band < bands; ++band) {
    const RegionVote* shares = band_votes_.data() + std::size_t(band) * region_count;
    for (std::size_t k = 0; k < region_count; ++k) region_vote_[k].support += shares[k].support;
  }
  region_split_.assign(std::size_t(regions), 0);
  bool any_split = false;
  for (int k = 0; k < regions; ++k) {
    const std::size_t region = std::size_t(k);
    const RegionVote& vote = region_vote_[region];
    if (vote.total < kMinVotes) continue;
    // A region a depth step runs through (refused by the cuts) joins two surfaces in one
    // numbering; where both had coordinates a frame ago their votes differ by the step's whole
    // fringes, and the region is split by them below.
    const bool joined = region_refused_[region] != 0;
    int64_t& order = region_order_[region];
    const bool agreed = !joined && double(vote.support) >= kMajority * double(vote.total);
    if (agreed && order != kNone && order != vote.candidate) {
      // The votes agree among themselves but not with the marker: neither can be trusted.
      --r.marker_regions_resolved;
      order = kNone;
      ++r.tracking_refused;
      continue;
    }
    if (agreed) {
      ++r.tracked_regions;
      order = vote.candidate;
      continue;
    }
    if (order != kNone) --r.marker_regions_resolved;
    order = kNone;
    region_split_[region] = 1;
    any_split = true;
  }
  if (any_split) splitByVotes();
}

// Regions whose votes split (two surfaces joined by the spatial unwrapping): each 4-connected
// patch of pixels that voted the same order becomes a region of its own with that order, if it
// is large enough to be a surface rather than the scatter along the step; the rest of the
// region (unvoted pixels, small patches) gets no depth.
void MetricDecoder::splitByVotes() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  constexpr int32_t kNoVote = std::numeric_limits<int32_t>::min();
  constexpr std::size_t kMinPatch = 64;
  const int32_t nothing = int32_t(region_order_.size());
  region_order_.push_back(kNone);
  for (int start = 0; start < w * h; ++start) {
    const int32_t k = labels_.data()[start];
    if (k < 0 || k >= nothing || !region_split_[std::size_t(k)]) continue;
    const int32_t vote = pixel_vote_.data()[start];
    if (vote == kNoVote) {
      labels_.data()[start] = nothing;
      continue;
    }
    // Flood the patch, relabelling it as it goes (so it is visited once).
    const int32_t patch = int32_t(region_order_.size());
    region_order_.push_back(kNone);
    patch_pixels_.clear();
    label_stack_.clear();
    label_stack_.push_back(start);
    labels_.data()[start] = patch;
    while (!label_stack_.empty()) {
      const int32_t i = label_stack_.back();
      label_stack_.pop_back();
      patch_pixels_.push_back(i);
      const int x = i % w, y = i / w;
      const int32_t neighbours[4] = {x > 0 ? i - 1 : -1, x + 1 < w ? i + 1 : -1, y > 0 ? i - w : -1,
                                     y + 1 < h ? i + w : -1};
      for (int32_t nb : neighbours) {
        if (nb >= 0 && labels_.data()[nb] == k && pixel_vote_.data()[nb] == vote) {
          labels_.data()[nb] = patch;
          label_stack_.push_back(nb);
        }
      }
    }
    if (patch_pixels_.size() >= kMinPatch) {
      region_order_[std::size_t(patch)] = vote;
      ++r.tracked_regions;
    } else {
      for (int32_t i : patch_pixels_) labels_.data()[i] = nothing;
    }
  }
}

}  // namespace fringe::decode
