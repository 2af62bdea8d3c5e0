// The float atan2 approximation (atan2_approx.h) as a Highway vector function, for the SIMD
// kernels of every target: included after hwy/highway.h in a file compiled per target
// (foreach_target), so it carries Highway's per-target include guard.
#if defined(FRINGE_DECODE_ATAN2_SIMD_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FRINGE_DECODE_ATAN2_SIMD_INL_H_
#undef FRINGE_DECODE_ATAN2_SIMD_INL_H_
#else
#define FRINGE_DECODE_ATAN2_SIMD_INL_H_
#endif

#include <hwy/highway.h>

#include "atan2_approx.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

template <class DF, class V>
HWY_INLINE V atan2Vec(DF df, V y, V x) {
  const V ax = hn::Abs(x);
  const V ay = hn::Abs(y);
  const V hi = hn::Max(ax, ay);
  const V lo = hn::Min(ax, ay);
  const V t = hn::Div(lo, hn::Max(hi, hn::Set(df, 1e-30f)));
  const V t2 = hn::Mul(t, t);
  V p = hn::Set(df, detail::kAtanC5);
  p = hn::MulAdd(p, t2, hn::Set(df, detail::kAtanC4));
  p = hn::MulAdd(p, t2, hn::Set(df, detail::kAtanC3));
  p = hn::MulAdd(p, t2, hn::Set(df, detail::kAtanC2));
  p = hn::MulAdd(p, t2, hn::Set(df, detail::kAtanC1));
  p = hn::MulAdd(p, t2, hn::Set(df, detail::kAtanC0));
  V a = hn::Mul(p, t);
  a = hn::IfThenElse(hn::Gt(ay, ax), hn::Sub(hn::Set(df, detail::kHalfPi), a), a);
  a = hn::IfThenElse(hn::Lt(x, hn::Zero(df)), hn::Sub(hn::Set(df, detail::kPi), a), a);
  a = hn::IfThenElse(hn::Lt(y, hn::Zero(df)), hn::Neg(a), a);
  return a;
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#endif  // FRINGE_DECODE_ATAN2_SIMD_INL_H_
