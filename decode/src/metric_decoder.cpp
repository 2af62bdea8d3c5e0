// MetricDecoder: absolute fringe orders by method, then triangulation; see metric_decoder.h.
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "atan2_approx.h"
#include "fringe/core/clock.h"
#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"

namespace fringe::decode {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr float kMinusInverseTwoPi = float(-1.0 / (2.0 * std::numbers::pi));  // phase -> fringes
// Tracked method: the most a pixel's coordinate may move between frames, in fringes (0.3 of a
// 20 px period: 6 px a frame, 360 px/s at 60 fps).
constexpr double kMaxTrackedShift = 0.3;

// Position within the fringe, [0, P): the decoded phase is -2 pi u / P (mod 2 pi).
inline double fractionalCoordinate(float phase, double period) {
  double f = -double(phase) / kTwoPi;
  f -= std::floor(f);
  return f * period;
}

}  // namespace

std::vector<std::string> MetricDecodeOptions::check() const {
  std::vector<std::string> problems = patterns.check();
  for (auto& p : unwrap.check()) problems.push_back("unwrapping: " + p);
  if (!std::isfinite(noise_threshold) || noise_threshold < 0.0f || noise_threshold > 255.0f) {
    problems.push_back("noise threshold must be 0..255 grey levels");
  }
  if (!(std::isfinite(z_min) && z_min >= 1e-3 && z_min <= 1e7))
    problems.push_back("z-min must be a depth of 0.001..1e7 mm");
  if (!(std::isfinite(z_max) && z_max <= 1e7))
    problems.push_back("z-max must be a depth of at most 1e7 mm");
  else if (!(z_max > z_min))
    problems.push_back("z-max must be greater than z-min");
  if (coordinates_only && patterns.method == AbsoluteMethod::kGeometric)
    problems.push_back("the geometric method has no projector coordinate without depth: use gray or multi");
  return problems;
}

double geometricPeriodFor(const RigCalibration& rig, FringeOrientation coded_axis, double z_min,
                          double z_max) {
  Triangulator t;
  if (!t.prepare(rig, coded_axis).isOk()) return std::numeric_limits<double>::infinity();
  double widest = 0.0;
  for (int y = 0; y < rig.camera.height; y += 8) {
    for (int x = 0; x < rig.camera.width; x += 8) {
      widest = std::max(widest, std::fabs(t.coordinateAtDepth(x, y, z_max) - t.coordinateAtDepth(x, y, z_min)));
    }
  }
  return widest;
}

Status MetricDecoder::prepare(const RigCalibration& rig, const MetricDecodeOptions& options) {
  options_ = options;
  options_.patterns.projector_width = rig.projector.width;
  options_.patterns.projector_height = rig.projector.height;
  if (auto problems = options_.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  rig_ = rig;
  prepared_ = false;
  if (!options_.coordinates_only) FRINGE_RETURN_IF_ERROR(triangulator_.prepare(rig, options_.patterns.orientation));
  {
    auto table = PhaseCorrection::build(options_.correct_response ? rig.response : ResponseModel{},
                                        options_.correct_response ? options_.patterns.precompensation : ResponseModel{});
    if (!table) return table.status();
    phase_correction_ = std::move(table.value());
  }
  levels_ = options_.patterns.levels();
  geometric_max_depth_ = std::numeric_limits<double>::infinity();
  if (options_.patterns.method == AbsoluteMethod::kTracked && !options_.coordinates_only) {
    // The tracked method's depth from its absolute coordinate: the geometric table for a period
    // that spans the whole window (one table interval holds every depth of it), so depth costs
    // a cubic per pixel instead of the exact triangulation.
    const double span = geometricPeriodFor(rig, options_.patterns.orientation, options_.z_min, options_.z_max);
    auto table = buildGeometricDepthTable(triangulator_, std::max(3.0, std::ceil(1.05 * span) + 2.0),
                                          options_.patterns.extent(), options_.z_min, options_.z_max);
    if (!table) return table.status();
    geometric_table_ = std::move(table.value());
  }
  if (options_.patterns.method == AbsoluteMethod::kGeometric) {
    auto table = buildGeometricDepthTable(triangulator_, levels_.back(), options_.patterns.extent(), options_.z_min,
                                          options_.z_max);
    if (!table) return table.status();
    geometric_table_ = std::move(table.value());
    geometric_max_depth_ = geometric_table_.max_depth;
  }
  if (hasMarker(options_.patterns.method)) {
    // The per-region and per-run work lists, sized for far more regions and runs than a frame
    // has, so the video loop does not grow them (the unwrapper keeps its own).
    constexpr std::size_t kRegions = 8192;
    runs_.reserve(std::size_t(rig.camera.height) * 32);
    run_label_.reserve(runs_.capacity());
    for (auto* v : {&region_first_bin_, &region_bin_min_, &region_bin_max_}) v->reserve(kRegions);
    for (auto* v : {&vote_weight_, &vote_total_, &vote_support_, &region_pixels_, &leaky_cuts_}) v->reserve(kRegions);
    region_order_.reserve(2 * kRegions);
    vote_candidate_.reserve(kRegions);
    region_refused_.reserve(kRegions);
    region_split_.reserve(kRegions);
  }
  prepared_ = true;
  return Status::ok();
}

GeometricDepthOutputs MetricDecoder::depthOutputs() {
  MetricResult& r = result_;
  return {r.coordinate.view(), r.depth.view(),      r.x.view(), r.y.view(),
          r.confidence.view(), r.state.view(), r.cloud_storage.data()};
}

Status MetricDecoder::finishTracking(Status status) {
  if (options_.patterns.method == AbsoluteMethod::kTracked && order_track_ != nullptr && !published_)
    order_track_->publish({});
  published_ = false;
  return status;
}

Status MetricDecoder::decode(const std::vector<ImageView<const uint8_t>>& frames) {
  return finishTracking(decodeImpl(frames, 255.0f, 255.0f));
}

Status MetricDecoder::decode(const std::vector<ImageView<const uint8_t>>& frames, ImageView<const uint8_t> newest,
                             ImageView<const uint8_t> cycle_before) {
  return finishTracking(decodeImpl(frames, 255.0f, 255.0f, newest, cycle_before));
}

Status MetricDecoder::decode(const std::vector<ImageView<const uint16_t>>& frames, int bit_depth,
                             ImageView<const uint16_t> newest, ImageView<const uint16_t> cycle_before) {
  if (bit_depth < 9 || bit_depth > 16)
    return finishTracking(invalidArgument("16-bit frames must hold 9..16 significant bits"));
  const float top_code = float(((1u << bit_depth) - 1u) << (16 - bit_depth));
  return finishTracking(decodeImpl(frames, 65535.0f, top_code, newest, cycle_before));
}

void MetricDecoder::swapOutputs(Image<float>& depth, Image<float>& confidence, Image<uint8_t>& texture,
                                std::vector<CloudPoint>& cloud) {
  std::swap(result_.depth, depth);
  std::swap(result_.confidence, confidence);
  std::swap(result_.texture, texture);
  std::swap(result_.cloud_storage, cloud);
}

Status MetricDecoder::decode(const std::vector<ImageView<const uint16_t>>& frames, int bit_depth) {
  if (bit_depth < 9 || bit_depth > 16)
    return finishTracking(invalidArgument("16-bit frames must hold 9..16 significant bits"));
  // MSB-aligned frames (PNG, the rig): the full 16-bit scale, saturating at the top code.
  const float top_code = float(((1u << bit_depth) - 1u) << (16 - bit_depth));
  return finishTracking(decodeImpl(frames, 65535.0f, top_code));
}

template <typename T>
void MetricDecoder::grayOrders(const std::vector<ImageView<const T>>& frames) {
  const PatternSetSpec& spec = options_.patterns;
  const int bits = spec.grayBits();
  const int w = result_.width, h = result_.height;
  gray_index_.reset(w, h);
  for (int y = 0; y < h; ++y) {
    int32_t* out = gray_index_.row(y);
    const T* p1 = frames[0].row(y);
    const T* p2 = frames[1].row(y);
    const T* p3 = frames[2].row(y);
    for (int x = 0; x < w; ++x) {
      const float threshold = (float(p1[x]) + float(p2[x]) + float(p3[x])) / 3.0f;
      int gray = 0;
      for (int b = 0; b < bits; ++b) {
        const std::size_t index = std::size_t(3 + (spec.gray_inverse ? 2 * b : b));
        const float v = float(frames[index].row(y)[x]);
        const float reference = spec.gray_inverse ? float(frames[index + 1].row(y)[x]) : threshold;
        gray = (gray << 1) | (v > reference ? 1 : 0);
      }
      // Gray -> binary.
      int binary = gray;
      for (int shift = 1; shift < 32; shift <<= 1) binary ^= binary >> shift;
      out[x] = binary;
    }
  }
}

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
void MetricDecoder::separateDepthSteps() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  constexpr float kSlopeChange = 1.0f;  // radians per pixel beyond the neighbouring steps'
  constexpr float kLargestStep = 0.5f * float(M_PI);  // a step with no neighbours to compare
  constexpr float kBrightnessJump = 1.6f;  // ratio of neighbours' mean brightness
  constexpr float kAmplitudeJump = float(1.25 / kMarkerContrast);  // ... and fringe amplitude
  step_edge_.reset(w, h);
  step_edge_.fill(0);
  cut_edges_.clear();
  const float* u = unwrapped_.data();
  const float* b = r.modulation.data();
  const uint8_t* texture = r.texture.data();
  const uint8_t* state = r.state.data();
  auto unwrapped = [&](int i) { return state[i] == pixel_state::kUnwrapped; };
  // The step from pixel i to i + stride (stride 1: along x, w: along y), inside the image.
  auto suspect = [&](int i, int stride, bool has_before, bool has_after) {
    const int n = i + stride;
    if (!unwrapped(i) || !unwrapped(n)) return false;
    // The fringes' mean brightness A = texture - B (the marker stripe lowers B, never A).
    const float ai = float(texture[i]) - b[i], an = float(texture[n]) - b[n];
    if (std::max(ai, an) > kBrightnessJump * std::max(std::min(ai, an), 1.0f)) return true;
    // The fringe amplitude B jumps at the marker stripe's edges by 1 / kMarkerContrast; more
    // than that is the surface.
    if (std::max(b[i], b[n]) > kAmplitudeJump * std::max(std::min(b[i], b[n]), 0.5f)) return true;
    const float step = u[n] - u[i];
    const bool before = has_before && unwrapped(i - stride);
    const bool after = has_after && unwrapped(n + stride);
    if (!before && !after) return std::fabs(step) > kLargestStep;
    float expected = 0.0f;
    if (before && after)
      expected = 0.5f * ((u[i] - u[i - stride]) + (u[n + stride] - u[n]));
    else
      expected = before ? u[i] - u[i - stride] : u[n + stride] - u[n];
    return std::fabs(step - expected) > kSlopeChange;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (x + 1 < w && suspect(i, 1, x > 0, x + 2 < w)) {
        step_edge_.data()[i] = step_edge_.data()[i + 1] = 1;
        if (x >= 2 && x + 3 < w) cut_edges_.push_back({i, 1});
      }
      if (y + 1 < h && suspect(i, w, y > 0, y + 2 < h)) {
        step_edge_.data()[i] = step_edge_.data()[i + w] = 1;
        if (y >= 2 && y + 3 < h) cut_edges_.push_back({i, w});
      }
    }
  }
  // Every unwrapped pixel within one pixel (8-neighbourhood) of a suspected step is removed:
  // marked from the step pixels, which are few.
  for (int y = 0; y < h; ++y) {
    const uint8_t* edge_row = step_edge_.row(y);
    for (int x = 0; x < w; ++x) {
      if (edge_row[x] != 1) continue;
      for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1); ++yy) {
        uint8_t* state_row = r.state.row(yy);
        for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
          if (state_row[xx] == pixel_state::kUnwrapped) {
            state_row[xx] = pixel_state::kRemoved;
            ++r.rejected_discontinuity;
          }
        }
      }
    }
  }
}

void MetricDecoder::markerCoordinates() {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const PatternSetSpec& spec = options_.patterns;
  const double period = levels_.back();
  const double extent = spec.extent();
  const int best = rankPixelQuality(r.wrapped.cview(), r.modulation.cview(), r.state.view());
  unwrapped_.reset(w, h);
  unwrapper_.unwrap(r.wrapped.cview(), r.modulation.cview(), r.state.view(), best, options_.unwrap, unwrapped_.view(),
                    &unwrap_stats_);

  separateDepthSteps();

  // Regions: 4-connected components of unwrapped pixels (each was unwrapped from its own seed,
  // so each has its own unknown fringe order).
  // Run-based: the row runs of unwrapped pixels, joined (union-find) with the runs they touch
  // in the row above, then numbered in raster order of their first pixel.
  labels_.reset(w, h);
  labels_.fill(-1);
  runs_.clear();
  auto find = [this](int32_t run) {
    while (runs_[std::size_t(run)].parent != run) {
      int32_t& parent = runs_[std::size_t(run)].parent;
      parent = runs_[std::size_t(parent)].parent;  // path halving
      run = parent;
    }
    return run;
  };
  std::size_t above_begin = 0, above_end = 0;  // the previous row's runs
  for (int y = 0; y < h; ++y) {
    const uint8_t* state = r.state.row(y);
    const std::size_t row_begin = runs_.size();
    std::size_t above = above_begin;
    for (int x = 0; x < w;) {
      if (state[x] != pixel_state::kUnwrapped) {
        ++x;
        continue;
      }
      const int x0 = x;
      while (x < w && state[x] == pixel_state::kUnwrapped) ++x;
      const int32_t run = int32_t(runs_.size());
      runs_.push_back({y, x0, x - 1, run});
      // Runs above that overlap [x0, x - 1] (4-connectivity).
      while (above < above_end && runs_[above].x_end < x0) ++above;
      for (std::size_t a = above; a < above_end && runs_[a].x_begin <= x - 1; ++a) {
        const int32_t ra = find(int32_t(a)), rb = find(run);
        if (ra != rb) runs_[std::size_t(std::max(ra, rb))].parent = std::min(ra, rb);
      }
    }
    above_begin = row_begin;
    above_end = runs_.size();
  }
  int regions = 0;
  region_bin_min_.clear();
  region_bin_max_.clear();
  run_label_.assign(runs_.size(), -1);
  for (std::size_t k = 0; k < runs_.size(); ++k) {
    const int32_t root = find(int32_t(k));
    int32_t& label = run_label_[std::size_t(root)];
    if (label < 0) {
      label = regions++;
      region_bin_min_.push_back(std::numeric_limits<int32_t>::max());
      region_bin_max_.push_back(std::numeric_limits<int32_t>::min());
    }
    const Run& run = runs_[k];
    int32_t* labels = labels_.row(run.y);
    const float* u = unwrapped_.row(run.y);
    int32_t lo = region_bin_min_[std::size_t(label)], hi = region_bin_max_[std::size_t(label)];
    for (int x = run.x_begin; x <= run.x_end; ++x) {
      labels[x] = label;
      // Fringe (period bin) of the pixel in the region's own numbering: u_rel / P.
      const int32_t bin = int32_t(std::floor(u[x] * kMinusInverseTwoPi));
      lo = std::min(lo, bin);
      hi = std::max(hi, bin);
    }
    region_bin_min_[std::size_t(label)] = lo;
    region_bin_max_[std::size_t(label)] = hi;
  }
  region_first_bin_.resize(std::size_t(regions) + 1);
  int32_t total_bins = 0;
  for (int k = 0; k < regions; ++k) {
    region_first_bin_[std::size_t(k)] = total_bins;
    total_bins += region_bin_max_[std::size_t(k)] - region_bin_min_[std::size_t(k)] + 1;
  }
  region_first_bin_[std::size_t(regions)] = total_bins;
  bin_ratio_sum_.assign(std::size_t(total_bins), 0.0);
  bin_count_.assign(std::size_t(total_bins), 0);

  // Contrast profile: mean B/A per fringe of each region.
  for (int i = 0; i < w * h; ++i) {
    const int32_t k = labels_.data()[i];
    if (k < 0) continue;
    const float b = r.modulation.data()[i];
    const float a = float(r.texture.data()[i]) - b;
    if (!(a > 1.0f)) continue;
    const int32_t bin = int32_t(std::floor(unwrapped_.data()[i] * kMinusInverseTwoPi)) - region_bin_min_[std::size_t(k)] +
                        region_first_bin_[std::size_t(k)];
    bin_ratio_sum_[std::size_t(bin)] += double(b / a);
    ++bin_count_[std::size_t(bin)];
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
      auto mean = [&](int32_t i) { return bin_ratio_sum_[std::size_t(i)] / double(bin_count_[std::size_t(i)]); };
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

  for (int i = 0; i < w * h; ++i) {
    uint8_t& state = r.state.data()[i];
    r.coordinate.data()[i] = kNaN;
    if (state != pixel_state::kUnwrapped) {
      if (state <= pixel_state::kMaxBadness) state = pixel_state::kRemoved;
      continue;
    }
    const int64_t order = region_order_[std::size_t(labels_.data()[i])];
    if (order == kNone) {
      state = pixel_state::kRemoved;
      ++r.rejected_no_marker;
      continue;
    }
    const double u = (-double(unwrapped_.data()[i]) / kTwoPi + double(order)) * period;
    if (!(u >= -0.5 && u <= extent - 0.5)) {
      state = pixel_state::kRemoved;
      ++r.rejected_range;
      continue;
    }
    if (!track_previous_.empty()) {
      // Its own prior: a pixel its region's order puts a fringe from where it was a frame ago
      // sits on a part of the region that moved with another surface.
      const float before = track_previous_.contiguous()
                               ? track_previous_.data()[i]
                               : track_previous_.data()[std::ptrdiff_t(i % w) + std::ptrdiff_t(i / w) * track_previous_.stride()];
      if (std::isfinite(before) && std::fabs(u - double(before)) > kMaxTrackedShift * period) {
        state = pixel_state::kRemoved;
        ++r.rejected_track;
        continue;
      }
    }
    state = 0;
    r.coordinate.data()[i] = float(u);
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
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  // A vote is the order that puts the pixel nearest its previous coordinate; a pixel that moved
  // by more than kMaxShift of a fringe since (or whose region's unwrapping disagrees with it by
  // that much) is no evidence either way.
  constexpr double kMaxShift = kMaxTrackedShift;
  constexpr uint32_t kMinVotes = 16;
  constexpr double kMajority = 0.95;
  const int n = r.width * r.height;
  // Pass 1: each region's candidate (Boyer-Moore majority vote); pass 2: its support.
  vote_candidate_.assign(std::size_t(regions), 0);
  vote_weight_.assign(std::size_t(regions), 0);
  vote_total_.assign(std::size_t(regions), 0);
  vote_support_.assign(std::size_t(regions), 0);
  region_pixels_.assign(std::size_t(regions), 0);
  const bool contiguous = previous.contiguous();
  auto voteOf = [&](int i, int64_t& order) {
    const float before = contiguous ? previous.data()[i]
                                    : previous.data()[std::ptrdiff_t(i % r.width) + std::ptrdiff_t(i / r.width) * previous.stride()];
    if (!std::isfinite(before)) return false;
    const double d = double(before) / period + double(unwrapped_.data()[i]) / kTwoPi;
    const double nearest = std::nearbyint(d);
    if (std::fabs(d - nearest) > kMaxShift) return false;
    order = int64_t(nearest);
    return true;
  };
  constexpr int32_t kNoVote = std::numeric_limits<int32_t>::min();
  pixel_vote_.reset(r.width, r.height);
  for (int i = 0; i < n; ++i) {
    const int32_t k = labels_.data()[i];
    int64_t order = 0;
    pixel_vote_.data()[i] = kNoVote;
    if (k < 0 || r.state.data()[i] != pixel_state::kUnwrapped) continue;
    ++region_pixels_[std::size_t(k)];
    if (!voteOf(i, order)) continue;
    pixel_vote_.data()[i] = int32_t(order);
    const std::size_t region = std::size_t(k);
    ++vote_total_[region];
    if (vote_weight_[region] == 0) {
      vote_candidate_[region] = order;
      vote_weight_[region] = 1;
    } else if (vote_candidate_[region] == order) {
      ++vote_weight_[region];
    } else {
      --vote_weight_[region];
    }
  }
  for (int i = 0; i < n; ++i) {
    const int32_t k = labels_.data()[i];
    const int32_t vote = pixel_vote_.data()[i];
    if (k >= 0 && vote != kNoVote && vote == vote_candidate_[std::size_t(k)]) ++vote_support_[std::size_t(k)];
  }
  region_split_.assign(std::size_t(regions), 0);
  bool any_split = false;
  for (int k = 0; k < regions; ++k) {
    const std::size_t region = std::size_t(k);
    if (vote_total_[region] < kMinVotes) continue;
    // A region a depth step runs through (refused by the cuts) joins two surfaces in one
    // numbering; where both had coordinates a frame ago their votes differ by the step's whole
    // fringes, and the region is split by them below.
    const bool joined = region_refused_[region] != 0;
    int64_t& order = region_order_[region];
    const bool agreed = !joined && double(vote_support_[region]) >= kMajority * double(vote_total_[region]);
    if (agreed && order != kNone && order != vote_candidate_[region]) {
      // The votes agree among themselves but not with the marker: neither can be trusted.
      --r.marker_regions_resolved;
      order = kNone;
      ++r.tracking_refused;
      continue;
    }
    if (agreed) {
      ++r.tracked_regions;
      order = vote_candidate_[region];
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

// The tracked method's motion: the frames of a window are a frame apart, and a surface that
// moves shifts its phase between them. With the phase rate omega (radians per frame, from
// this window's phase against the previous window's, averaged over the pixel's 8x8 tile so its
// noise does not enter the phase) each frame's pattern shift is known exactly: delta_k +
// omega tau_k, tau_k = 0, -1, -2 frames for the newest and the two before. The three-step
// system is solved with those shifts, which gives the phase at the newest frame's instant:
// the instant the depth frame represents. A pixel whose own rate departs from its
// neighbourhood's (an occluding edge sweeping over it), or that moves faster than
// kMaxPhaseRate (limbs: the linear motion model no longer holds), gets no depth.
template <typename T>
void MetricDecoder::compensateMotion(const std::vector<ImageView<const T>>& frames, int newest_slot) {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  constexpr float kMaxPhaseRate = 1.5f;    // rad per frame: 4.8 px at a 20 px period
  // A pixel's rate may depart from its tile's by kRateDeparture (rad per frame, beyond its
  // noise); a tile's rates may spread by kRateSpread. Looser keeps more of a fast-turning head
  // (demo head: 0.3 -> 92 % of lit pixels at 0.42 mm) at the cost of accuracy and outliers.
  constexpr float kRateDeparture = 0.25f;
  constexpr float kRateSpread = 0.2f;
  constexpr float kStaticRate = 0.01f;  // rad per frame
  constexpr float kTwoPiF = float(2.0 * std::numbers::pi), kPiF = float(std::numbers::pi);
  constexpr float kInverseTwoPiF = float(0.5 / std::numbers::pi);
  // Per 8x8 tile: the mean rate and its spread over the usable pixels.
  constexpr int kTile = 8;
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  tile_sum_.assign(std::size_t(tiles_x) * std::size_t(tiles_y), 0.0f);
  tile_square_.assign(tile_sum_.size(), 0.0f);
  tile_count_.assign(tile_sum_.size(), 0.0f);
  for (int y = 0; y < h; ++y) {
    const float* phase = r.wrapped.row(y);
    const float* before = previous_phase_.row(y);
    const uint8_t* state = r.state.row(y);
    const uint8_t* state_before = scratch_state_.row(y);
    float* sum = tile_sum_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
    float* square = tile_square_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
    float* count = tile_count_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
    for (int x = 0; x < w; ++x) {
      float d = phase[x] - before[x];
      if (state[x] != 0 || state_before[x] != 0) continue;
      d -= kTwoPiF * std::nearbyint(d * kInverseTwoPiF);
      if (!(std::fabs(d) <= kMaxPhaseRate)) continue;
      sum[x / kTile] += d;
      square[x / kTile] += d * d;
      count[x / kTile] += 1.0f;
    }
  }
  for (std::size_t t = 0; t < tile_sum_.size(); ++t) {
    const float n = tile_count_[t];
    const float mean = n >= 8.0f ? tile_sum_[t] / n : kNaN;  // too few pixels: no rate
    tile_sum_[t] = mean;
    tile_square_[t] = n >= 8.0f ? std::sqrt(std::max(0.0f, tile_square_[t] / n - mean * mean)) : kNaN;
  }
  row_rate_.assign(std::size_t(tiles_x) + 1, 0.0f);
  column_tile_.resize(std::size_t(w));
  column_weight_.resize(std::size_t(w));
  for (int x = 0; x < w; ++x) {
    const float fx = std::clamp((float(x) - 0.5f * (kTile - 1)) / kTile, 0.0f, float(tiles_x - 1));
    const int tx = std::min(int(fx), std::max(0, tiles_x - 2));
    column_tile_[std::size_t(x)] = tx;
    column_weight_[std::size_t(x)] = tiles_x > 1 ? fx - float(tx) : 0.0f;
  }
  compensated_state_.reset(w, h);
  compensated_state_.fill(pixel_state::kRemoved);
  const bool correct = !phase_correction_.isIdentity();
  int tau[3];
  for (int k = 0; k < 3; ++k) tau[k] = -((newest_slot - k + 3) % 3);
  const float cos_delta[3] = {-0.5f, 1.0f, -0.5f};
  const float sin_delta[3] = {-0.8660254f, 0.0f, 0.8660254f};
  for (int y = 0; y < h; ++y) {
    const float* phase_before = previous_phase_.row(y);
    const uint8_t* state_before = scratch_state_.row(y);
    const float* tile_rate = tile_sum_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
    const float* tile_spread = tile_square_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
    {  // this row between the tile rows above and below its centre (NaN where either has none)
      const float fy = std::clamp((float(y) - 0.5f * (kTile - 1)) / kTile, 0.0f, float(tiles_y - 1));
      const int ty = std::min(int(fy), std::max(0, tiles_y - 2));
      const int ty1 = std::min(ty + 1, tiles_y - 1);
      const float ay = fy - float(ty);
      const float* above = tile_sum_.data() + std::size_t(ty) * std::size_t(tiles_x);
      const float* below = tile_sum_.data() + std::size_t(ty1) * std::size_t(tiles_x);
      for (int t = 0; t < tiles_x; ++t) row_rate_[std::size_t(t)] = above[t] + ay * (below[t] - above[t]);
      row_rate_[std::size_t(tiles_x)] = row_rate_[std::size_t(tiles_x - 1)];
    }
    const float* modulation = r.modulation.row(y);
    const T* i0 = frames[0].row(y);
    const T* i1 = frames[1].row(y);
    const T* i2 = frames[2].row(y);
    float* phase = r.wrapped.row(y);
    uint8_t* state = r.state.row(y);
    uint8_t* solved = compensated_state_.row(y);
    float* factor = motion_factor_.row(y);
    for (int x = 0; x < w; ++x) {
      factor[x] = 0.0f;
      if (state[x] != 0) continue;
      // The rate between the tile centres (bilinear), where the neighbouring tiles have one: a
      // rate that changes across the surface (a turning head) is followed, not stepped.
      float omega = tile_rate[x / kTile];
      if (std::isfinite(omega)) {
        const int tx = column_tile_[std::size_t(x)];
        const float left = row_rate_[std::size_t(tx)], right = row_rate_[std::size_t(tx) + 1];
        if (std::isfinite(left) && std::isfinite(right)) {
          const float ax = column_weight_[std::size_t(x)];
          omega = left + ax * (right - left);
        }
      }
      if (state_before[x] != 0 || !std::isfinite(omega)) {  // nothing to compare with
        factor[x] = 1.0f;
        continue;
      }
      float d = phase[x] - phase_before[x];
      d -= kTwoPiF * std::nearbyint(d * kInverseTwoPiF);
      // 3.5 / B: three standard deviations of a phase difference's noise (one grey level).
      const float noise = 3.5f / std::max(modulation[x], 1.0f);
      const float departure = std::fabs(d - omega);
      const float spread = tile_spread[x / kTile];
      if (std::fabs(d) > kMaxPhaseRate || departure > kRateDeparture + noise ||
          spread > kRateSpread + 0.3f * noise) {
        state[x] = pixel_state::kRemoved;
        ++r.rejected_motion;
        continue;
      }
      factor[x] = 1.0f - 0.5f * std::min(1.0f, departure / (kRateDeparture + noise)) -
                  0.5f * std::fabs(omega) / kMaxPhaseRate;
      // A rate under the static phase noise moves the phase by less than that: nothing to solve.
      if (std::fabs(omega) < kStaticRate) continue;
      // cos and sin of omega tau for tau = -1, -2 (|omega| <= 1.5: Taylor to the 9th/8th order).
      const float o2 = omega * omega;
      const float c1 = 1.0f - o2 * (0.5f - o2 * (1.0f / 24 - o2 * (1.0f / 720 - o2 * (1.0f / 40320))));
      const float s1 = omega * (1.0f - o2 * (1.0f / 6 - o2 * (1.0f / 120 - o2 * (1.0f / 5040 - o2 * (1.0f / 362880)))));
      const float cos_tau[3] = {1.0f, c1, 2.0f * c1 * c1 - 1.0f};
      const float sin_tau[3] = {0.0f, -s1, -2.0f * s1 * c1};  // sin(-omega), sin(-2 omega)
      float ct[3], st[3];
      for (int k = 0; k < 3; ++k) {
        const int age = -tau[k];
        ct[k] = cos_delta[k] * cos_tau[age] - sin_delta[k] * sin_tau[age];
        st[k] = sin_delta[k] * cos_tau[age] + cos_delta[k] * sin_tau[age];
      }
      const float d0 = float(i0[x]) - float(i1[x]), d2 = float(i2[x]) - float(i1[x]);
      const float a0 = ct[0] - ct[1], b0 = st[0] - st[1], a2 = ct[2] - ct[1], b2 = st[2] - st[1];
      const float det = b0 * a2 - a0 * b2;
      if (std::fabs(det) < 1e-3f) continue;  // |omega| far beyond the limit: cannot happen
      // atan2 needs only the sign of the determinant, not the division.
      const float sign = det > 0.0f ? 1.0f : -1.0f;
      const float cos_part = sign * (b0 * d2 - b2 * d0), sin_part = sign * (a0 * d2 - a2 * d0);
      phase[x] = detail::atan2Approx(sin_part, cos_part);
      if (phase[x] > kPiF) phase[x] -= kTwoPiF;
      solved[x] = 0;
    }
  }
  if (correct) phase_correction_.correct(r.wrapped.view(), compensated_state_.cview());
}

template void MetricDecoder::compensateMotion(const std::vector<ImageView<const uint8_t>>&, int);
template void MetricDecoder::compensateMotion(const std::vector<ImageView<const uint16_t>>&, int);

template <typename T>
Status MetricDecoder::decodeImpl(const std::vector<ImageView<const T>>& frames, float max_value,
                                 float saturation, ImageView<const T> newest, ImageView<const T> cycle_before) {
  if (!prepared_) return invalidArgument("metric decoder used before prepare()");
  const PatternSetSpec& spec = options_.patterns;
  if (int(frames.size()) != spec.frameCount()) {
    return badInput(std::string("the ") + toString(spec.method) + " pattern set has " +
                    std::to_string(spec.frameCount()) + " frames but " + std::to_string(frames.size()) +
                    " were given");
  }
  const int w = rig_.camera.width, h = rig_.camera.height;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].width() != w || frames[i].height() != h) {
      std::ostringstream m;
      m << "frame " << i + 1 << " is " << frames[i].width() << "x" << frames[i].height()
        << " but the calibrated camera is " << w << "x" << h;
      return badInput(m.str());
    }
  }
  MetricResult& r = result_;
  r.width = w;
  r.height = h;
  for (Image<float>* img : {&r.coordinate, &r.depth, &r.x, &r.y, &r.confidence, &r.wrapped, &r.modulation}) img->reset(w, h);
  r.texture.reset(w, h);
  r.state.reset(w, h);
  if (r.cloud_storage.size() < r.depth.pixelCount()) r.cloud_storage.resize(r.depth.pixelCount());

  Stopwatch total, lap;
  WrapParams params;
  params.noise_threshold = options_.noise_threshold;
  params.saturation_level = saturation;
  params.to_8bit = 255.0f / max_value;
  const std::size_t level_count = levels_.size();
  const std::size_t fine = level_count - 1;
  const std::size_t fine_first = spec.method == AbsoluteMethod::kMultiFrequency ? 3 * fine : 0;
  const WrapStats stats = wrapPhase({frames[fine_first], frames[fine_first + 1], frames[fine_first + 2]}, params,
                                    {r.wrapped.view(), r.modulation.view(), r.texture.view(), r.state.view()});
  if (stats.dark + stats.saturated >= uint64_t(w) * uint64_t(h)) {
    return badInput("no pixel has a fringe amplitude above the noise threshold; the frames are too dark or show no fringes");
  }
  phase_correction_.correct(r.wrapped.view(), r.state.cview());
  r.rejected_motion = 0;
  const bool motion_check = !newest.empty() && !cycle_before.empty() && frames.size() == 3;
  if (motion_check) {
    if (newest.width() != w || newest.height() != h || cycle_before.width() != w || cycle_before.height() != h) {
      return badInput("motion reference frames must be camera-sized");
    }
    // The previous window: the same three patterns one frame earlier, i.e. the newest frame's
    // slot taken by the frame one cycle before it.
    int slot = -1;
    for (int k = 0; k < 3; ++k) {
      if (frames[std::size_t(k)].data() == newest.data()) slot = k;
    }
    if (slot < 0) return invalidArgument("the motion reference's newest frame is not one of the window's frames");
    FrameTriplet<T> previous = {frames[0], frames[1], frames[2]};
    previous[std::size_t(slot)] = cycle_before;
    previous_phase_.reset(w, h);
    scratch_modulation_.reset(w, h);
    scratch_texture_.reset(w, h);
    scratch_state_.reset(w, h);
    wrapPhase(previous, params,
              {previous_phase_.view(), scratch_modulation_.view(), scratch_texture_.view(), scratch_state_.view()});
    phase_correction_.correct(previous_phase_.view(), scratch_state_.cview());
    motion_factor_.reset(w, h);
    if (spec.method == AbsoluteMethod::kTracked) {
      compensateMotion(frames, slot);
    } else {
    const float reject = float(options_.motion_reject_radians);
    for (int y = 0; y < h; ++y) {
      const float* phase = r.wrapped.row(y);
      const float* before = previous_phase_.row(y);
      const uint8_t* state_before = scratch_state_.row(y);
      const float* modulation = r.modulation.row(y);
      uint8_t* state = r.state.row(y);
      float* factor = motion_factor_.row(y);
      for (int x = 0; x < w; ++x) {
        factor[x] = 0.0f;
        if (state[x] != 0) continue;
        if (state_before[x] != 0) {  // no fringe one frame ago: nothing to compare
          factor[x] = 1.0f;
          continue;
        }
        float change = std::fabs(phase[x] - before[x]);
        if (change > float(std::numbers::pi)) change = float(2.0 * std::numbers::pi) - change;
        // 3.5 / B: three standard deviations of the difference of two phases, each with
        // sqrt(2/3) / B of noise for one grey level of sensor noise.
        const float threshold = reject + 3.5f / std::max(modulation[x], 1.0f);
        if (change > threshold) {
          state[x] = pixel_state::kRemoved;
          ++r.rejected_motion;
        } else {
          factor[x] = 1.0f - change / threshold;
        }
      }
    }
    }
  }
  if (spec.method == AbsoluteMethod::kMultiFrequency) {
    level_phase_.resize(level_count - 1);
    scratch_modulation_.reset(w, h);
    scratch_texture_.reset(w, h);
    scratch_state_.reset(w, h);
    for (std::size_t level = 0; level + 1 < level_count; ++level) {
      level_phase_[level].reset(w, h);
      wrapPhase({frames[3 * level], frames[3 * level + 1], frames[3 * level + 2]}, params,
                {level_phase_[level].view(), scratch_modulation_.view(), scratch_texture_.view(), scratch_state_.view()});
      phase_correction_.correct(level_phase_[level].view(), scratch_state_.cview());
      // A pixel needs fringes at every level.
      for (std::size_t i = 0; i < r.state.pixelCount(); ++i) {
        if (scratch_state_.data()[i] != 0 && r.state.data()[i] == 0) r.state.data()[i] = scratch_state_.data()[i];
      }
    }
  }
  r.timings.wrap_ms = lap.lapMs();

  if (spec.method == AbsoluteMethod::kGeometric) {
    const GeometricDepthStats g =
        geometricDepth(geometric_table_, r.wrapped.cview(), r.modulation.cview(), r.texture.cview(), depthOutputs());
    r.cloud_size = g.points;
    r.rejected_range = g.rejected;
    r.rejected_no_marker = 0;
    r.rejected_discontinuity = 0;
    r.marker_regions_refused = 0;
    r.marker_regions = r.marker_regions_resolved = 0;
    r.timings.order_ms = 0.0;
    if (motion_check) {
      for (std::size_t i = 0; i < r.confidence.pixelCount(); ++i) r.confidence.data()[i] *= motion_factor_.data()[i];
    }
    r.timings.triangulate_ms = lap.lapMs();
    r.timings.cloud_ms = 0.0;
    r.timings.total_ms = total.elapsedMs();
    if (g.points == 0) return badInput("no pixel decoded to a depth inside the working range [z-min, z-max]");
    return Status::ok();
  }

  // Fringe order -> absolute coordinate.
  if (spec.method == AbsoluteMethod::kGrayCode) grayOrders(frames);
  const double period = levels_.back();
  const double extent = spec.extent();
  r.rejected_range = 0;
  r.rejected_no_marker = 0;
  r.rejected_discontinuity = 0;
  r.marker_regions_refused = 0;
  r.marker_regions = r.marker_regions_resolved = 0;
  r.tracked_regions = r.tracking_refused = 0;
  r.rejected_track = 0;
  if (hasMarker(spec.method)) markerCoordinates();
  for (int y = 0; y < h && !hasMarker(spec.method); ++y) {
    const float* phase = r.wrapped.row(y);
    uint8_t* state = r.state.row(y);
    float* coordinate = r.coordinate.row(y);
    for (int x = 0; x < w; ++x) {
      coordinate[x] = kNaN;
      if (state[x] != 0) continue;
      const double frac = fractionalCoordinate(phase[x], period);
      double u = kNaN;
      switch (spec.method) {
        case AbsoluteMethod::kGeometric: break;  // geometricDepth()
        case AbsoluteMethod::kGrayCode: {
          const int half = gray_index_.at(x, y);
          const int k1 = half >> 1, k2 = (half + 1) >> 1;
          const int n = frac < 0.25 * period ? k2 : frac < 0.75 * period ? k1 : k2 - 1;
          u = frac + n * period;
          break;
        }
        case AbsoluteMethod::kMarker:
        case AbsoluteMethod::kTracked: break;  // markerCoordinates()
        case AbsoluteMethod::kMultiFrequency: {
          const double coarse_period = levels_[0];
          u = fractionalCoordinate(level_phase_[0].at(x, y), coarse_period);
          if (u > 0.5 * (extent + coarse_period)) u -= coarse_period;  // just left of the pattern
          for (std::size_t level = 1; level < level_count; ++level) {
            const double p = levels_[level];
            const double f = level == fine ? frac : fractionalCoordinate(level_phase_[level].at(x, y), p);
            u = f + std::nearbyint((u - f) / p) * p;
          }
          break;
        }
      }
      if (!(u >= -0.5 && u <= extent - 0.5)) {
        state[x] = pixel_state::kRemoved;
        ++r.rejected_range;
        continue;
      }
      coordinate[x] = float(u);
    }
  }
  r.timings.order_ms = lap.lapMs();
  if (options_.coordinates_only) {
    r.cloud_size = 0;
    r.timings.total_ms = total.elapsedMs();
    return Status::ok();
  }

  if (spec.method == AbsoluteMethod::kTracked) {
    const GeometricDepthStats g = depthFromCoordinates(geometric_table_, r.coordinate.cview(), r.modulation.cview(),
                                                       r.texture.cview(), depthOutputs());
    r.cloud_size = g.points;
    r.rejected_range += g.rejected;
    for (std::size_t i = 0; i < r.depth.pixelCount(); ++i) {
      if (!std::isfinite(r.depth.data()[i])) r.coordinate.data()[i] = kNaN;
    }
    if (motion_check) {
      for (std::size_t i = 0; i < r.confidence.pixelCount(); ++i) r.confidence.data()[i] *= motion_factor_.data()[i];
    }
    r.timings.triangulate_ms = lap.lapMs();
    r.timings.cloud_ms = 0.0;
    r.timings.total_ms = total.elapsedMs();
    if (r.marker_regions_resolved + r.tracked_regions == 0) {
      return badInput("the marker stripe was not found in any of the " + std::to_string(r.marker_regions) +
                      " unwrapped regions and none was tracked from the previous frame: the tracked method "
                      "needs a surface that the stripe crosses to start from");
    }
    if (g.points == 0) return badInput("no pixel decoded to a depth inside the working range [z-min, z-max]");
    return Status::ok();
  }
  triangulator_.triangulate(r.coordinate.cview(), r.depth.view(), r.x.view(), r.y.view());
  r.timings.triangulate_ms = lap.lapMs();

  std::size_t count = 0;
  for (int y = 0; y < h; ++y) {
    uint8_t* state = r.state.row(y);
    float* depth = r.depth.row(y);
    for (int x = 0; x < w; ++x) {
      float& confidence = r.confidence.at(x, y);
      if (state[x] != 0) {
        confidence = 0.0f;
        depth[x] = r.x.at(x, y) = r.y.at(x, y) = r.coordinate.at(x, y) = kNaN;
        continue;
      }
      const float z = depth[x];
      if (!(z >= options_.z_min && z <= options_.z_max)) {
        state[x] = pixel_state::kRemoved;
        ++r.rejected_range;
        confidence = 0.0f;
        depth[x] = r.x.at(x, y) = r.y.at(x, y) = r.coordinate.at(x, y) = kNaN;
        continue;
      }
      state[x] = pixel_state::kUnwrapped;
      confidence = std::min(1.0f, r.modulation.at(x, y) / 127.5f) * (motion_check ? motion_factor_.at(x, y) : 1.0f);
      CloudPoint& p = r.cloud_storage[count++];
      p.x = r.x.at(x, y);
      p.y = r.y.at(x, y);
      p.z = z;
      p.r = p.g = p.b = r.texture.at(x, y);
      p.pad = 0;
    }
  }
  r.cloud_size = count;
  r.timings.cloud_ms = lap.lapMs();
  r.timings.total_ms = total.elapsedMs();
  if (hasMarker(spec.method) && r.marker_regions_resolved + r.tracked_regions == 0) {
    const std::string refused =
        r.marker_regions_refused > 0
            ? " (" + std::to_string(r.marker_regions_refused) +
                  " refused: a depth step runs through them, so one fringe order cannot hold)"
            : "";
    const bool tracked = spec.method == AbsoluteMethod::kTracked;
    return badInput("the marker stripe was not found in any of the " + std::to_string(r.marker_regions) +
                    " unwrapped regions" + refused + (tracked ? " and none was tracked from the previous frame" : "") +
                    ": the " + toString(spec.method) +
                    " method needs one smooth surface that the stripe crosses "
                    "(use graycode for scenes with depth steps)");
  }
  if (count == 0) return badInput("no pixel decoded to a depth inside the working range [z-min, z-max]");
  return Status::ok();
}

template Status MetricDecoder::decodeImpl(const std::vector<ImageView<const uint8_t>>&, float, float,
                                          ImageView<const uint8_t>, ImageView<const uint8_t>);
template Status MetricDecoder::decodeImpl(const std::vector<ImageView<const uint16_t>>&, float, float,
                                          ImageView<const uint16_t>, ImageView<const uint16_t>);

}  // namespace fringe::decode
