// The tracked method's motion compensation per image row (MetricDecoder::compensateMotion
// drives them): the scalar definitions (...Reference, metric_motion.cpp) and their SIMD paths
// (motion_simd.cpp, per Highway target), tested against each other on every target
// (tests/decode/test_motion_kernels.cpp). Internal to fringe::decode. None allocates.
#pragma once

#include <cstdint>

namespace fringe::decode::detail {

constexpr float kMaxPhaseRate = 1.5f;   // rad per frame: 4.8 px at a 20 px period
// A pixel's rate may depart from its tile's by kRateDeparture (rad per frame, beyond its noise);
// a tile's rates may spread by kRateSpread. Looser keeps more of a fast-turning head (demo
// head: 0.3 -> 92 % of lit pixels at 0.42 mm) at the cost of accuracy and outliers.
constexpr float kRateDeparture = 0.25f;
constexpr float kRateSpread = 0.2f;
constexpr float kStaticRate = 0.01f;    // rad per frame: under the static phase noise
constexpr float kAmplitudeChange = 1.15f;  // ratio of this window's B to the previous one's
constexpr float kFrameResidual = 0.15f;    // of B: the frame a cycle back against the fit
// The rates and amplitudes the first checks compare come from uncompensated three-step solves,
// which carry the motion's own ripple: with a phase rate omega (rad per frame) a pixel's rate
// (this window's phase minus the previous one's) departs from omega by up to |omega|, a tile's
// rates spread by about 0.65 |omega| over a fringe, and the two windows' amplitudes differ by a
// ratio of up to 1 + |omega| (linear phase drift over every phase and slot order, simulated).
// The amplitude limit grows by all of it; the rate limits by 0.3 |omega|, less than the ripple's
// bound, because they are what catches an occluding edge (more lets mixed pixels through: the
// moving sphere before a wall, 1280x1024, 0.3 -> 94 % of lit pixels and 0.07 -> 0.16 % outliers
// at 1.0 / 0.65). The frame a cycle back against the compensated fit, which has no ripple, keeps
// its limit.
constexpr float kRippleDeparture = 0.3f;
constexpr float kRippleSpread = 0.3f;
constexpr float kRippleAmplitude = 1.0f;

// Pass 1, one row: for each column where both windows have fringes and the wrapped phase
// difference d (this window's phase minus the previous window's, folded to [-pi, pi]) is at
// most kMaxPhaseRate, adds d, d^2 and 1 to the column's sum, square and count.
void accumulateRatesReference(const float* phase, const float* phase_before, const uint8_t* state,
                              const uint8_t* state_before, int width, float* sum, float* square,
                              float* count);
void accumulateRates(const float* phase, const float* phase_before, const uint8_t* state,
                     const uint8_t* state_before, int width, float* sum, float* square, float* count);

// Pass 2, one row. Per pixel with fringes (state 0), with the rate omega the driver
// interpolated for it (NaN: none) and its tile's spread:
//   - no rate, or no fringes one window ago: factor 1, phase kept;
//   - |d| > kMaxPhaseRate, |d - omega| beyond kRateDeparture + noise + kRippleDeparture |omega|,
//     the tile's spread beyond kRateSpread + 0.3 noise + kRippleSpread |omega| (noise = 3.5 / B),
//     or the fringe amplitude changed from the window before by more than kAmplitudeChange +
//     kRippleAmplitude |omega| (plus 3.5 grey levels: its noise), as it
//     does where the window's frames see two surfaces (an occluding edge moving over the
//     pixel), or the frame one cycle before the newest (i_before: the same pattern three frames
//     earlier) departing from what the compensated fit predicts for it by more than
//     kFrameResidual B + 4 grey levels (a fourth observation of the pixel that a window mixing
//     two surfaces cannot also explain): state kRemoved, factor 0, counted;
//   - else factor 1 - 0.5 min(1, departure / its limit) - 0.5 |omega| / kMaxPhaseRate, and where
//     |omega| >= kStaticRate the three-step system is re-solved with the shifts
//     delta_k + omega tau_k (tau_k = -age[k] frames), giving the phase at the newest frame's
//     instant; solved[x] = 0 marks a re-solved pixel.
// Pixels without fringes get factor 0.
struct MotionRow {
  int width = 0;
  const float* phase = nullptr;        // this window's wrapped phase (may be out.phase)
  const uint8_t* state = nullptr;      // and its state (may be out.state)
  const float* phase_before = nullptr;
  const uint8_t* state_before = nullptr;
  const float* modulation = nullptr;
  const float* modulation_before = nullptr;
  const float* omega = nullptr;   // per pixel: the phase rate, rad per frame (NaN: none)
  const float* spread = nullptr;  // per pixel: the standard deviation of its tile's rates
  int age[3] = {0, 1, 2};  // frames[k] was taken age[k] frames before the newest
  float to_8bit = 1.0f;    // frame values to the 8-bit grey levels B is measured in
};

struct MotionRowOutputs {
  float* phase;      // the phase, compensated where solved (every pixel written)
  uint8_t* state;    // the state, kRemoved where motion rejects the pixel (every pixel written)
  uint8_t* solved;   // 0 where re-solved, untouched elsewhere
  float* factor;     // confidence factor
};

// Returns the number of pixels the row rejected.
// i0..i2: the window's frames (frames[k]); i_before: the frame one cycle before the newest.
template <typename T>
uint64_t compensateRowReference(const MotionRow& row, const T* i0, const T* i1, const T* i2, const T* i_before,
                                const MotionRowOutputs& out);
uint64_t compensateRow(const MotionRow& row, const uint8_t* i0, const uint8_t* i1, const uint8_t* i2,
                       const uint8_t* i_before, const MotionRowOutputs& out);
uint64_t compensateRow(const MotionRow& row, const uint16_t* i0, const uint16_t* i1, const uint16_t* i2,
                       const uint16_t* i_before, const MotionRowOutputs& out);

}  // namespace fringe::decode::detail
