// MetricDecoder, tracked method: motion compensation of the sliding window's phase (see
// metric_decoder.h).
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "atan2_approx.h"
#include "fringe/decode/quality.h"
#include "fringe/decode/types.h"
#include "metric_decoder_internal.h"
#include "motion_kernels.h"

namespace fringe::decode {

using detail::kNaN;

namespace detail {

void accumulateRatesReference(const float* phase, const float* phase_before, const uint8_t* state,
                              const uint8_t* state_before, int width, float* sum, float* square,
                              float* count) {
  constexpr float kTwoPiF = float(2.0 * std::numbers::pi);
  constexpr float kInverseTwoPiF = float(0.5 / std::numbers::pi);
  for (int x = 0; x < width; ++x) {
    if (state[x] != 0 || state_before[x] != 0) continue;
    float d = phase[x] - phase_before[x];
    d -= kTwoPiF * std::nearbyint(d * kInverseTwoPiF);
    if (!(std::fabs(d) <= kMaxPhaseRate)) continue;
    sum[x] += d;
    square[x] += d * d;
    count[x] += 1.0f;
  }
}

template <typename T>
uint64_t compensateRowReference(const MotionRow& row, const T* i0, const T* i1, const T* i2, const T* i_before,
                                const MotionRowOutputs& out) {
  constexpr float kTwoPiF = float(2.0 * std::numbers::pi), kPiF = float(std::numbers::pi);
  constexpr float kInverseTwoPiF = float(0.5 / std::numbers::pi);
  const float cos_delta[3] = {-0.5f, 1.0f, -0.5f};
  const float sin_delta[3] = {-0.8660254f, 0.0f, 0.8660254f};
  uint64_t rejected = 0;
  for (int x = 0; x < row.width; ++x) {
    out.factor[x] = 0.0f;
    out.phase[x] = row.phase[x];
    out.state[x] = row.state[x];
    if (out.state[x] != 0) continue;
    const float omega = row.omega[x];
    if (row.state_before[x] != 0 || !std::isfinite(omega)) {  // nothing to compare with
      out.factor[x] = 1.0f;
      continue;
    }
    float d = out.phase[x] - row.phase_before[x];
    d -= kTwoPiF * std::nearbyint(d * kInverseTwoPiF);
    // 3.5 / B: three standard deviations of a phase difference's noise (one grey level).
    const float noise = 3.5f / std::max(row.modulation[x], 1.0f);
    const float departure = std::fabs(d - omega);
    const float spread = row.spread[x];
    const float b = row.modulation[x], b_before = row.modulation_before[x];
    const float ripple = std::fabs(omega);
    const float limit = kRippleDeparture * ripple + (kRateDeparture + noise);
    const float spread_limit = kRippleSpread * ripple + (0.3f * noise + kRateSpread);
    const float amplitude_limit = kRippleAmplitude * ripple + kAmplitudeChange;
    const bool amplitude_changed = std::max(b, b_before) > amplitude_limit * std::min(b, b_before) + 3.5f;
    if (std::fabs(d) > kMaxPhaseRate || departure > limit || spread > spread_limit || amplitude_changed) {
      out.state[x] = pixel_state::kRemoved;
      ++rejected;
      continue;
    }
    out.factor[x] = 1.0f - 0.5f * std::min(1.0f, departure / limit) - 0.5f * ripple / kMaxPhaseRate;
    // cos and sin of omega tau for tau = -1, -2, -3 (|omega| <= 1.5: Taylor to the 9th/8th
    // order, then the double- and triple-angle forms).
    const float o2 = omega * omega;
    const float c1 = 1.0f - o2 * (0.5f - o2 * (1.0f / 24 - o2 * (1.0f / 720 - o2 * (1.0f / 40320))));
    const float s1 = omega * (1.0f - o2 * (1.0f / 6 - o2 * (1.0f / 120 - o2 * (1.0f / 5040 - o2 * (1.0f / 362880)))));
    const float cos_tau[4] = {1.0f, c1, 2.0f * c1 * c1 - 1.0f, c1 * (4.0f * c1 * c1 - 3.0f)};
    // sin(-omega), sin(-2 omega), sin(-3 omega)
    const float sin_tau[4] = {0.0f, -s1, -2.0f * s1 * c1, -s1 * (3.0f - 4.0f * s1 * s1)};
    float ct[3], st[3];
    int newest = 0;
    for (int k = 0; k < 3; ++k) {
      const int age = row.age[k];
      if (age == 0) newest = k;
      ct[k] = cos_delta[k] * cos_tau[age] - sin_delta[k] * sin_tau[age];
      st[k] = sin_delta[k] * cos_tau[age] + cos_delta[k] * sin_tau[age];
    }
    const float d0 = float(i0[x]) - float(i1[x]), d2 = float(i2[x]) - float(i1[x]);
    const float a0 = ct[0] - ct[1], b0 = st[0] - st[1], a2 = ct[2] - ct[1], b2 = st[2] - st[1];
    const float det = b0 * a2 - a0 * b2;
    if (std::fabs(det) < 1e-3f) continue;  // |omega| far beyond the limit: cannot happen
    // The fit I_k = A + B cos(phi + delta_k + omega tau_k): B cos phi, B sin phi, A; then the
    // frame a cycle before the newest, predicted, against the one taken.
    const float b_cos = (b0 * d2 - b2 * d0) / det, b_sin = (a0 * d2 - a2 * d0) / det;
    const float mean = float(i1[x]) - (b_cos * ct[1] - b_sin * st[1]);
    const float cos_back = cos_delta[newest] * cos_tau[3] - sin_delta[newest] * sin_tau[3];
    const float sin_back = sin_delta[newest] * cos_tau[3] + cos_delta[newest] * sin_tau[3];
    const float predicted = mean + b_cos * cos_back - b_sin * sin_back;
    if (std::fabs(float(i_before[x]) - predicted) * row.to_8bit > kFrameResidual * b + 4.0f) {
      out.state[x] = pixel_state::kRemoved;
      out.factor[x] = 0.0f;
      ++rejected;
      continue;
    }
    // A rate under the static phase noise moves the phase by less than that: nothing to solve.
    if (std::fabs(omega) < kStaticRate) continue;
    // atan2 needs only the sign of the determinant, not the division.
    const float sign = det > 0.0f ? 1.0f : -1.0f;
    const float cos_part = sign * (b0 * d2 - b2 * d0), sin_part = sign * (a0 * d2 - a2 * d0);
    float solved_phase = detail::atan2Approx(sin_part, cos_part);
    if (solved_phase > kPiF) solved_phase -= kTwoPiF;
    out.phase[x] = solved_phase;
    out.solved[x] = 0;
  }
  return rejected;
}

template uint64_t compensateRowReference(const MotionRow&, const uint8_t*, const uint8_t*, const uint8_t*,
                                         const uint8_t*, const MotionRowOutputs&);
template uint64_t compensateRowReference(const MotionRow&, const uint16_t*, const uint16_t*, const uint16_t*,
                                         const uint16_t*, const MotionRowOutputs&);

}  // namespace detail

// The tracked method's motion: the frames of a window are a frame apart, and a surface that
// moves shifts its phase between them. With the phase rate omega (radians per frame, from
// this window's phase against the previous window's, averaged over the pixel's tile, sized
// to 0.8 of a fringe by motionTileFor, so its noise does not enter the phase) each frame's pattern shift is known exactly: delta_k +
// omega tau_k, tau_k = 0, -1, -2 frames for the newest and the two before. The three-step
// system is solved with those shifts, which gives the phase at the newest frame's instant:
// the instant the depth frame represents. A pixel whose own rate departs from its
// neighbourhood's (an occluding edge sweeping over it), or that moves faster than
// kMaxPhaseRate (limbs: the linear motion model no longer holds), gets no depth. The per-row
// work is motion_kernels.h's (SIMD); this function owns the tiles. In: raw_phase_/raw_state_
// (this window), previous_phase_/scratch_state_ (the window one frame earlier); out:
// result_.wrapped and result_.state; scratch_modulation_ is the window before's amplitude.
template <typename T>
void MetricDecoder::compensateMotion(const std::vector<ImageView<const T>>& frames, ImageView<const T> cycle_before,
                                     int newest_slot, float to_8bit) {
  using namespace detail;
  MetricResult& r = result_;
  const int w = r.width, h = r.height;
  const int kTile = motion_tile_;
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  // Per tile (T = motion_tile_ pixels a side): the mean rate and its spread over the usable
  // pixels, summed per column over the tile row's image rows first (the SIMD pass adds whole
  // rows), then per tile.
  tile_sum_.assign(std::size_t(tiles_x) * std::size_t(tiles_y), 0.0f);
  tile_square_.assign(tile_sum_.size(), 0.0f);
  tile_count_.assign(tile_sum_.size(), 0.0f);
  // Row bands (forBands): each band owns its slice of the per-column and per-row scratch, so
  // the bands share nothing they write; the sums keep their order, so any split gives the
  // same bits.
  const int bands = bandCount();
  const std::size_t columns = std::size_t(w);
  for (auto* v : {&column_sum_, &column_square_, &column_count_}) v->resize(columns * std::size_t(bands));
  forBands(tiles_y, [&](int band, int ty0, int ty1) {
    float* column_sum = column_sum_.data() + std::size_t(band) * columns;
    float* column_square = column_square_.data() + std::size_t(band) * columns;
    float* column_count = column_count_.data() + std::size_t(band) * columns;
    for (int ty = ty0; ty < ty1; ++ty) {
      std::fill_n(column_sum, columns, 0.0f);
      std::fill_n(column_square, columns, 0.0f);
      std::fill_n(column_count, columns, 0.0f);
      for (int y = ty * kTile; y < std::min(h, (ty + 1) * kTile); ++y) {
        accumulateRates(raw_phase_.row(y), previous_phase_.row(y), raw_state_.row(y), scratch_state_.row(y), w,
                        column_sum, column_square, column_count);
      }
      float* sum = tile_sum_.data() + std::size_t(ty) * std::size_t(tiles_x);
      float* square = tile_square_.data() + std::size_t(ty) * std::size_t(tiles_x);
      float* count = tile_count_.data() + std::size_t(ty) * std::size_t(tiles_x);
      for (int x = 0; x < w; ++x) {
        sum[x / kTile] += column_sum[x];
        square[x / kTile] += column_square[x];
        count[x / kTile] += column_count[x];
      }
    }
  });
  for (std::size_t t = 0; t < tile_sum_.size(); ++t) {
    const float n = tile_count_[t];
    const float mean = n >= 8.0f ? tile_sum_[t] / n : kNaN;  // too few pixels: no rate
    tile_sum_[t] = mean;
    tile_square_[t] = n >= 8.0f ? std::sqrt(std::max(0.0f, tile_square_[t] / n - mean * mean)) : kNaN;
  }
  const std::size_t rate_size = std::size_t(tiles_x) + 1;
  const std::size_t padded_size = std::size_t(tiles_x) * kTile;  // whole tiles: the fills need no clipping
  row_rate_.resize(rate_size * std::size_t(bands));
  omega_row_.resize(padded_size * std::size_t(bands));
  spread_row_.resize(omega_row_.size());
  compensated_state_.reset(w, h);
  // The rate between the tile centres (bilinear), where the neighbouring tiles have one: a rate
  // that changes across the surface (a turning head) is followed, not stepped. Centres lie at
  // T t + (T - 1) / 2, so pixels T t + T / 2 .. T t + T / 2 + T - 1 lie between centres t and
  // t + 1 with the weights (j + 0.5) / T (T is even); before the first centre the first tile's
  // rate holds, after the last the last.
  std::array<float, kMaxMotionTile> weights;
  for (int j = 0; j < kTile; ++j) weights[std::size_t(j)] = (float(j) + 0.5f) / float(kTile);
  const int last_pair = std::max(0, tiles_x - 2);
  const int padded = tiles_x * kTile;
  std::array<uint64_t, kMaxBands> rejected{};
  forBands(h, [&](int band, int y0, int y1) {
    if (y0 >= y1) return;
    std::fill_n(compensated_state_.row(y0), std::size_t(y1 - y0) * std::size_t(w), pixel_state::kRemoved);
    float* row_rate = row_rate_.data() + std::size_t(band) * rate_size;
    float* omega = omega_row_.data() + std::size_t(band) * padded_size;
    float* spread = spread_row_.data() + std::size_t(band) * padded_size;
    MotionRow row;
    row.width = w;
    row.to_8bit = to_8bit;
    row.omega = omega;
    row.spread = spread;
    for (int k = 0; k < 3; ++k) row.age[k] = (newest_slot - k + 3) % 3;
    for (int y = y0; y < y1; ++y) {
      {  // this row between the tile rows above and below its centre (NaN where either has none)
        const float fy = std::clamp((float(y) - 0.5f * float(kTile - 1)) / float(kTile), 0.0f, float(tiles_y - 1));
        const int ty = std::min(int(fy), std::max(0, tiles_y - 2));
        const int ty1 = std::min(ty + 1, tiles_y - 1);
        const float ay = fy - float(ty);
        const float* above = tile_sum_.data() + std::size_t(ty) * std::size_t(tiles_x);
        const float* below = tile_sum_.data() + std::size_t(ty1) * std::size_t(tiles_x);
        for (int t = 0; t < tiles_x; ++t) row_rate[t] = above[t] + ay * (below[t] - above[t]);
        row_rate[tiles_x] = row_rate[tiles_x - 1];
      }
      const float* rate = row_rate;
      for (int x = 0; x < std::min(padded, kTile / 2); ++x) omega[x] = rate[0] + 0.0f * (rate[1] - rate[0]);
      for (int t = 0; t + 1 < tiles_x; ++t) {
        const float left = rate[t], difference = rate[t + 1] - rate[t];
        float* out = omega + t * kTile + kTile / 2;
        for (int j = 0; j < kTile; ++j) out[j] = left + weights[std::size_t(j)] * difference;
      }
      for (int x = std::max(kTile / 2, (tiles_x - 1) * kTile + kTile / 2); x < padded; ++x) {
        omega[x] = rate[last_pair] + (tiles_x > 1 ? 1.0f : 0.0f) * (rate[last_pair + 1] - rate[last_pair]);
      }
      // Where a neighbouring tile has no rate, the pixel's own tile's; none where that has none
      // (NaN != NaN: no library call, so the loops vectorise).
      const float* tile_rate = tile_sum_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
      const float* tile_spread = tile_square_.data() + std::size_t(y / kTile) * std::size_t(tiles_x);
      for (int t = 0; t < tiles_x; ++t) {
        const float own = tile_rate[t], own_spread = tile_spread[t];
        float* o = omega + t * kTile;
        float* s = spread + t * kTile;
        for (int j = 0; j < kTile; ++j) {
          const float between = o[j];
          o[j] = own != own ? own : (between != between ? own : between);
          s[j] = own_spread;
        }
      }
      row.phase = raw_phase_.row(y);
      row.state = raw_state_.row(y);
      row.phase_before = previous_phase_.row(y);
      row.state_before = scratch_state_.row(y);
      row.modulation = r.modulation.row(y);
      row.modulation_before = scratch_modulation_.row(y);
      const MotionRowOutputs out{r.wrapped.row(y), r.state.row(y), compensated_state_.row(y), motion_factor_.row(y)};
      rejected[std::size_t(band)] +=
          compensateRow(row, frames[0].row(y), frames[1].row(y), frames[2].row(y), cycle_before.row(y), out);
    }
    if (!phase_correction_.isIdentity())
      phase_correction_.correct(rowsOf(r.wrapped.view(), y0, y1), rowsOf(compensated_state_.cview(), y0, y1));
  });
  for (uint64_t n : rejected) r.rejected_motion += n;
}

template void MetricDecoder::compensateMotion(const std::vector<ImageView<const uint8_t>>&, ImageView<const uint8_t>,
                                             int, float);
template void MetricDecoder::compensateMotion(const std::vector<ImageView<const uint16_t>>&, ImageView<const uint16_t>,
                                             int, float);

}  // namespace fringe::decode
