// MetricDecoder: the decode of a window (see metric_decoder.h; preparation in metric_prepare.cpp).
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>

#include "fringe/core/clock.h"
#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"
#include "metric_decoder_internal.h"

namespace fringe::decode {
namespace {

using detail::kNaN;
using detail::kTwoPi;

// Position within the fringe, [0, P): the decoded phase is -2 pi u / P (mod 2 pi).
inline double fractionalCoordinate(float phase, double period) {
  double f = -double(phase) / kTwoPi;
  f -= std::floor(f);
  return f * period;
}

}  // namespace

GeometricDepthStats MetricDecoder::depthInBands(bool from_coordinate, ImageView<const float> input, bool motion) {
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const GeometricDepthOutputs whole = depthOutputs();
  std::array<GeometricDepthStats, kMaxBands> parts{};
  forBands(h, [&](int band, int y0, int y1) {
    if (y0 >= y1) return;
    GeometricDepthOutputs out = whole;
    out.cloud = whole.cloud + std::size_t(y0) * std::size_t(w);  // room for the band's every pixel
    parts[std::size_t(band)] =
        from_coordinate
            ? depthFromCoordinatesRows(geometric_table_, input, r.modulation.cview(), r.texture.cview(), out, y0, y1)
            : geometricDepthRows(geometric_table_, input, r.modulation.cview(), r.texture.cview(), out, y0, y1);
    if (motion) {
      float* confidence = r.confidence.row(y0);
      const float* factor = motion_factor_.row(y0);
      for (std::size_t i = 0; i < std::size_t(y1 - y0) * std::size_t(w); ++i) confidence[i] *= factor[i];
    }
  });
  // The bands' points, in row order from the start of the cloud.
  GeometricDepthStats total;
  for (int band = 0; band < bandCount(); ++band) {
    int y0 = 0, y1 = 0;
    RowBands::bandRows(h, 1, bandCount(), band, y0, y1);
    const GeometricDepthStats& part = parts[std::size_t(band)];
    const std::size_t from = std::size_t(y0) * std::size_t(w);
    if (part.points > 0 && from != total.points)
      std::memmove(static_cast<void*>(whole.cloud + total.points), whole.cloud + from, part.points * sizeof(CloudPoint));
    total.points += part.points;
    total.rejected += part.rejected;
  }
  return total;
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
                             ImageView<const uint8_t> cycle_before, uint64_t newest_sequence) {
  return finishTracking(decodeImpl(frames, 255.0f, 255.0f, newest, cycle_before, newest_sequence));
}

Status MetricDecoder::decode(const std::vector<ImageView<const uint16_t>>& frames, int bit_depth,
                             ImageView<const uint16_t> newest, ImageView<const uint16_t> cycle_before,
                             uint64_t newest_sequence) {
  if (bit_depth < 9 || bit_depth > 16)
    return finishTracking(invalidArgument("16-bit frames must hold 9..16 significant bits"));
  const float top_code = float(((1u << bit_depth) - 1u) << (16 - bit_depth));
  return finishTracking(decodeImpl(frames, 65535.0f, top_code, newest, cycle_before, newest_sequence));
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

template <typename T>
Status MetricDecoder::decodeImpl(const std::vector<ImageView<const T>>& frames, float max_value,
                                 float saturation, ImageView<const T> newest, ImageView<const T> cycle_before,
                                 uint64_t newest_sequence) {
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
  const bool motion_check = !newest.empty() && !cycle_before.empty() && frames.size() == 3;
  if (motion_check &&
      (newest.width() != w || newest.height() != h || cycle_before.width() != w || cycle_before.height() != h)) {
    raw_sequence_ = kNoSequence;
    return badInput("motion reference frames must be camera-sized");
  }
  // Tracked method with a motion reference: the wrap goes to raw_phase_/raw_state_ (the
  // compensation writes result_.wrapped/state from them), and the previous decode's raw phase
  // is this one's reference where it was of the window one frame earlier.
  const bool compensate = motion_check && spec.method == AbsoluteMethod::kTracked;
  const bool reference_kept = compensate && newest_sequence != kNoSequence && raw_sequence_ != kNoSequence &&
                              raw_sequence_ + 1 == newest_sequence && raw_phase_.width() == w &&
                              raw_phase_.height() == h;
  raw_sequence_ = kNoSequence;
  if (reference_kept) {  // the previous decode's wrap outputs become the reference
    std::swap(previous_phase_, raw_phase_);
    std::swap(scratch_state_, raw_state_);
    std::swap(scratch_modulation_, r.modulation);
    r.modulation.reset(w, h);
  }
  if (compensate) {
    raw_phase_.reset(w, h);
    raw_state_.reset(w, h);
  }
  Image<float>& phase_out = compensate ? raw_phase_ : r.wrapped;
  Image<uint8_t>& state_out = compensate ? raw_state_ : r.state;
  // The wrap and its response correction are per pixel: split into row bands. Where the
  // table's harmonic attenuation is to be measured, on the uncorrected phase, the correction
  // waits for it.
  const bool estimate_now = estimate_attenuation_ && (!motion_check || !attenuation_.estimated);
  std::array<WrapStats, kMaxBands> band_stats{};
  forBands(h, [&](int band, int y0, int y1) {
    if (y0 >= y1) return;
    const FrameTriplet<T> rows = {rowsOf(frames[fine_first], y0, y1), rowsOf(frames[fine_first + 1], y0, y1),
                                  rowsOf(frames[fine_first + 2], y0, y1)};
    band_stats[std::size_t(band)] =
        wrapPhase(rows, params,
                  {rowsOf(phase_out.view(), y0, y1), rowsOf(r.modulation.view(), y0, y1),
                   rowsOf(r.texture.view(), y0, y1), rowsOf(state_out.view(), y0, y1)});
    if (!estimate_now) phase_correction_.correct(rowsOf(phase_out.view(), y0, y1), rowsOf(state_out.cview(), y0, y1));
  });
  if (estimate_now) {
    auto measured = estimateResponseAttenuation(phase_out.cview(), state_out.cview(), chain_response_,
                                                chain_precompensation_);
    if (!measured) return measured.status();
    if (measured->estimated) {
      attenuation_ = measured.value();
      FRINGE_RETURN_IF_ERROR(buildPhaseCorrections(attenuation_.blur_periods * levels_.back()));
    }
    forBands(h, [&](int, int y0, int y1) {
      if (y0 < y1) phase_correction_.correct(rowsOf(phase_out.view(), y0, y1), rowsOf(state_out.cview(), y0, y1));
    });
  }
  WrapStats stats;
  for (const WrapStats& b : band_stats) {
    stats.dark += b.dark;
    stats.saturated += b.saturated;
    stats.max_modulation = std::max(stats.max_modulation, b.max_modulation);
  }
  if (stats.dark + stats.saturated >= uint64_t(w) * uint64_t(h)) {
    return badInput("no pixel has a fringe amplitude above the noise threshold; the frames are too dark or show no fringes");
  }
  if (compensate) raw_sequence_ = newest_sequence;
  r.rejected_motion = 0;
  if (motion_check) {
    // The previous window: the same three patterns one frame earlier, i.e. the newest frame's
    // slot taken by the frame one cycle before it.
    int slot = -1;
    for (int k = 0; k < 3; ++k) {
      if (frames[std::size_t(k)].data() == newest.data()) slot = k;
    }
    if (slot < 0) return invalidArgument("the motion reference's newest frame is not one of the window's frames");
    if (!reference_kept) {
      previous_phase_.reset(w, h);
      scratch_modulation_.reset(w, h);
      scratch_texture_.reset(w, h);
      scratch_state_.reset(w, h);
      forBands(h, [&](int, int y0, int y1) {
        if (y0 >= y1) return;
        FrameTriplet<T> previous = {rowsOf(frames[0], y0, y1), rowsOf(frames[1], y0, y1), rowsOf(frames[2], y0, y1)};
        previous[std::size_t(slot)] = rowsOf(cycle_before, y0, y1);
        wrapPhase(previous, params,
                  {rowsOf(previous_phase_.view(), y0, y1), rowsOf(scratch_modulation_.view(), y0, y1),
                   rowsOf(scratch_texture_.view(), y0, y1), rowsOf(scratch_state_.view(), y0, y1)});
        phase_correction_.correct(rowsOf(previous_phase_.view(), y0, y1), rowsOf(scratch_state_.cview(), y0, y1));
      });
    }
    motion_factor_.reset(w, h);
    if (spec.method == AbsoluteMethod::kTracked) {
      compensateMotion(frames, cycle_before, slot, params.to_8bit);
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
      level_correction_[level].correct(level_phase_[level].view(), scratch_state_.cview());
      // A pixel needs fringes at every level.
      for (std::size_t i = 0; i < r.state.pixelCount(); ++i) {
        if (scratch_state_.data()[i] != 0 && r.state.data()[i] == 0) r.state.data()[i] = scratch_state_.data()[i];
      }
    }
  }
  r.timings.wrap_ms = lap.lapMs();

  if (spec.method == AbsoluteMethod::kGeometric) {
    const GeometricDepthStats g = depthInBands(false, r.wrapped.cview(), motion_check);
    r.cloud_size = g.points;
    r.rejected_range = g.rejected;
    r.rejected_no_marker = 0;
    r.rejected_discontinuity = 0;
    r.marker_regions_refused = 0;
    r.marker_regions = r.marker_regions_resolved = 0;
    r.timings.order_ms = 0.0;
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
    const GeometricDepthStats g = depthInBands(true, r.coordinate.cview(), motion_check);
    r.cloud_size = g.points;
    r.rejected_range += g.rejected;  // the pass left the coordinate only where a depth exists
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
                                          ImageView<const uint8_t>, ImageView<const uint8_t>, uint64_t);
template Status MetricDecoder::decodeImpl(const std::vector<ImageView<const uint16_t>>&, float, float,
                                          ImageView<const uint16_t>, ImageView<const uint16_t>, uint64_t);

}  // namespace fringe::decode
