// MetricDecoder, marker and tracked methods: regions, their contrast profiles and the marker
// (see metric_decoder.h; the unwrapping and cuts in metric_unwrap.cpp, the votes in metric_votes.cpp).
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
using detail::kMinusInverseTwoPi;
using detail::kNaN;

std::pair<std::vector<MetricDecoder::Run>::const_iterator, std::vector<MetricDecoder::Run>::const_iterator>
MetricDecoder::runsOfRows(int y0, int y1) const {
  auto by_row = [](const Run& run, int y) { return run.y < y; };
  const auto first = std::lower_bound(runs_.cbegin(), runs_.cend(), y0, by_row);
  return {first, std::lower_bound(first, runs_.cend(), y1, by_row)};
}

void MetricDecoder::markerCoordinates() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const PatternSetSpec& spec = options_.patterns;
  const double period = levels_.back();
  const double extent = spec.extent();
  unwrapInBands();

  separateDepthSteps();

  // Regions: 4-connected components of unwrapped pixels (each was unwrapped from its own seed,
  // so each has its own unknown fringe order).
  // Run-based: the row runs of unwrapped pixels, joined (union-find) with the runs they touch
  // in the row above, then numbered in raster order of their first pixel (which does not
  // depend on how the unions went, so the row bands below give the same numbers as one pass).
  auto find = [this](int32_t run) {
    while (runs_[std::size_t(run)].parent != run) {
      int32_t& parent = runs_[std::size_t(run)].parent;
      parent = runs_[std::size_t(parent)].parent;  // path halving
      run = parent;
    }
    return run;
  };
  // Joins the runs [row, row_end) with the overlapping ones of the row above, [above, above_end).
  auto joinRows = [&](std::vector<Run>& runs, std::size_t above, std::size_t above_end, std::size_t row,
                      std::size_t row_end, auto&& find_in) {
    for (std::size_t k = row; k < row_end; ++k) {
      const Run& run = runs[k];
      while (above < above_end && runs[above].x_end < run.x_begin) ++above;
      for (std::size_t a = above; a < above_end && runs[a].x_begin <= run.x_end; ++a) {
        const int32_t ra = find_in(int32_t(a)), rb = find_in(int32_t(k));
        if (ra != rb) runs[std::size_t(std::max(ra, rb))].parent = std::min(ra, rb);
      }
    }
  };
  labels_.reset(w, h);
  std::array<int, kMaxBands> band_first_row{};
  forBands(h, [&](int band, int y0, int y1) {
    band_first_row[std::size_t(band)] = y0;
    std::vector<Run>& runs = band_runs_[std::size_t(band)];
    runs.clear();
    auto find_local = [&runs](int32_t run) {
      while (runs[std::size_t(run)].parent != run) {
        int32_t& parent = runs[std::size_t(run)].parent;
        parent = runs[std::size_t(parent)].parent;
        run = parent;
      }
      return run;
    };
    std::size_t above_begin = 0, above_end = 0;  // the previous row's runs
    for (int y = y0; y < y1; ++y) {
      std::fill(labels_.row(y), labels_.row(y) + w, -1);
      const uint8_t* state = r.state.row(y);
      const std::size_t row_begin = runs.size();
      for (int x = 0; x < w;) {
        if (state[x] != pixel_state::kUnwrapped) {
          ++x;
          continue;
        }
        const int x0 = x;
        while (x < w && state[x] == pixel_state::kUnwrapped) ++x;
        runs.push_back({y, x0, x - 1, int32_t(runs.size())});
      }
      joinRows(runs, above_begin, above_end, row_begin, runs.size(), find_local);
      above_begin = row_begin;
      above_end = runs.size();
    }
  });
  // The bands' runs in one list (parents renumbered), joined across the bands' edges.
  runs_.clear();
  std::array<std::size_t, kMaxBands + 1> band_first_run{};
  const int bands = bandCount();
  for (int band = 0; band < bands; ++band) {
    band_first_run[std::size_t(band)] = runs_.size();
    const int32_t offset = int32_t(runs_.size());
    for (const Run& run : band_runs_[std::size_t(band)]) runs_.push_back({run.y, run.x_begin, run.x_end, run.parent + offset});
  }
  band_first_run[std::size_t(bands)] = runs_.size();
  for (int band = 1; band < bands; ++band) {
    const std::size_t first = band_first_run[std::size_t(band)], end = band_first_run[std::size_t(band) + 1];
    if (first == end || first == 0) continue;
    const int y0 = band_first_row[std::size_t(band)];
    std::size_t row_end = first;
    while (row_end < end && runs_[row_end].y == y0) ++row_end;
    std::size_t above = first;
    while (above > 0 && runs_[above - 1].y == y0 - 1) --above;
    joinRows(runs_, above, first, first, row_end, find);
  }
  int regions = 0;
  run_label_.assign(runs_.size(), -1);  // per root: its region
  run_region_.resize(runs_.size());
  for (std::size_t k = 0; k < runs_.size(); ++k) {
    int32_t& label = run_label_[std::size_t(find(int32_t(k)))];
    if (label < 0) label = regions++;
    run_region_[k] = label;
  }
  // Labels and each region's range of fringes (period bins, in the region's own numbering:
  // u_rel / P), per band, then the bands' ranges merged.
  band_bin_range_.assign(std::size_t(bands) * std::size_t(regions),
                         {std::numeric_limits<int32_t>::max(), std::numeric_limits<int32_t>::min()});
  forBands(h, [&](int band, int y0, int y1) {
    std::pair<int32_t, int32_t>* range = band_bin_range_.data() + std::size_t(band) * std::size_t(regions);
    const auto [first, last] = runsOfRows(y0, y1);
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      const int32_t label = run_region_[std::size_t(it - runs_.cbegin())];
      int32_t* labels = labels_.row(run.y);
      const float* u = unwrapped_.row(run.y);
      int32_t lo = range[label].first, hi = range[label].second;
      for (int x = run.x_begin; x <= run.x_end; ++x) {
        labels[x] = label;
        const int32_t bin = detail::floorToInt(u[x] * kMinusInverseTwoPi);
        lo = std::min(lo, bin);
        hi = std::max(hi, bin);
      }
      range[label] = {lo, hi};
    }
  });
  region_bin_min_.assign(std::size_t(regions), std::numeric_limits<int32_t>::max());
  region_bin_max_.assign(std::size_t(regions), std::numeric_limits<int32_t>::min());
  for (int band = 0; band < bands; ++band) {
    const std::pair<int32_t, int32_t>* range = band_bin_range_.data() + std::size_t(band) * std::size_t(regions);
    for (std::size_t k = 0; k < std::size_t(regions); ++k) {
      region_bin_min_[k] = std::min(region_bin_min_[k], range[k].first);
      region_bin_max_[k] = std::max(region_bin_max_[k], range[k].second);
    }
  }
  region_first_bin_.resize(std::size_t(regions) + 1);
  int32_t total_bins = 0;
  for (int k = 0; k < regions; ++k) {
    region_first_bin_[std::size_t(k)] = total_bins;
    total_bins += region_bin_max_[std::size_t(k)] - region_bin_min_[std::size_t(k)] + 1;
  }
  region_first_bin_[std::size_t(regions)] = total_bins;
  // Contrast profile: mean B/A per fringe of each region, per row band, summed in fixed point
  // (2^-24) so the bands' sums merge exactly whatever the split. The runs hold every labelled
  // pixel (in raster order), so this and the passes below visit only those. With several
  // stripe families, one profile per family (family f's bins follow f * bins), from the pixels
  // marker_family_ gives to it.
  constexpr double kRatioScale = 16777216.0;
  const std::size_t bins = std::size_t(total_bins);
  const int families = std::max(1, spec.marker_families);
  const std::size_t family_bins = bins * std::size_t(families);
  band_bin_sum_.assign(std::size_t(bands) * family_bins, 0);
  band_bin_count_.assign(std::size_t(bands) * family_bins, 0);
  // Several stripes: each region's offsets from the depth window's middle, with the profile.
  const bool stripes = spec.marker_spacing > 0;
  constexpr double kOffsetScale = 256.0;
  const float coordinate_per_radian = float(period * detail::kInverseTwoPi);
  band_offset_sum_.assign(stripes ? std::size_t(bands) * std::size_t(regions) : 0, 0);
  band_offset_count_.assign(band_offset_sum_.size(), 0);
  forBands(h, [&](int band, int y0, int y1) {
    int64_t* sums = band_bin_sum_.data() + std::size_t(band) * family_bins;
    uint32_t* counts = band_bin_count_.data() + std::size_t(band) * family_bins;
    const auto [first, last] = runsOfRows(y0, y1);
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      const int32_t k = run_region_[std::size_t(it - runs_.cbegin())];
      const float* modulation = r.modulation.row(run.y);
      const uint8_t* texture = r.texture.row(run.y);
      const float* u = unwrapped_.row(run.y);
      const int32_t offset = region_first_bin_[std::size_t(k)] - region_bin_min_[std::size_t(k)];
      const uint8_t* family = families > 1 ? marker_family_.row(run.y) : nullptr;
      if (stripes) {
        const float* middle = marker_window_middle_.row(run.y);
        int64_t run_sum = 0;
        uint64_t run_count = 0;
        for (int x = run.x_begin; x <= run.x_end; ++x) {
          if (!std::isfinite(middle[x])) continue;
          run_sum += int64_t(std::lrint(double(middle[x] + u[x] * coordinate_per_radian) * kOffsetScale));
          ++run_count;
        }
        band_offset_sum_[std::size_t(band) * std::size_t(regions) + std::size_t(k)] += run_sum;
        band_offset_count_[std::size_t(band) * std::size_t(regions) + std::size_t(k)] += run_count;
      }
      // A fringe spans many pixels of a run: sum in registers until the bin changes (adding to
      // memory pixel by pixel would chain every add through a store).
      int32_t open_bin = -1;
      int64_t open_sum = 0;
      uint32_t open_count = 0;
      for (int x = run.x_begin; x <= run.x_end; ++x) {
        const float b = modulation[x];
        const float a = float(texture[x]) - b;
        if (!(a > 1.0f)) continue;
        int32_t bin = detail::floorToInt(u[x] * kMinusInverseTwoPi) + offset;
        if (family != nullptr) {
          if (family[x] == kNoFamily) continue;
          bin += int32_t(family[x]) * int32_t(bins);
        }
        if (bin != open_bin) {
          if (open_count > 0) {
            sums[std::size_t(open_bin)] += open_sum;
            counts[std::size_t(open_bin)] += open_count;
          }
          open_bin = bin;
          open_sum = 0;
          open_count = 0;
        }
        open_sum += int64_t(double(b / a) * kRatioScale + 0.5);
        ++open_count;
      }
      if (open_count > 0) {
        sums[std::size_t(open_bin)] += open_sum;
        counts[std::size_t(open_bin)] += open_count;
      }
    }
  });
  bin_ratio_sum_.assign(family_bins, 0);
  bin_count_.assign(family_bins, 0);
  for (int band = 0; band < bands; ++band) {
    const int64_t* sums = band_bin_sum_.data() + std::size_t(band) * family_bins;
    const uint32_t* counts = band_bin_count_.data() + std::size_t(band) * family_bins;
    for (std::size_t i = 0; i < family_bins; ++i) {
      bin_ratio_sum_[i] += sums[i];
      bin_count_[i] += counts[i];
    }
  }
  region_offset_sum_.assign(stripes ? std::size_t(regions) : 0, 0);
  region_offset_count_.assign(region_offset_sum_.size(), 0);
  for (int band = 0; stripes && band < bands; ++band) {
    for (std::size_t k = 0; k < std::size_t(regions); ++k) {
      region_offset_sum_[k] += band_offset_sum_[std::size_t(band) * std::size_t(regions) + k];
      region_offset_count_[k] += band_offset_count_[std::size_t(band) * std::size_t(regions) + k];
    }
  }

  // The marker: the fringe whose contrast is lowest against its two neighbours, if it stands
  // out clearly (kMarkerContrast expected, no second candidate). With several stripes the
  // fringes a whole spacing away are stripes too: they must not look like plain fringes, and
  // a rival is looked for only between them.
  constexpr uint32_t kMinBinPixels = 20;
  constexpr double kAccept = 0.5 * (1.0 + kMarkerContrast);  // halfway between marker and fringe
  constexpr double kRival = 0.85;
  region_order_.assign(std::size_t(regions), std::numeric_limits<int64_t>::min());
  const int spacing = stripes ? spec.marker_spacing : 0;
  // A cut whose two sides (beyond the band removed around it) are still one region: the step
  // it marks did not separate the surfaces. A few such edges are noise on a smooth surface; a
  // line of them is a depth step the unwrapping went round, and the region's fringe order
  // cannot hold on both sides of it.
  constexpr uint32_t kLeakyCutLimit = 16;
  leaky_cuts_.assign(std::size_t(regions), 0);
  // The sides: the first labelled pixel within kLeakySearch pixels beyond the step's two pixels
  // (the removal around a step can be wider than one pixel).
  constexpr int kLeakySearch = 6;
  for (const auto& [i, stride] : cut_edges_) {
    const int x = i % w, y = i / w;
    const int room_before = stride == 1 ? x : y, room_after = stride == 1 ? w - 1 - x : h - 1 - y;
    int32_t before = -1, after = -1;
    for (int k = 2; k <= std::min(kLeakySearch + 1, room_before) && before < 0; ++k) before = labels_.data()[i - k * stride];
    for (int k = 3; k <= std::min(kLeakySearch + 2, room_after) && after < 0; ++k) after = labels_.data()[i + k * stride];
    if (before >= 0 && before == after) ++leaky_cuts_[std::size_t(before)];
  }
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  region_refused_.assign(std::size_t(regions), 0);
  // Bin b of the family whose profile starts at `base`.
  auto score = [&](std::size_t base, int32_t b, int32_t first, int32_t last) {
    const uint32_t* count = bin_count_.data() + base;
    if (b <= first || b >= last || count[b] < kMinBinPixels || count[b - 1] < kMinBinPixels ||
        count[b + 1] < kMinBinPixels) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    auto mean = [&](int32_t i) {
      return double(bin_ratio_sum_[base + std::size_t(i)]) / kRatioScale / double(count[i]);
    };
    return mean(b) / (0.5 * (mean(b - 1) + mean(b + 1)));
  };
  // floor-mod: which residue of the spacing a bin is (bins are offsets from `first`).
  auto congruent = [spacing](int32_t a, int32_t b) { return spacing > 0 && (a - b) % spacing == 0; };
  // Region k's order from family `family`'s stripe, or kNone: the fringe of lowest contrast
  // against its neighbours, if it stands out clearly (no rival between it and the fringes a
  // whole spacing away, which must look like stripes too); with several stripes, the one whose
  // order puts the region's mean offset nearest the window's middle, none if even that one
  // leaves it outside the window (a surface beyond it).
  auto stripeOrder = [&](int k, int family, int32_t first, int32_t last) -> int64_t {
    const std::size_t base = std::size_t(family) * bins;
    double best_score = 1e9;
    int32_t best_bin = -1;
    for (int32_t b = first + 1; b < last; ++b) {
      const double s = score(base, b, first, last);
      if (s < best_score) {
        best_score = s;
        best_bin = b;
      }
    }
    if (best_bin < 0 || best_score > kAccept) return kNone;
    for (int32_t b = first + 1; b < last; ++b) {
      if (b == best_bin) continue;
      const double s = score(base, b, first, last);
      if (std::isnan(s)) continue;
      if (!(congruent(b, best_bin) ? s <= kRival : s >= kRival)) return kNone;
    }
    const std::vector<int>& marker_fringes = marker_fringes_[std::size_t(family)];
    const int64_t relative_fringe = int64_t(best_bin - first) + region_bin_min_[std::size_t(k)];
    if (!stripes) return int64_t(marker_fringes.front()) - relative_fringe;
    if (region_offset_count_[std::size_t(k)] == 0) return kNone;
    const double mean_offset =
        double(region_offset_sum_[std::size_t(k)]) / kOffsetScale / double(region_offset_count_[std::size_t(k)]);
    double nearest = std::numeric_limits<double>::infinity();
    int64_t order = kNone;
    for (const int fringe : marker_fringes) {
      const int64_t candidate = int64_t(fringe) - relative_fringe;
      const double distance = std::fabs(double(candidate) * period - mean_offset);
      if (distance < nearest) {
        nearest = distance;
        order = candidate;
      }
    }
    return nearest > marker_window_half_ + 0.5 * period ? kNone : order;
  };
  for (int k = 0; k < regions; ++k) {
    if (leaky_cuts_[std::size_t(k)] >= kLeakyCutLimit) {
      ++r.marker_regions_refused;
      region_refused_[std::size_t(k)] = 1;
      continue;
    }
    const int32_t first = region_first_bin_[std::size_t(k)], last = region_first_bin_[std::size_t(k) + 1] - 1;
    // Each family's stripe alone gives the order; families that see one must agree.
    int64_t order = kNone;
    bool conflict = false;
    for (int family = 0; family < families && !conflict; ++family) {
      const int64_t found = stripeOrder(k, family, first, last);
      if (found == kNone) continue;
      if (order != kNone && found != order) conflict = true;
      order = found;
    }
    if (conflict) {
      ++r.marker_regions_refused;
      region_refused_[std::size_t(k)] = 1;
      continue;
    }
    if (order == kNone) continue;
    region_order_[std::size_t(k)] = order;
    ++r.marker_regions_resolved;
  }
  r.marker_regions = regions;
  if (spec.method == AbsoluteMethod::kTracked && order_track_ != nullptr) trackOrders(regions);

  // Every pixel outside the runs: no coordinate, and a reason of its own or kRemoved; then the
  // runs' pixels their coordinate. Per pixel, so in row bands (the runs are in raster order:
  // a band takes the runs of its rows).
  const bool has_prior = !track_previous_.empty();
  std::array<std::array<uint64_t, 3>, kMaxBands> rejected{};  // no marker, range, track
  forBands(h, [&](int band, int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      uint8_t* state = r.state.row(y);
      float* coordinate = r.coordinate.row(y);
      for (int x = 0; x < w; ++x) {
        coordinate[x] = kNaN;
        if (state[x] != pixel_state::kUnwrapped && state[x] <= pixel_state::kMaxBadness) state[x] = pixel_state::kRemoved;
      }
    }
    const auto [first, last] = runsOfRows(y0, y1);
    uint64_t& no_marker = rejected[std::size_t(band)][0];
    uint64_t& out_of_range = rejected[std::size_t(band)][1];
    uint64_t& off_track = rejected[std::size_t(band)][2];
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      uint8_t* state = r.state.row(run.y);
      float* coordinate = r.coordinate.row(run.y);
      const int32_t* labels = labels_.row(run.y);  // splitByVotes() may have relabelled pixels
      const float* unwrapped = unwrapped_.row(run.y);
      const float* before = has_prior ? track_previous_.row(run.y) : nullptr;
      for (int x = run.x_begin; x <= run.x_end; ++x) {
        const int64_t order = region_order_[std::size_t(labels[x])];
        if (order == kNone) {
          state[x] = pixel_state::kRemoved;
          ++no_marker;
          continue;
        }
        const double u = (double(order) - double(unwrapped[x]) * detail::kInverseTwoPi) * period;
        if (!(u >= -0.5 && u <= extent - 0.5)) {
          state[x] = pixel_state::kRemoved;
          ++out_of_range;
          continue;
        }
        // Its own prior: a pixel its region's order puts a fringe from where it was a frame ago
        // sits on a part of the region that moved with another surface.
        if (has_prior && std::isfinite(before[x]) && std::fabs(u - double(before[x])) > kMaxTrackedShift * period) {
          state[x] = pixel_state::kRemoved;
          ++off_track;
          continue;
        }
        state[x] = 0;
        coordinate[x] = float(u);
      }
    }
  });
  for (const auto& counts : rejected) {
    r.rejected_no_marker += counts[0];
    r.rejected_range += counts[1];
    r.rejected_track += counts[2];
  }
  track_previous_ = {};
  // The next window's prior: published before triangulation, so a pipeline's next worker
  // need not wait for it.
  if (spec.method == AbsoluteMethod::kTracked && order_track_ != nullptr) {
    order_track_->publish(r.coordinate.cview());
    published_ = true;
  }
}

}  // namespace fringe::decode
