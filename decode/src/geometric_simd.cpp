// SIMD geometric-constraint depth passes, per Highway target; the definitions are
// geometricDepthReference and depthFromCoordinatesReference in geometric_depth.cpp.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "geometric_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
// Highway must come after foreach_target.
#include <hwy/highway.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/geometric_depth.h"
#include "fringe/decode/types.h"
#include "geometric_pixel.h"

HWY_BEFORE_NAMESPACE();
namespace fringe::decode {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// One pass for both entries into the table: from the wrapped phase (geometricDepth: t is the
// phase's fraction of a fringe past the base, the coordinate follows from it) or from an
// absolute coordinate (depthFromCoordinates: t = u / P - base, which must lie in the window).
template <bool kFromCoordinate>
GeometricDepthStats depthPass(const GeometricDepthTable& table, ImageView<const float> input,
                              ImageView<const float> modulation, ImageView<const uint8_t> texture,
                              const GeometricDepthOutputs& out, int first_row, int last_row) {
  const hn::ScalableTag<float> df;
  const hn::Rebind<int32_t, decltype(df)> di;
  const hn::Rebind<uint32_t, decltype(df)> du32;
  const hn::Rebind<uint8_t, decltype(df)> du8;
  const int lanes = int(hn::Lanes(df));
  const int width = table.width;
  const bool write_coordinate = !out.coordinate.empty();
  const auto vnan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  const auto zero_i = hn::Zero(di);
  const auto inv_two_pi = hn::Set(df, float(1.0 / (2.0 * std::numbers::pi)));
  const auto period = hn::Set(df, table.period);
  const auto inverse_period = hn::Set(df, 1.0f / table.period);
  const auto z_min = hn::Set(df, table.z_min), z_max = hn::Set(df, table.z_max);
  const auto u_min = hn::Set(df, table.coordinate_min), u_max = hn::Set(df, table.coordinate_max);
  const auto t_min = hn::Set(df, -1e-3f), t_max = hn::Set(df, 1.001f);
  const auto one = hn::Set(df, 1.0f);
  const auto per_grey = hn::Set(df, 1.0f / 127.5f);
  const auto unwrapped_code = hn::Set(di, pixel_state::kUnwrapped);
  const auto removed_code = hn::Set(di, pixel_state::kRemoved);
  const auto grey_to_rgb0 = hn::Set(du32, 0x00010101u);  // r = g = b = grey, pad = 0
  static_assert(sizeof(CloudPoint) == 4 * sizeof(float), "CloudPoint is four 32-bit fields");
  GeometricDepthStats stats;
  for (int y = first_row; y < last_row; ++y) {
    const float* in = input.row(y);  // not restrict: out.coordinate may be the input
    const float* HWY_RESTRICT mod = modulation.row(y);
    const uint8_t* HWY_RESTRICT tex = texture.row(y);
    const float* HWY_RESTRICT g = table.base.row(y);
    const float* HWY_RESTRICT k0 = table.c0.row(y);
    const float* HWY_RESTRICT k1 = table.c1.row(y);
    const float* HWY_RESTRICT k2 = table.c2.row(y);
    const float* HWY_RESTRICT k3 = table.c3.row(y);
    const float* HWY_RESTRICT rx = table.ray_x.row(y);
    const float* HWY_RESTRICT ry = table.ray_y.row(y);
    uint8_t* HWY_RESTRICT st = out.state.row(y);
    float* HWY_RESTRICT oz = out.depth.row(y);
    float* ou = write_coordinate ? out.coordinate.row(y) : nullptr;
    float* HWY_RESTRICT ox = out.x.row(y);
    float* HWY_RESTRICT oy = out.y.row(y);
    float* HWY_RESTRICT oc = out.confidence.row(y);
    int x = 0;
    for (; x + lanes <= width; x += lanes) {
      const auto state_in = hn::PromoteTo(di, hn::LoadU(du8, st + x));
      const auto has_input = hn::RebindMask(df, hn::Eq(state_in, zero_i));
      if (hn::AllFalse(df, has_input)) {
        hn::StoreU(vnan, df, oz + x);
        if (write_coordinate) hn::StoreU(vnan, df, ou + x);
        hn::StoreU(vnan, df, ox + x);
        hn::StoreU(vnan, df, oy + x);
        hn::StoreU(hn::Zero(df), df, oc + x);
        continue;
      }
      const auto base = hn::LoadU(df, g + x);
      hn::Vec<decltype(df)> t, coordinate;
      hn::Mask<decltype(df)> in_window;
      if constexpr (kFromCoordinate) {
        coordinate = hn::LoadU(df, in + x);
        t = hn::MulSub(coordinate, inverse_period, base);
        in_window = hn::And(hn::Ge(t, t_min), hn::Le(t, t_max));  // NaN fails: no depth
      } else {
        const auto v = hn::NegMulAdd(hn::LoadU(df, in + x), inv_two_pi, hn::Neg(base));
        t = hn::Sub(v, hn::Floor(v));
        coordinate = hn::Mul(hn::Add(base, t), period);
        in_window = hn::And(hn::Ge(coordinate, u_min), hn::Le(coordinate, u_max));
      }
      auto inverse = hn::MulAdd(hn::LoadU(df, k3 + x), t, hn::LoadU(df, k2 + x));
      inverse = hn::MulAdd(inverse, t, hn::LoadU(df, k1 + x));
      inverse = hn::MulAdd(inverse, t, hn::LoadU(df, k0 + x));
      const auto depth = hn::Div(one, inverse);
      // NaN coefficients fail every comparison, so such pixels are rejected here too.
      const auto valid =
          hn::And(hn::And(has_input, in_window), hn::And(hn::Ge(depth, z_min), hn::Le(depth, z_max)));
      const auto z = hn::IfThenElse(valid, depth, vnan);
      const auto px = hn::Mul(z, hn::LoadU(df, rx + x));
      const auto py = hn::Mul(z, hn::LoadU(df, ry + x));
      hn::StoreU(z, df, oz + x);
      if (write_coordinate) hn::StoreU(hn::IfThenElse(valid, coordinate, vnan), df, ou + x);
      hn::StoreU(px, df, ox + x);
      hn::StoreU(py, df, oy + x);
      hn::StoreU(hn::IfThenElseZero(valid, hn::Min(hn::Mul(hn::LoadU(df, mod + x), per_grey), one)),
                 df, oc + x);
      const auto valid_i = hn::RebindMask(di, valid);
      const auto state_out =
          hn::IfThenElse(valid_i, unwrapped_code,
                         hn::IfThenElse(hn::RebindMask(di, has_input), removed_code, state_in));
      hn::StoreU(hn::DemoteTo(du8, state_out), du8, st + x);
      stats.rejected += hn::CountTrue(df, hn::AndNot(valid, has_input));
      if (hn::AllTrue(df, valid)) {
        const auto grey = hn::Mul(hn::PromoteTo(du32, hn::LoadU(du8, tex + x)), grey_to_rgb0);
        hn::StoreInterleaved4(px, py, z, hn::BitCast(df, grey), df,
                              reinterpret_cast<float*>(out.cloud + stats.points));
        stats.points += std::size_t(lanes);
        continue;
      }
      for (int i = x; i < x + lanes; ++i) {
        if (st[i] != pixel_state::kUnwrapped) continue;
        CloudPoint& p = out.cloud[stats.points++];
        p.x = ox[i];
        p.y = oy[i];
        p.z = oz[i];
        p.r = p.g = p.b = tex[i];
        p.pad = 0;
      }
    }
    // The row's tail: the scalar definition, one pixel at a time.
    for (; x < width; ++x) detail::depthPixel<kFromCoordinate>(table, x, y, input, modulation, texture, out, stats);
  }
  return stats;
}

GeometricDepthStats geometricPass(const GeometricDepthTable& table, ImageView<const float> phase,
                                  ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                  const GeometricDepthOutputs& out, int first_row, int last_row) {
  return depthPass<false>(table, phase, modulation, texture, out, first_row, last_row);
}

GeometricDepthStats coordinatePass(const GeometricDepthTable& table, ImageView<const float> coordinate,
                                   ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                   const GeometricDepthOutputs& out, int first_row, int last_row) {
  return depthPass<true>(table, coordinate, modulation, texture, out, first_row, last_row);
}

}  // namespace HWY_NAMESPACE
}  // namespace fringe::decode
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace fringe::decode {

HWY_EXPORT(geometricPass);
HWY_EXPORT(coordinatePass);

GeometricDepthStats geometricDepth(const GeometricDepthTable& table, ImageView<const float> phase,
                                   ImageView<const float> modulation,
                                   ImageView<const uint8_t> texture,
                                   const GeometricDepthOutputs& out) {
  return HWY_DYNAMIC_DISPATCH(geometricPass)(table, phase, modulation, texture, out, 0, table.height);
}

GeometricDepthStats geometricDepthRows(const GeometricDepthTable& table, ImageView<const float> phase,
                                       ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                       const GeometricDepthOutputs& out, int first_row, int last_row) {
  return HWY_DYNAMIC_DISPATCH(geometricPass)(table, phase, modulation, texture, out, first_row, last_row);
}

GeometricDepthStats depthFromCoordinates(const GeometricDepthTable& table, ImageView<const float> coordinate,
                                         ImageView<const float> modulation,
                                         ImageView<const uint8_t> texture,
                                         const GeometricDepthOutputs& out) {
  return HWY_DYNAMIC_DISPATCH(coordinatePass)(table, coordinate, modulation, texture, out, 0, table.height);
}

GeometricDepthStats depthFromCoordinatesRows(const GeometricDepthTable& table, ImageView<const float> coordinate,
                                             ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                             const GeometricDepthOutputs& out, int first_row, int last_row) {
  return HWY_DYNAMIC_DISPATCH(coordinatePass)(table, coordinate, modulation, texture, out, first_row, last_row);
}

}  // namespace fringe::decode
#endif  // HWY_ONCE
