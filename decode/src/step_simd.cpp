// SIMD path of the depth-step test per row, per Highway target; the definition is
// findStepsReference (step_kernels.h, step_kernels.cpp). The same float operations in the same
// order (no fused multiply-add), so both give the same flags.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "step_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include "fringe/decode/types.h"
#include "step_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The step i -> n with the phase one further either side (before / after: those pixels are
// unwrapped); lanes where i or n is not unwrapped are masked by the caller.
template <class DF, class V, class M>
HWY_INLINE M stepSuspectVec(DF df, V ui, V un, V bi, V bn, V ai, V an, M before, V u_before, M after, V u_after) {
  const V one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const M brightness =
      hn::Gt(hn::Max(ai, an), hn::Mul(hn::Set(df, detail::kStepBrightnessJump), hn::Max(hn::Min(ai, an), one)));
  const M amplitude =
      hn::Gt(hn::Max(bi, bn), hn::Mul(hn::Set(df, detail::kStepAmplitudeJump), hn::Max(hn::Min(bi, bn), half)));
  const V step = hn::Sub(un, ui);
  const V from_before = hn::Sub(ui, u_before), from_after = hn::Sub(u_after, un);
  const V both = hn::Mul(half, hn::Add(from_before, from_after));
  const V expected =
      hn::IfThenElse(hn::And(before, after), both, hn::IfThenElse(before, from_before, from_after));
  const M neither = hn::Not(hn::Or(before, after));
  const M lone = hn::And(neither, hn::Gt(hn::Abs(step), hn::Set(df, detail::kStepLargest)));
  const M slope =
      hn::AndNot(neither, hn::Gt(hn::Abs(hn::Sub(step, expected)), hn::Set(df, detail::kStepSlopeChange)));
  return hn::Or(hn::Or(brightness, amplitude), hn::Or(lone, slope));
}

int findStepsImpl(const detail::StepRow& row, uint8_t* HWY_RESTRICT suspect) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));
  const int w = row.width;
  const auto unwrapped = hn::Set(di, pixel_state::kUnwrapped);
  const auto one_i = hn::Set(di, 1), two_i = hn::Set(di, 2);
  auto isUnwrapped = [&](const uint8_t* p) {
    return hn::RebindMask(df, hn::Eq(hn::PromoteTo(di, hn::LoadU(du8, p)), unwrapped));
  };
  auto grey = [&](const uint8_t* p) { return hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(du8, p))); };
  const bool below = row.state_below != nullptr;
  const bool above = row.state_above != nullptr, two_below = row.state_two_below != nullptr;
  // Vectors cover x in [1, end): x - 1 and x + lanes + 1 stay inside the row.
  const int vectors = w - lanes - 3 >= 0 ? (w - lanes - 3) / lanes + 1 : 0;
  if (vectors == 0) return detail::findStepsReference(row, 0, w, suspect);
  const int end = 1 + vectors * lanes;
  int found = detail::findStepsReference(row, 0, 1, suspect);
  for (int x = 1; x < end; x += lanes) {
    const auto here = isUnwrapped(row.state + x);
    if (hn::AllFalse(df, here)) {
      hn::StoreU(hn::Zero(du8), du8, suspect + x);
      continue;
    }
    const auto ui = hn::LoadU(df, row.u + x), bi = hn::LoadU(df, row.b + x);
    const auto ai = hn::Sub(grey(row.texture + x), bi);
    // Along x: x -> x + 1.
    const auto right = isUnwrapped(row.state + x + 1);
    const auto b_right = hn::LoadU(df, row.b + x + 1);
    const auto along_x =
        hn::And(hn::And(here, right),
                stepSuspectVec(df, ui, hn::LoadU(df, row.u + x + 1), bi, b_right, ai,
                               hn::Sub(grey(row.texture + x + 1), b_right), isUnwrapped(row.state + x - 1),
                               hn::LoadU(df, row.u + x - 1), isUnwrapped(row.state + x + 2),
                               hn::LoadU(df, row.u + x + 2)));
    auto flags = hn::IfThenElseZero(hn::RebindMask(di, along_x), one_i);
    if (below) {  // along y: (x, y) -> (x, y + 1)
      const auto down = isUnwrapped(row.state_below + x);
      const auto b_down = hn::LoadU(df, row.b_below + x);
      const auto no = hn::RebindMask(df, hn::Eq(one_i, hn::Zero(di)));  // all false
      const auto up_ok = above ? isUnwrapped(row.state_above + x) : no;
      const auto further_ok = two_below ? isUnwrapped(row.state_two_below + x) : no;
      const auto zero = hn::Zero(df);
      const auto along_y = hn::And(
          hn::And(here, down),
          stepSuspectVec(df, ui, hn::LoadU(df, row.u_below + x), bi, b_down, ai,
                         hn::Sub(grey(row.texture_below + x), b_down), up_ok,
                         above ? hn::LoadU(df, row.u_above + x) : zero, further_ok,
                         two_below ? hn::LoadU(df, row.u_two_below + x) : zero));
      flags = hn::Or(flags, hn::IfThenElseZero(hn::RebindMask(di, along_y), two_i));
    }
    hn::StoreU(hn::DemoteTo(du8, flags), du8, suspect + x);
    found += int(hn::CountTrue(di, hn::Ne(flags, hn::Zero(di))));
  }
  return found + detail::findStepsReference(row, end, w, suspect);
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace fringe::decode::detail {

HWY_EXPORT(findStepsImpl);

int findSteps(const StepRow& row, uint8_t* suspect) { return HWY_DYNAMIC_DISPATCH(findStepsImpl)(row, suspect); }

}  // namespace fringe::decode::detail
#endif  // HWY_ONCE
