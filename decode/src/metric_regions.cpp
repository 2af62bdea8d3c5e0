// MetricDecoder, marker and tracked methods: depth-step cuts, regions, the marker, the votes of
// the previous frame and the split of joined regions (see metric_decoder.h, order_track.h).
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"
#include "metric_decoder_internal.h"
#include "step_kernels.h"

namespace fringe::decode {

using detail::kMaxTrackedShift;
using detail::kMinusInverseTwoPi;
using detail::kNaN;

// Spatial unwrapping joins every pixel it can reach, so a surface before another one (a face
// before a wall) that touches it in the image without a shadow between them becomes one region
// with one fringe order: a marker on the near surface would then place the far one whole
// fringes off. Where two unwrapped neighbours differ in a way no smooth surface does, the step
// is cut: a phase step unlike the steps either side of it along the same line (a depth step
// moves the phase by an arbitrary amount; a smooth surface changes its slope gradually), or an
// abrupt change in the fringes' brightness (the near surface seen at another angle, under
// another share of the projector's light). Both pixels of a cut and their 8 neighbours are
// removed, closing the small gaps a step leaves where its phase jump happens to look smooth;
// the regions left each need their own marker. Where a step's phase jump is a whole number of
// fringes along a stretch of it, nothing in the phase shows it, and the two surfaces stay one
// region: markerCoordinates() then refuses a region that a cut runs through (see
// kLeakyCutLimit) rather than give one of the surfaces a depth whole fringes off.
// In three passes over row bands, each writing its own rows only: the steps each row's test
// finds (reading the unchanged state of rows y-1..y+2), the pixels on them, and the removal of
// every unwrapped pixel within one pixel of those.
void MetricDecoder::separateDepthSteps() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  step_edge_.reset(w, h);
  step_suspect_.reset(w, h);
  row_has_steps_.assign(std::size_t(h), 0);
  row_has_edges_.assign(std::size_t(h), 0);
  forBands(h, [&](int band, int y0, int y1) {
    std::vector<std::pair<int32_t, int32_t>>& cuts = band_cut_edges_[std::size_t(band)];
    cuts.clear();
    for (int y = y0; y < y1; ++y) {
      detail::StepRow row;
      row.width = w;
      row.u = unwrapped_.row(y);
      row.b = r.modulation.row(y);
      row.texture = r.texture.row(y);
      row.state = r.state.row(y);
      if (y + 1 < h) {
        row.u_below = unwrapped_.row(y + 1);
        row.b_below = r.modulation.row(y + 1);
        row.texture_below = r.texture.row(y + 1);
        row.state_below = r.state.row(y + 1);
      }
      if (y > 0) {
        row.u_above = unwrapped_.row(y - 1);
        row.state_above = r.state.row(y - 1);
      }
      if (y + 2 < h) {
        row.u_two_below = unwrapped_.row(y + 2);
        row.state_two_below = r.state.row(y + 2);
      }
      uint8_t* suspect = step_suspect_.row(y);
      if (detail::findSteps(row, suspect) == 0) continue;  // most rows
      row_has_steps_[std::size_t(y)] = 1;
      const int i0 = y * w;
      for (int x = 0; x < w; ++x) {
        const uint8_t sx = suspect[x];
        if ((sx & 1) && x >= 2 && x + 3 < w) cuts.push_back({i0 + x, 1});
        if ((sx & 2) && y >= 2 && y + 3 < h) cuts.push_back({i0 + x, w});
      }
    }
  });
  // The step pixels: both ends of a step, x -> x + 1 (this row's) or (x, y - 1) -> (x, y).
  forBands(h, [&](int, int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const bool own = row_has_steps_[std::size_t(y)] != 0, above = y > 0 && row_has_steps_[std::size_t(y) - 1] != 0;
      if (!own && !above) continue;
      uint8_t* edge = step_edge_.row(y);
      std::fill(edge, edge + w, uint8_t(0));
      if (own) {
        const uint8_t* suspect = step_suspect_.row(y);
        for (int x = 0; x < w; ++x) {
          if (suspect[x] & 1) edge[x] = edge[x + 1] = 1;
          if (suspect[x] & 2) edge[x] = 1;
        }
      }
      if (above) {
        const uint8_t* suspect = step_suspect_.row(y - 1);
        for (int x = 0; x < w; ++x) {
          if (suspect[x] & 2) edge[x] = 1;
        }
      }
      row_has_edges_[std::size_t(y)] = 1;
    }
  });
  // Every unwrapped pixel within one pixel (8-neighbourhood) of a step pixel is removed.
  std::array<uint64_t, kMaxBands> removed{};
  forBands(h, [&](int band, int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const int ya = std::max(0, y - 1), yb = std::min(h - 1, y + 1);
      bool near = false;
      for (int yy = ya; yy <= yb; ++yy) near = near || row_has_edges_[std::size_t(yy)] != 0;
      if (!near) continue;
      uint8_t* state = r.state.row(y);
      for (int yy = ya; yy <= yb; ++yy) {
        if (row_has_edges_[std::size_t(yy)] == 0) continue;
        const uint8_t* edge = step_edge_.row(yy);
        for (int x = 0; x < w; ++x) {
          if (edge[x] != 1) continue;
          for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
            if (state[xx] == pixel_state::kUnwrapped) {
              state[xx] = pixel_state::kRemoved;
              ++removed[std::size_t(band)];
            }
          }
        }
      }
    }
  });
  for (uint64_t n : removed) r.rejected_discontinuity += n;
  cut_edges_.clear();
  for (int band = 0; band < bandCount(); ++band)
    cut_edges_.insert(cut_edges_.end(), band_cut_edges_[std::size_t(band)].begin(), band_cut_edges_[std::size_t(band)].end());
}

void MetricDecoder::unwrapInBands() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const int bands = h >= 64 ? kUnwrapBands : 1;
  std::array<int, kUnwrapBands + 1> first_row{};
  for (int b = 0; b <= bands; ++b) first_row[std::size_t(b)] = int(int64_t(h) * b / bands);
  unwrapped_.reset(w, h);
  region_of_.reset(w, h);
  auto unwrapBand = [&](int b) {
    const int y0 = first_row[std::size_t(b)], y1 = first_row[std::size_t(b) + 1];
    const ImageView<const float> wrapped = rowsOf(r.wrapped.cview(), y0, y1);
    const ImageView<const float> modulation = rowsOf(r.modulation.cview(), y0, y1);
    const ImageView<uint8_t> state = rowsOf(r.state.view(), y0, y1);
    // Ranked within the band: the band's edge is an image edge to it.
    const int best = rankPixelQuality(wrapped, modulation, state);
    band_unwrappers_[std::size_t(b)].unwrap(wrapped, modulation, state, best, options_.unwrap,
                                            rowsOf(unwrapped_.view(), y0, y1), &band_unwrap_stats_[std::size_t(b)],
                                            rowsOf(region_of_.view(), y0, y1));
  };
  forBands(bands, [&](int, int b0, int b1) {
    for (int b = b0; b < b1; ++b) unwrapBand(b);
  });
  if (bands == 2) joinUnwrapBands(first_row[1]);
}

void MetricDecoder::joinUnwrapBands(int edge_row) {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const int32_t top_regions = int32_t(band_unwrap_stats_[0].regions.size());
  const std::size_t regions = std::size_t(top_regions) + band_unwrap_stats_[1].regions.size();
  constexpr int32_t kMismatch = std::numeric_limits<int32_t>::max();
  constexpr double kAgree = 0.25;  // fringes: how far from a whole number a pair may be
  const uint8_t* state_top = r.state.row(edge_row - 1);
  const uint8_t* state_bottom = r.state.row(edge_row);
  const float* u_top = unwrapped_.row(edge_row - 1);
  const float* u_bottom = unwrapped_.row(edge_row);
  const int32_t* region_top = region_of_.row(edge_row - 1);
  const int32_t* region_bottom = region_of_.row(edge_row);
  edge_pairs_.clear();
  for (int x = 0; x < w; ++x) {
    if (state_top[x] != pixel_state::kUnwrapped || state_bottom[x] != pixel_state::kUnwrapped) continue;
    const double d = double(u_top[x] - u_bottom[x]) * detail::kInverseTwoPi;
    const double k = std::nearbyint(d);
    edge_pairs_.push_back({region_top[x], region_bottom[x] + top_regions,
                           std::fabs(d - k) <= kAgree ? int32_t(k) : kMismatch});
  }
  std::sort(edge_pairs_.begin(), edge_pairs_.end());
  // Each touching pair of regions: joined where kMinPairs or more pixel pairs, and 90 % of all
  // of them, agree on the same whole number of fringes.
  constexpr std::size_t kMinPairs = 8;
  joins_.clear();
  for (std::size_t i = 0; i < edge_pairs_.size();) {
    std::size_t j = i, best_count = 0;
    int32_t best_order = kMismatch;
    while (j < edge_pairs_.size() && edge_pairs_[j].top == edge_pairs_[i].top &&
           edge_pairs_[j].bottom == edge_pairs_[i].bottom) {
      std::size_t k = j;
      while (k < edge_pairs_.size() && edge_pairs_[k].top == edge_pairs_[j].top &&
             edge_pairs_[k].bottom == edge_pairs_[j].bottom && edge_pairs_[k].order == edge_pairs_[j].order)
        ++k;
      if (edge_pairs_[j].order != kMismatch && k - j > best_count) {
        best_count = k - j;
        best_order = edge_pairs_[j].order;
      }
      j = k;
    }
    if (best_count >= kMinPairs && double(best_count) >= 0.9 * double(j - i))
      joins_.push_back({edge_pairs_[i].top, edge_pairs_[i].bottom, best_order});
    i = j;
  }
  // Union-find with offsets: a region's pixels + 2 pi offset-to-root are in its root's numbering.
  join_parent_.resize(regions);
  join_offset_.assign(regions, 0);
  for (std::size_t k = 0; k < regions; ++k) join_parent_[k] = int32_t(k);
  auto find = [this](int32_t x) {
    int32_t root = x, offset = 0;
    while (join_parent_[std::size_t(root)] != root) {
      offset += join_offset_[std::size_t(root)];
      root = join_parent_[std::size_t(root)];
    }
    // Path compression: x straight to the root with its whole offset.
    join_parent_[std::size_t(x)] = root;
    join_offset_[std::size_t(x)] = offset;
    return std::pair<int32_t, int32_t>{root, offset};
  };
  for (const EdgePair& join : joins_) {  // in the regions' order: the same joins every time
    const auto [root_top, offset_top] = find(join.top);
    const auto [root_bottom, offset_bottom] = find(join.bottom);
    // bottom pixels + 2 pi order = top pixels; in the top root's numbering + offset_top.
    if (root_top == root_bottom) continue;  // joined already (an inconsistent pair is cut below)
    join_parent_[std::size_t(root_bottom)] = root_top;
    join_offset_[std::size_t(root_bottom)] = join.order + offset_top - offset_bottom;
  }
  bool any_offset = false;
  for (std::size_t k = 0; k < regions; ++k) any_offset = (find(int32_t(k)).second != 0) || any_offset;
  if (any_offset) {
    forBands(h, [&](int, int y0, int y1) {
      for (int y = y0; y < y1; ++y) {
        const int32_t base = y < edge_row ? 0 : top_regions;
        const uint8_t* state = r.state.row(y);
        const int32_t* region = region_of_.row(y);
        float* u = unwrapped_.row(y);
        for (int x = 0; x < w; ++x) {
          if (state[x] != pixel_state::kUnwrapped) continue;
          const int32_t offset = join_offset_[std::size_t(region[x] + base)];
          if (offset != 0) u[x] += float(2.0 * std::numbers::pi * offset);
        }
      }
    });
  }
  // Pixel pairs across the edge of two roots, or a fringe apart after the join, are removed:
  // they would connect two numberings.
  uint8_t* cut_top = r.state.row(edge_row - 1);
  uint8_t* cut_bottom = r.state.row(edge_row);
  for (int x = 0; x < w; ++x) {
    if (cut_top[x] != pixel_state::kUnwrapped || cut_bottom[x] != pixel_state::kUnwrapped) continue;
    const bool same_root = join_parent_[std::size_t(region_top[x])] == join_parent_[std::size_t(region_bottom[x] + top_regions)];
    if (same_root && std::fabs(double(u_top[x] - u_bottom[x])) * detail::kInverseTwoPi <= kAgree) continue;
    cut_top[x] = cut_bottom[x] = pixel_state::kRemoved;
    r.rejected_discontinuity += 2;
  }
}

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
  // pixel (in raster order), so this and the passes below visit only those.
  constexpr double kRatioScale = 16777216.0;
  const std::size_t bins = std::size_t(total_bins);
  band_bin_sum_.assign(std::size_t(bands) * bins, 0);
  band_bin_count_.assign(std::size_t(bands) * bins, 0);
  forBands(h, [&](int band, int y0, int y1) {
    int64_t* sums = band_bin_sum_.data() + std::size_t(band) * bins;
    uint32_t* counts = band_bin_count_.data() + std::size_t(band) * bins;
    const auto [first, last] = runsOfRows(y0, y1);
    for (auto it = first; it != last; ++it) {
      const Run& run = *it;
      const int32_t k = run_region_[std::size_t(it - runs_.cbegin())];
      const float* modulation = r.modulation.row(run.y);
      const uint8_t* texture = r.texture.row(run.y);
      const float* u = unwrapped_.row(run.y);
      const int32_t offset = region_first_bin_[std::size_t(k)] - region_bin_min_[std::size_t(k)];
      // A fringe spans many pixels of a run: sum in registers until the bin changes (adding to
      // memory pixel by pixel would chain every add through a store).
      int32_t open_bin = -1;
      int64_t open_sum = 0;
      uint32_t open_count = 0;
      for (int x = run.x_begin; x <= run.x_end; ++x) {
        const float b = modulation[x];
        const float a = float(texture[x]) - b;
        if (!(a > 1.0f)) continue;
        const int32_t bin = detail::floorToInt(u[x] * kMinusInverseTwoPi) + offset;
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
  bin_ratio_sum_.assign(bins, 0);
  bin_count_.assign(bins, 0);
  for (int band = 0; band < bands; ++band) {
    const int64_t* sums = band_bin_sum_.data() + std::size_t(band) * bins;
    const uint32_t* counts = band_bin_count_.data() + std::size_t(band) * bins;
    for (std::size_t i = 0; i < bins; ++i) {
      bin_ratio_sum_[i] += sums[i];
      bin_count_[i] += counts[i];
    }
  }

  // The marker: the fringe whose contrast is lowest against its two neighbours, if it stands
  // out clearly (kMarkerContrast expected, no second candidate).
  constexpr uint32_t kMinBinPixels = 20;
  constexpr double kAccept = 0.5 * (1.0 + kMarkerContrast);  // halfway between marker and fringe
  constexpr double kRival = 0.85;
  region_order_.assign(std::size_t(regions), std::numeric_limits<int64_t>::min());
  const int marker_fringe = spec.markerFringe();
  // A cut whose two sides (beyond the band removed around it) are still one region: the step
  // it marks did not separate the surfaces. A few such edges are noise on a smooth surface; a
  // line of them is a depth step the unwrapping went round, and the region's fringe order
  // cannot hold on both sides of it.
  constexpr uint32_t kLeakyCutLimit = 16;
  leaky_cuts_.assign(std::size_t(regions), 0);
  for (const auto& [i, stride] : cut_edges_) {
    const int32_t before = labels_.data()[i - 2 * stride], after = labels_.data()[i + 3 * stride];
    if (before >= 0 && before == after) ++leaky_cuts_[std::size_t(before)];
  }
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  region_refused_.assign(std::size_t(regions), 0);
  for (int k = 0; k < regions; ++k) {
    if (leaky_cuts_[std::size_t(k)] >= kLeakyCutLimit) {
      ++r.marker_regions_refused;
      region_refused_[std::size_t(k)] = 1;
      continue;
    }
    const int32_t first = region_first_bin_[std::size_t(k)], last = region_first_bin_[std::size_t(k) + 1] - 1;
    double best_score = 1e9, second_score = 1e9;
    int32_t best_bin = -1;
    for (int32_t b = first + 1; b < last; ++b) {
      if (bin_count_[std::size_t(b)] < kMinBinPixels || bin_count_[std::size_t(b) - 1] < kMinBinPixels ||
          bin_count_[std::size_t(b) + 1] < kMinBinPixels) {
        continue;
      }
      auto mean = [&](int32_t i) {
        return double(bin_ratio_sum_[std::size_t(i)]) / kRatioScale / double(bin_count_[std::size_t(i)]);
      };
      const double score = mean(b) / (0.5 * (mean(b - 1) + mean(b + 1)));
      if (score < best_score) {
        second_score = best_score;
        best_score = score;
        best_bin = b;
      } else if (score < second_score) {
        second_score = score;
      }
    }
    if (best_bin >= 0 && best_score <= kAccept && second_score >= kRival) {
      const int64_t relative_fringe = int64_t(best_bin - first) + region_bin_min_[std::size_t(k)];
      region_order_[std::size_t(k)] = int64_t(marker_fringe) - relative_fringe;
      ++r.marker_regions_resolved;
    }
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
