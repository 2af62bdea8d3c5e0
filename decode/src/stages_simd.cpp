// SIMD versions of the per-pixel passes after the wrapped phase: quality ranking and the seed
// depth model with point packing. Compiled per Highway target like wrapped_phase_simd.cpp; the
// definitions are quality.cpp's and depth.cpp's reference functions.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stages_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/depth.h"
#include "fringe/decode/quality.h"
#include "cloud_packing.h"
#include "quality_math.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// wrapToPi for a difference of two wrapped phases: subtract the nearest whole turn. Equal to
// the reference's compare-and-step except at exactly +-pi, where either answer is +-pi.
template <class D, class V>
HWY_INLINE V wrapVec(D d, V x) {
  const V turns = hn::Round(hn::Mul(x, hn::Set(d, float(1.0 / (2.0 * std::numbers::pi)))));
  return hn::NegMulAdd(turns, hn::Set(d, detail::kTwoPi), x);
}

int rankImage(ImageView<const float> phase, ImageView<const float> modulation,
              ImageView<uint8_t> state) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));
  const int width = phase.width();
  const int height = phase.height();
  const auto valid_limit = hn::Set(di, int32_t(pixel_state::kMaxBadness) + 1);
  const auto missing = hn::Set(df, detail::kMissingNeighbourCost);
  const auto noise = hn::Set(df, detail::kNoiseCost);
  const auto tiny = hn::Set(df, 1e-3f);
  const auto steps = hn::Set(df, kBadnessStepsPerRadian);
  const auto max_badness = hn::Set(df, float(pixel_state::kMaxBadness));
  const auto none = hn::Set(di, 255);
  int best = 256;
  int best_index = -1;
  for (int y = 0; y < height; ++y) {
    const float* HWY_RESTRICT w = phase.row(y);
    const float* HWY_RESTRICT b = modulation.row(y);
    uint8_t* s = state.row(y);
    const bool inner = y > 0 && y + 1 < height;
    const float* wu = y > 0 ? phase.row(y - 1) : nullptr;
    const float* wd = y + 1 < height ? phase.row(y + 1) : nullptr;
    const uint8_t* su = y > 0 ? state.row(y - 1) : nullptr;
    const uint8_t* sd = y + 1 < height ? state.row(y + 1) : nullptr;
    int row_min = 256;
    auto scalarAt = [&](int x) {
      if (!detail::isValid(s[x])) return;
      s[x] = detail::badnessAt(w, wu, wd, s, su, sd, b[x], x, width);
      row_min = std::min(row_min, int(s[x]));
    };
    int x = 0;
    if (inner) {
      scalarAt(0);
      x = 1;
      auto vmin = none;
      // Each vector's badness is stored one iteration late: the next vector reads its left
      // neighbours' states, and a load overlapping a just-issued store stalls store-to-load
      // forwarding. Only validity (<= kMaxBadness) is read there, which ranking keeps.
      auto pending = hn::Zero(du8);
      int pending_x = -1;
      auto flush = [&] {
        if (pending_x >= 0) hn::StoreU(pending, du8, s + pending_x);
        pending_x = -1;
      };
      for (; x + lanes <= width - 1; x += lanes) {
        const auto sc = hn::PromoteTo(di, hn::LoadU(du8, s + x));
        const auto vc = hn::Lt(sc, valid_limit);
        if (hn::AllFalse(di, vc)) continue;
        const auto vh = hn::And(hn::Lt(hn::PromoteTo(di, hn::LoadU(du8, s + x - 1)), valid_limit),
                                hn::Lt(hn::PromoteTo(di, hn::LoadU(du8, s + x + 1)), valid_limit));
        const auto vv = hn::And(hn::Lt(hn::PromoteTo(di, hn::LoadU(du8, su + x)), valid_limit),
                                hn::Lt(hn::PromoteTo(di, hn::LoadU(du8, sd + x)), valid_limit));
        const auto w0 = hn::LoadU(df, w + x);
        const auto h = hn::Abs(hn::Sub(wrapVec(df, hn::Sub(hn::LoadU(df, w + x - 1), w0)),
                                       wrapVec(df, hn::Sub(w0, hn::LoadU(df, w + x + 1)))));
        const auto v = hn::Abs(hn::Sub(wrapVec(df, hn::Sub(hn::LoadU(df, wu + x), w0)),
                                       wrapVec(df, hn::Sub(w0, hn::LoadU(df, wd + x)))));
        // An approximate reciprocal (12+ bits) is plenty for a cost quantised at 1/64 rad.
        auto cost = hn::Mul(noise, hn::ApproximateReciprocal(hn::Max(hn::LoadU(df, b + x), tiny)));
        cost = hn::Add(cost, hn::IfThenElse(hn::RebindMask(df, vh), h, missing));
        cost = hn::Add(cost, hn::IfThenElse(hn::RebindMask(df, vv), v, missing));
        const auto q = hn::ConvertTo(di, hn::Min(hn::Mul(cost, steps), max_badness));
        const auto result = hn::DemoteTo(du8, hn::IfThenElse(vc, q, sc));
        flush();
        pending = result;
        pending_x = x;
        vmin = hn::Min(vmin, hn::IfThenElse(vc, q, none));
      }
      flush();
      row_min = std::min(row_min, int(hn::GetLane(hn::MinOfLanes(di, vmin))));
    }
    for (; x < width; ++x) scalarAt(x);
    if (row_min < best) {
      best = row_min;
      for (int i = 0; i < width; ++i) {
        if (s[i] == row_min) {
          best_index = y * width + i;
          break;
        }
      }
    }
  }
  return best_index;
}

std::size_t depthAndCloud(ImageView<float> unwrapped, ImageView<const uint8_t> state,
                          ImageView<const uint8_t> texture, const uint8_t* rgb,
                          const SeedDepthModel& model, ImageView<float> depth, CloudPoint* cloud) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));
  const int width = unwrapped.width();
  const int height = unwrapped.height();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const detail::SeedPlane plane_model(model, width, height);
  const float zscale = plane_model.zscale;
  const float per_radian = plane_model.per_radian;
  const auto vnan = hn::Set(df, nan);
  const auto unwrapped_code = hn::Set(di, pixel_state::kUnwrapped);
  // Points are packed in registers when a whole vector of pixels is unwrapped and the colour is
  // grey (the common case): four planes (x, y, z, colour bits) interleaved into CloudPoints.
  static_assert(sizeof(CloudPoint) == 4 * sizeof(float), "CloudPoint is four 32-bit fields");
  const hn::Rebind<uint32_t, decltype(df)> du32;
  const auto grey_to_rgb0 = hn::Set(du32, 0x00010101u);  // r = g = b = grey, pad = 0
  const auto half_w = hn::Set(df, 0.5f * float(width));
  std::size_t count = 0;
  for (int y = 0; y < height; ++y) {
    float* HWY_RESTRICT u = unwrapped.row(y);
    const uint8_t* HWY_RESTRICT s = state.row(y);
    float* HWY_RESTRICT d = depth.row(y);
    const uint8_t* HWY_RESTRICT t = texture.row(y);
    const uint8_t* colour = rgb ? rgb + std::size_t(y) * std::size_t(width) * 3 : nullptr;
    const float a = plane_model.a(y);
    const float c = plane_model.c();
    const auto py = hn::Set(df, 0.5f * float(height) - float(y));
    int x = 0;
    for (; x + lanes <= width; x += lanes) {
      const auto ok = hn::RebindMask(df, hn::Eq(hn::PromoteTo(di, hn::LoadU(du8, s + x)), unwrapped_code));
      const auto xs = hn::Iota(df, float(x));
      const auto plane = hn::MulAdd(xs, hn::Set(df, c), hn::Set(df, a));
      const auto uv = hn::LoadU(df, u + x);
      const auto z = hn::Mul(hn::Sub(hn::Mul(uv, hn::Set(df, per_radian)), plane), hn::Set(df, zscale));
      hn::StoreU(hn::IfThenElse(ok, z, vnan), df, d + x);
      if (hn::AllTrue(df, ok)) {
        if (!colour) {
          const auto grey = hn::Mul(hn::PromoteTo(du32, hn::LoadU(du8, t + x)), grey_to_rgb0);
          hn::StoreInterleaved4(hn::Sub(xs, half_w), py, z, hn::BitCast(df, grey), df,
                                reinterpret_cast<float*>(cloud + count));
          count += std::size_t(lanes);
        } else {
          count = detail::packRange(s, d, t, colour, width, height, y, x, x + lanes, cloud, count);
        }
        continue;
      }
      hn::BlendedStore(vnan, hn::Not(ok), df, u + x);
      count = detail::packRange(s, d, t, colour, width, height, y, x, x + lanes, cloud, count);
    }
    const int tail = x;
    for (; x < width; ++x) {
      if (s[x] != pixel_state::kUnwrapped) {
        d[x] = nan;
        u[x] = nan;
        continue;
      }
      d[x] = (u[x] * per_radian - (a + c * float(x))) * zscale;
    }
    count = detail::packRange(s, d, t, colour, width, height, y, tail, width, cloud, count);
  }
  return count;
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace fringe::decode {

HWY_EXPORT(rankImage);
HWY_EXPORT(depthAndCloud);

int rankPixelQuality(ImageView<const float> phase, ImageView<const float> modulation,
                     ImageView<uint8_t> state) {
  return HWY_DYNAMIC_DISPATCH(rankImage)(phase, modulation, state);
}

std::size_t computeSeedDepth(ImageView<float> unwrapped, ImageView<const uint8_t> state,
                             ImageView<const uint8_t> texture, const uint8_t* rgb,
                             const SeedDepthModel& model, ImageView<float> depth,
                             CloudPoint* cloud) {
  return HWY_DYNAMIC_DISPATCH(depthAndCloud)(unwrapped, state, texture, rgb, model, depth, cloud);
}

}  // namespace fringe::decode
#endif  // HWY_ONCE
