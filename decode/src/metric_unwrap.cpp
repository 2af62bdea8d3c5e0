// MetricDecoder, marker and tracked methods: the spatial unwrapping in row bands and their
// join, and the depth-step cuts (see metric_decoder.h).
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
  for (int band = 0; band < bandCount(); ++band)
    cut_edges_.insert(cut_edges_.end(), band_barrier_edges_[std::size_t(band)].begin(),
                      band_barrier_edges_[std::size_t(band)].end());
}

// Before the unwrapping, the pixels of every neighbour pair whose fringes' mean brightness
// jumps as on no smooth surface (separateDepthSteps' brightness criterion, which needs no
// phase; not the amplitude's, which the marker stripes' edges halve), and their 8 neighbours,
// are removed. A run of the flood fill carries its fringe order along a row across any pixel of
// its band of quality, and a depth step whose phase jump happens to look smooth (a sphere's limb
// against the wall behind it) was crossed: the wall beside the sphere was then unwrapped from
// the sphere, row by row, each row a different number of fringes off, and the cuts afterwards
// removed all of it (a sphere 170 mm left of the middle at 640x480: 20 % of the lit pixels).
// The cuts would remove these pixels anyway; here they come first, and their pairs join the
// cut edges that tell a region a step runs through (kLeakyCutLimit).
void MetricDecoder::blockBrightnessSteps() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const std::size_t columns = std::size_t(w);
  step_barrier_.reset(w, h);
  barrier_rows_.assign(std::size_t(h), 0);
  barrier_scratch_.resize(2 * columns * std::size_t(kMaxBands));
  // The fringes' mean brightness only: the marker stripes halve the amplitude at their edges,
  // and a pass before the unwrapping must not cut the regions along them.
  auto jumps = [&](int y, int x, int ny, int nx) {
    return r.state.row(y)[x] == 0 && r.state.row(ny)[nx] == 0 &&
           detail::brightnessJump(float(r.texture.row(y)[x]) - r.modulation.row(y)[x],
                                  float(r.texture.row(ny)[nx]) - r.modulation.row(ny)[nx]);
  };
  // Each pair once: a band keeps, per column, whether the pair above a row jumps and whether
  // the pair below it does (the row after reuses the latter).
  forBands(h, [&](int band, int y0, int y1) {
    std::vector<std::pair<int32_t, int32_t>>& edges = band_barrier_edges_[std::size_t(band)];
    edges.clear();
    if (y0 >= y1) return;
    uint8_t* above = barrier_scratch_.data() + 2 * columns * std::size_t(band);
    uint8_t* below = above + columns;
    auto pairsBelow = [&](int y, uint8_t* out) {  // pairs (y, y + 1)
      for (int x = 0; x < w; ++x) out[x] = uint8_t(y >= 0 && y + 1 < h && jumps(y, x, y + 1, x));
    };
    pairsBelow(y0 - 1, above);
    for (int y = y0; y < y1; ++y) {
      pairsBelow(y, below);
      uint8_t* barrier = step_barrier_.row(y);
      bool left = false;  // the pair (x - 1, x)
      uint8_t any = 0;
      for (int x = 0; x < w; ++x) {
        const bool right = x + 1 < w && jumps(y, x, y, x + 1);
        barrier[x] = uint8_t(right || left || above[x] != 0 || below[x] != 0);
        any |= barrier[x];
        left = right;
        // The pairs, for the leaky-cut count as separateDepthSteps' cuts are.
        const int i = y * w + x;
        if (right && x >= 2 && x + 3 < w) edges.push_back({i, 1});
        if (below[x] != 0 && y >= 2 && y + 3 < h) edges.push_back({i, w});
      }
      barrier_rows_[std::size_t(y)] = any;
      std::swap(above, below);
    }
  });
  // The pixels and their 8 neighbours, as the cuts remove them: that closes the small gaps a
  // step leaves where its brightness happens to change less. Per row, the three rows' barrier
  // per column first, then across the three columns.
  std::array<uint64_t, kMaxBands> removed{};
  forBands(h, [&](int band, int y0, int y1) {
    uint8_t* near_column = barrier_scratch_.data() + 2 * columns * std::size_t(band);
    for (int y = y0; y < y1; ++y) {
      const int first = std::max(0, y - 1), last = std::min(h - 1, y + 1);
      bool rows_near = false;  // most rows have no barrier within one row
      for (int yy = first; yy <= last; ++yy) rows_near = rows_near || barrier_rows_[std::size_t(yy)] != 0;
      if (!rows_near) continue;
      std::fill_n(near_column, columns, uint8_t(0));
      for (int yy = first; yy <= last; ++yy) {
        const uint8_t* barrier = step_barrier_.row(yy);
        for (int x = 0; x < w; ++x) near_column[x] |= barrier[x];
      }
      uint8_t* state = r.state.row(y);
      for (int x = 0; x < w; ++x) {
        const bool near = near_column[x] != 0 || (x > 0 && near_column[x - 1] != 0) ||
                          (x + 1 < w && near_column[x + 1] != 0);
        if (state[x] != 0 || !near) continue;
        state[x] = pixel_state::kRemoved;
        ++removed[std::size_t(band)];
      }
    }
  });
  for (const uint64_t n : removed) r.rejected_discontinuity += n;
}

void MetricDecoder::unwrapInBands() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  blockBrightnessSteps();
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

}  // namespace fringe::decode
