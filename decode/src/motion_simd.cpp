// SIMD paths of the tracked method's motion compensation rows, per Highway target; the
// definitions are motion_kernels.h's ...Reference functions (metric_motion.cpp).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "motion_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "atan2_simd-inl.h"
#include "fringe/decode/types.h"
#include "motion_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

template <class DF, class V>
HWY_INLINE V foldToPi(DF df, V d) {  // d - 2 pi round(d / 2 pi)
  return hn::NegMulAdd(hn::Set(df, float(2.0 * std::numbers::pi)),
                       hn::Round(hn::Mul(d, hn::Set(df, float(0.5 / std::numbers::pi)))), d);
}

void accumulateRatesImpl(const float* HWY_RESTRICT phase, const float* HWY_RESTRICT phase_before,
                         const uint8_t* HWY_RESTRICT state, const uint8_t* HWY_RESTRICT state_before,
                         int width, float* HWY_RESTRICT sum, float* HWY_RESTRICT square,
                         float* HWY_RESTRICT count) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));
  const auto max_rate = hn::Set(df, detail::kMaxPhaseRate);
  const auto one = hn::Set(df, 1.0f);
  int x = 0;
  for (; x + lanes <= width; x += lanes) {
    const auto both = hn::Or(hn::PromoteTo(di, hn::LoadU(du8, state + x)),
                             hn::PromoteTo(di, hn::LoadU(du8, state_before + x)));
    const auto fringes = hn::RebindMask(df, hn::Eq(both, hn::Zero(di)));
    if (hn::AllFalse(df, fringes)) continue;
    const auto d = foldToPi(df, hn::Sub(hn::LoadU(df, phase + x), hn::LoadU(df, phase_before + x)));
    const auto use = hn::And(fringes, hn::Le(hn::Abs(d), max_rate));
    const auto du = hn::IfThenElseZero(use, d);
    hn::StoreU(hn::Add(hn::LoadU(df, sum + x), du), df, sum + x);
    hn::StoreU(hn::MulAdd(du, du, hn::LoadU(df, square + x)), df, square + x);
    hn::StoreU(hn::Add(hn::LoadU(df, count + x), hn::IfThenElseZero(use, one)), df, count + x);
  }
  detail::accumulateRatesReference(phase + x, phase_before + x, state + x, state_before + x, width - x,
                                   sum + x, square + x, count + x);
}

template <typename T>
uint64_t compensateRowImpl(const detail::MotionRow& row, const T* HWY_RESTRICT i0,
                           const T* HWY_RESTRICT i1, const T* HWY_RESTRICT i2, const T* HWY_RESTRICT i_before,
                           const detail::MotionRowOutputs& out) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const hn::Rebind<T, decltype(df)> dt;
  const int lanes = int(hn::Lanes(df));
  const int width = row.width;
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto zero_i = hn::Zero(di);
  const auto max_rate = hn::Set(df, detail::kMaxPhaseRate);
  const auto inverse_max_rate = hn::Set(df, 1.0f / detail::kMaxPhaseRate);
  const auto departure_limit = hn::Set(df, detail::kRateDeparture);
  const auto spread_limit = hn::Set(df, detail::kRateSpread);
  const auto static_rate = hn::Set(df, detail::kStaticRate);
  const auto noise_scale = hn::Set(df, 3.5f), spread_noise = hn::Set(df, 0.3f);
  const auto amplitude_change = hn::Set(df, detail::kAmplitudeChange);
  const auto ripple_departure = hn::Set(df, detail::kRippleDeparture);
  const auto ripple_spread = hn::Set(df, detail::kRippleSpread);
  const auto ripple_amplitude = hn::Set(df, detail::kRippleAmplitude);
  const auto frame_residual = hn::Set(df, detail::kFrameResidual), residual_floor = hn::Set(df, 4.0f);
  const auto to_8bit = hn::Set(df, row.to_8bit);
  const auto pi = hn::Set(df, float(std::numbers::pi)), two_pi = hn::Set(df, float(2.0 * std::numbers::pi));
  const auto removed = hn::Set(di, pixel_state::kRemoved);
  const float cos_delta[3] = {-0.5f, 1.0f, -0.5f};
  const float sin_delta[3] = {-0.8660254f, 0.0f, 0.8660254f};
  uint64_t rejected = 0;
  int x = 0;
  for (; x + lanes <= width; x += lanes) {
    const auto state_bytes = hn::LoadU(du8, row.state + x);
    const auto phase = hn::LoadU(df, row.phase + x);
    hn::StoreU(state_bytes, du8, out.state + x);
    const auto state_in = hn::PromoteTo(di, state_bytes);
    const auto active = hn::RebindMask(df, hn::Eq(state_in, zero_i));
    if (hn::AllFalse(df, active)) {
      hn::StoreU(zero, df, out.factor + x);
      hn::StoreU(phase, df, out.phase + x);
      continue;
    }
    const auto omega = hn::LoadU(df, row.omega + x);
    const auto rate_known = hn::Eq(omega, omega);  // not NaN
    const auto before_ok =
        hn::RebindMask(df, hn::Eq(hn::PromoteTo(di, hn::LoadU(du8, row.state_before + x)), zero_i));
    const auto compare = hn::And(active, hn::And(before_ok, rate_known));
    const auto d = foldToPi(df, hn::Sub(phase, hn::LoadU(df, row.phase_before + x)));
    const auto noise = hn::Div(noise_scale, hn::Max(hn::LoadU(df, row.modulation + x), one));  // 3.5 / B
    const auto departure = hn::Abs(hn::Sub(d, omega));
    const auto ripple = hn::Abs(omega);
    const auto limit = hn::MulAdd(ripple_departure, ripple, hn::Add(departure_limit, noise));
    const auto spread = hn::LoadU(df, row.spread + x);
    const auto spread_bound = hn::MulAdd(ripple_spread, ripple, hn::MulAdd(spread_noise, noise, spread_limit));
    const auto b = hn::LoadU(df, row.modulation + x), b_before = hn::LoadU(df, row.modulation_before + x);
    const auto amplitude_limit = hn::MulAdd(ripple_amplitude, ripple, amplitude_change);
    const auto amplitude_changed =
        hn::Gt(hn::Max(b, b_before), hn::Add(hn::Mul(amplitude_limit, hn::Min(b, b_before)), noise_scale));
    const auto too_fast =
        hn::Or(hn::Or(hn::Gt(hn::Abs(d), max_rate), hn::Gt(departure, limit)), amplitude_changed);
    const auto reject = hn::And(compare, hn::Or(too_fast, hn::Gt(spread, spread_bound)));
    const auto keep = hn::AndNot(reject, compare);
    const auto kept_factor =
        hn::Sub(hn::Sub(one, hn::Mul(half, hn::Min(one, hn::Div(departure, limit)))),
                hn::Mul(half, hn::Mul(ripple, inverse_max_rate)));
    const auto unchecked = hn::AndNot(compare, active);  // active without a comparison: factor 1
    if (hn::AllFalse(df, keep)) {
      hn::StoreU(hn::IfThenElseZero(unchecked, one), df, out.factor + x);
      hn::StoreU(phase, df, out.phase + x);
      if (!hn::AllFalse(df, reject)) {
        hn::StoreU(hn::DemoteTo(du8, hn::IfThenElse(hn::RebindMask(di, reject), removed, state_in)), du8,
                   out.state + x);
        rejected += hn::CountTrue(df, reject);
      }
      continue;
    }
    // cos and sin of omega tau, tau = -1, -2, -3 (Taylor, then double and triple angles).
    const auto w = hn::IfThenElseZero(keep, omega);  // finite everywhere the polynomials run
    const auto o2 = hn::Mul(w, w);
    auto c1 = hn::NegMulAdd(o2, hn::Set(df, 1.0f / 40320), hn::Set(df, 1.0f / 720));
    c1 = hn::NegMulAdd(o2, c1, hn::Set(df, 1.0f / 24));
    c1 = hn::NegMulAdd(o2, c1, half);
    c1 = hn::NegMulAdd(o2, c1, one);
    auto s1 = hn::NegMulAdd(o2, hn::Set(df, 1.0f / 362880), hn::Set(df, 1.0f / 5040));
    s1 = hn::NegMulAdd(o2, s1, hn::Set(df, 1.0f / 120));
    s1 = hn::NegMulAdd(o2, s1, hn::Set(df, 1.0f / 6));
    s1 = hn::Mul(w, hn::NegMulAdd(o2, s1, one));
    const auto c3 = hn::Mul(c1, hn::Sub(hn::Mul(hn::Set(df, 4.0f), hn::Mul(c1, c1)), hn::Set(df, 3.0f)));
    const auto s3 = hn::Mul(s1, hn::Sub(hn::Set(df, 3.0f), hn::Mul(hn::Set(df, 4.0f), hn::Mul(s1, s1))));
    const decltype(c1) cos_tau[4] = {one, c1, hn::MulSub(hn::Add(c1, c1), c1, one), c3};
    const decltype(c1) sin_tau[4] = {zero, hn::Neg(s1), hn::Neg(hn::Mul(hn::Add(s1, s1), c1)), hn::Neg(s3)};
    decltype(c1) ct[3], st[3];
    int newest = 0;
    for (int k = 0; k < 3; ++k) {
      const int age = row.age[k];
      if (age == 0) newest = k;
      const auto cd = hn::Set(df, cos_delta[k]), sd = hn::Set(df, sin_delta[k]);
      ct[k] = hn::NegMulAdd(sd, sin_tau[age], hn::Mul(cd, cos_tau[age]));
      st[k] = hn::MulAdd(cd, sin_tau[age], hn::Mul(sd, cos_tau[age]));
    }
    const auto f0 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, i0 + x)));
    const auto f1 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, i1 + x)));
    const auto f2 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, i2 + x)));
    const auto fb = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, i_before + x)));
    const auto d0 = hn::Sub(f0, f1), d2 = hn::Sub(f2, f1);
    const auto a0 = hn::Sub(ct[0], ct[1]), b0 = hn::Sub(st[0], st[1]);
    const auto a2 = hn::Sub(ct[2], ct[1]), b2 = hn::Sub(st[2], st[1]);
    const auto det = hn::MulSub(b0, a2, hn::Mul(a0, b2));
    const auto det_ok = hn::Ge(hn::Abs(det), hn::Set(df, 1e-3f));
    const auto cos_numerator = hn::MulSub(b0, d2, hn::Mul(b2, d0));
    const auto sin_numerator = hn::MulSub(a0, d2, hn::Mul(a2, d0));
    // The fit's B cos phi, B sin phi and A; the frame a cycle before the newest, predicted.
    const auto safe_det = hn::IfThenElse(det_ok, det, one);
    const auto b_cos = hn::Div(cos_numerator, safe_det), b_sin = hn::Div(sin_numerator, safe_det);
    const auto mean = hn::Sub(f1, hn::Sub(hn::Mul(b_cos, ct[1]), hn::Mul(b_sin, st[1])));
    const auto cdn = hn::Set(df, cos_delta[newest]), sdn = hn::Set(df, sin_delta[newest]);
    const auto cos_back = hn::Sub(hn::Mul(cdn, cos_tau[3]), hn::Mul(sdn, sin_tau[3]));
    const auto sin_back = hn::Add(hn::Mul(sdn, cos_tau[3]), hn::Mul(cdn, sin_tau[3]));
    const auto predicted = hn::Sub(hn::Add(mean, hn::Mul(b_cos, cos_back)), hn::Mul(b_sin, sin_back));
    const auto residual = hn::Mul(hn::Abs(hn::Sub(fb, predicted)), to_8bit);
    const auto inconsistent =
        hn::And(hn::And(keep, det_ok), hn::Gt(residual, hn::Add(hn::Mul(frame_residual, b), residual_floor)));
    const auto removed_here = hn::Or(reject, inconsistent);
    const auto kept = hn::AndNot(inconsistent, keep);
    hn::StoreU(hn::IfThenElse(kept, kept_factor, hn::IfThenElseZero(unchecked, one)), df, out.factor + x);
    if (!hn::AllFalse(df, removed_here)) {
      hn::StoreU(hn::DemoteTo(du8, hn::IfThenElse(hn::RebindMask(di, removed_here), removed, state_in)), du8,
                 out.state + x);
      rejected += hn::CountTrue(df, removed_here);
    }
    const auto solvable = hn::And(hn::And(kept, det_ok), hn::Ge(hn::Abs(omega), static_rate));
    if (hn::AllFalse(df, solvable)) {
      hn::StoreU(phase, df, out.phase + x);
      continue;
    }
    // atan2 needs only the sign of the determinant, not the division.
    const auto sign = hn::IfThenElse(hn::Gt(det, zero), one, hn::Neg(one));
    auto solved_phase = atan2Vec(df, hn::Mul(sign, sin_numerator), hn::Mul(sign, cos_numerator));
    solved_phase = hn::IfThenElse(hn::Gt(solved_phase, pi), hn::Sub(solved_phase, two_pi), solved_phase);
    hn::StoreU(hn::IfThenElse(solvable, solved_phase, phase), df, out.phase + x);
    const auto solved_in = hn::PromoteTo(di, hn::LoadU(du8, out.solved + x));
    hn::StoreU(hn::DemoteTo(du8, hn::IfThenElseZero(hn::RebindMask(di, hn::Not(solvable)), solved_in)), du8,
               out.solved + x);
  }
  if (x < width) {  // the row's tail: the scalar definition
    detail::MotionRow tail = row;
    tail.width = width - x;
    tail.phase += x;
    tail.state += x;
    tail.phase_before += x;
    tail.state_before += x;
    tail.modulation += x;
    tail.modulation_before += x;
    tail.omega += x;
    tail.spread += x;
    rejected += detail::compensateRowReference(tail, i0 + x, i1 + x, i2 + x, i_before + x,
                                               {out.phase + x, out.state + x, out.solved + x, out.factor + x});
  }
  return rejected;
}

uint64_t compensateRow8(const detail::MotionRow& row, const uint8_t* i0, const uint8_t* i1, const uint8_t* i2,
                        const uint8_t* i_before, const detail::MotionRowOutputs& out) {
  return compensateRowImpl(row, i0, i1, i2, i_before, out);
}
uint64_t compensateRow16(const detail::MotionRow& row, const uint16_t* i0, const uint16_t* i1,
                         const uint16_t* i2, const uint16_t* i_before, const detail::MotionRowOutputs& out) {
  return compensateRowImpl(row, i0, i1, i2, i_before, out);
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace fringe::decode::detail {

HWY_EXPORT(accumulateRatesImpl);
HWY_EXPORT(compensateRow8);
HWY_EXPORT(compensateRow16);

void accumulateRates(const float* phase, const float* phase_before, const uint8_t* state,
                     const uint8_t* state_before, int width, float* sum, float* square, float* count) {
  HWY_DYNAMIC_DISPATCH(accumulateRatesImpl)(phase, phase_before, state, state_before, width, sum, square, count);
}
uint64_t compensateRow(const MotionRow& row, const uint8_t* i0, const uint8_t* i1, const uint8_t* i2,
                       const uint8_t* i_before, const MotionRowOutputs& out) {
  return HWY_DYNAMIC_DISPATCH(compensateRow8)(row, i0, i1, i2, i_before, out);
}
uint64_t compensateRow(const MotionRow& row, const uint16_t* i0, const uint16_t* i1, const uint16_t* i2,
                       const uint16_t* i_before, const MotionRowOutputs& out) {
  return HWY_DYNAMIC_DISPATCH(compensateRow16)(row, i0, i1, i2, i_before, out);
}

}  // namespace fringe::decode::detail
#endif  // HWY_ONCE
