// SIMD wrapped-phase kernel, compiled once per Highway target (SSE4, AVX2, AVX-512 on x86;
// NEON on ARM) and dispatched at run time. The math is wrapped_phase_reference.cpp's; only its
// vectorisation lives here.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "wrapped_phase_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

#include "atan2_simd-inl.h"
#include "fringe/decode/types.h"
#include "fringe/decode/wrapped_phase.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

template <typename T>
WrapStats wrapImage(const FrameTriplet<T>& frames, const WrapParams& params,
                    const WrapOutputs& out) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<T, decltype(df)> dt;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));

  const float third8 = params.to_8bit / 3.0f;
  const auto sqrt3 = hn::Set(df, 1.7320508075688772f);
  const auto scale = hn::Set(df, third8);
  const auto zero = hn::Zero(df);
  const auto max8 = hn::Set(df, 255.0f);
  const auto saturation = hn::Set(df, params.saturation_level);
  const auto threshold = hn::Set(df, params.noise_threshold);
  const auto code_saturated = hn::Set(di, pixel_state::kSaturated);
  const auto code_dark = hn::Set(di, pixel_state::kDark);
  auto max_mod = zero;

  WrapStats stats;
  const int width = frames[0].width();
  for (int y = 0; y < frames[0].height(); ++y) {
    const T* HWY_RESTRICT r1 = frames[0].row(y);
    const T* HWY_RESTRICT r2 = frames[1].row(y);
    const T* HWY_RESTRICT r3 = frames[2].row(y);
    float* HWY_RESTRICT phase = out.phase.row(y);
    float* HWY_RESTRICT modulation = out.modulation.row(y);
    uint8_t* HWY_RESTRICT texture = out.texture.row(y);
    uint8_t* HWY_RESTRICT state = out.state.row(y);
    int x = 0;
    for (; x + lanes <= width; x += lanes) {
      const auto i1 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, r1 + x)));
      const auto i2 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, r2 + x)));
      const auto i3 = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(dt, r3 + x)));
      const auto d1 = hn::Mul(sqrt3, hn::Sub(i1, i3));
      const auto d2 = hn::Sub(hn::Sub(hn::Add(i2, i2), i1), i3);
      const auto b = hn::Mul(hn::Sqrt(hn::MulAdd(d1, d1, hn::Mul(d2, d2))), scale);
      const auto a = hn::Mul(hn::Add(hn::Add(i1, i2), i3), scale);
      hn::StoreU(atan2Vec(df, d1, d2), df, phase + x);
      hn::StoreU(b, df, modulation + x);
      const auto lit = hn::Min(hn::Max(hn::Add(a, b), zero), max8);
      hn::StoreU(hn::DemoteTo(du8, hn::NearestInt(lit)), du8, texture + x);
      const auto peak = hn::Max(hn::Max(i1, i2), i3);
      const auto saturated = hn::Ge(peak, saturation);
      const auto dark = hn::AndNot(saturated, hn::Lt(b, threshold));
      auto code = hn::IfThenElseZero(hn::RebindMask(di, dark), code_dark);
      code = hn::IfThenElse(hn::RebindMask(di, saturated), code_saturated, code);
      hn::StoreU(hn::DemoteTo(du8, code), du8, state + x);
      stats.saturated += hn::CountTrue(df, saturated);
      stats.dark += hn::CountTrue(df, dark);
      max_mod = hn::Max(max_mod, b);
    }
    for (; x < width; ++x) {  // tail: the same float math, one pixel at a time
      const float i1 = float(r1[x]);
      const float i2 = float(r2[x]);
      const float i3 = float(r3[x]);
      const float d1 = 1.7320508075688772f * (i1 - i3);
      const float d2 = (i2 + i2 - i1) - i3;
      const float b = std::sqrt(d1 * d1 + d2 * d2) * third8;
      const float a = ((i1 + i2) + i3) * third8;
      phase[x] = detail::atan2Approx(d1, d2);
      modulation[x] = b;
      texture[x] = uint8_t(std::lrint(std::min(std::max(a + b, 0.0f), 255.0f)));
      const float peak = std::max(std::max(i1, i2), i3);
      uint8_t code = 0;
      if (peak >= params.saturation_level) {
        code = pixel_state::kSaturated;
        ++stats.saturated;
      } else if (b < params.noise_threshold) {
        code = pixel_state::kDark;
        ++stats.dark;
      }
      state[x] = code;
      stats.max_modulation = std::max(stats.max_modulation, b);
    }
  }
  stats.max_modulation = std::max(stats.max_modulation, hn::GetLane(hn::MaxOfLanes(df, max_mod)));
  return stats;
}

WrapStats wrapImage8(const FrameTriplet<uint8_t>& frames, const WrapParams& params,
                     const WrapOutputs& out) {
  return wrapImage(frames, params, out);
}

WrapStats wrapImage16(const FrameTriplet<uint16_t>& frames, const WrapParams& params,
                      const WrapOutputs& out) {
  return wrapImage(frames, params, out);
}

const char* compiledTargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

#include "fringe/decode/simd.h"

namespace fringe::decode {

HWY_EXPORT(wrapImage8);
HWY_EXPORT(wrapImage16);
HWY_EXPORT(compiledTargetName);

namespace {

std::string friendlyName(const char* highway_name) {
  std::string name(highway_name);
  if (name == "AVX3") return "avx512";
  if (name == "AVX3_DL") return "avx512-dl";
  if (name == "AVX3_ZEN4") return "avx512-zen4";
  if (name == "EMU128" || name == "SCALAR") return "scalar";
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return name;
}

int64_t& selectedTarget() {
  static int64_t target = 0;  // 0: every supported target, best chosen
  return target;
}

void applyEnvironmentOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (const char* env = std::getenv("FRINGE_SIMD")) {
      const Status status = selectSimdTarget(env);
      if (!status.isOk()) {
        std::fprintf(stderr, "fringe: ignoring FRINGE_SIMD: %s\n", status.message().c_str());
      }
    }
  });
}

}  // namespace

std::vector<std::string> availableSimdTargets() {
  const int64_t selected = selectedTarget();
  hwy::SetSupportedTargetsForTest(0);
  std::vector<std::string> names;
  for (const int64_t target : hwy::SupportedAndGeneratedTargets()) {
    names.push_back(friendlyName(hwy::TargetName(target)));
  }
  hwy::SetSupportedTargetsForTest(selected);
  return names;
}

std::string activeSimdTarget() {
  applyEnvironmentOnce();
  return friendlyName(HWY_DYNAMIC_DISPATCH(compiledTargetName)());
}

Status selectSimdTarget(std::string_view name) {
  if (name == "auto") {
    selectedTarget() = 0;
    hwy::SetSupportedTargetsForTest(0);
    return Status::ok();
  }
  hwy::SetSupportedTargetsForTest(0);
  std::string known;
  for (const int64_t target : hwy::SupportedAndGeneratedTargets()) {
    const std::string friendly = friendlyName(hwy::TargetName(target));
    if (friendly == name) {
      selectedTarget() = target;
      hwy::SetSupportedTargetsForTest(target);
      return Status::ok();
    }
    known += (known.empty() ? "" : ", ") + friendly;
  }
  hwy::SetSupportedTargetsForTest(selectedTarget());
  return invalidArgument("SIMD target '" + std::string(name) + "' is not available here (available: " +
                         known + ", auto)");
}

WrapStats wrapPhase(const FrameTriplet<uint8_t>& frames, const WrapParams& params,
                    const WrapOutputs& out) {
  applyEnvironmentOnce();
  return HWY_DYNAMIC_DISPATCH(wrapImage8)(frames, params, out);
}

WrapStats wrapPhase(const FrameTriplet<uint16_t>& frames, const WrapParams& params,
                    const WrapOutputs& out) {
  applyEnvironmentOnce();
  return HWY_DYNAMIC_DISPATCH(wrapImage16)(frames, params, out);
}

}  // namespace fringe::decode
#endif  // HWY_ONCE
