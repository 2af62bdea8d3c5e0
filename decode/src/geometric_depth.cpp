// Geometric-constraint depth: the per-pixel table and the scalar definition of the pass; see
// geometric_depth.h. The SIMD pass is in geometric_simd.cpp.
#include "fringe/decode/geometric_depth.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "fringe/decode/types.h"
#include "geometric_pixel.h"

namespace fringe::decode {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kNodes = 4;

double chebyshevNode(int j) {
  return 0.5 - 0.5 * std::cos((2.0 * j + 1.0) * std::numbers::pi / (2.0 * kNodes));
}

}  // namespace

Result<GeometricDepthTable> buildGeometricDepthTable(const Triangulator& triangulator,
                                                     double period, int extent, double z_min,
                                                     double z_max) {
  if (!triangulator.prepared())
    return invalidArgument("geometric depth table needs a prepared triangulator");
  if (!(period >= 3.0) || !(z_min > 0.0) || !(z_max > z_min)) {
    return invalidArgument("geometric depth table: period >= 3 px and 0 < z-min < z-max needed");
  }
  const LensModel& camera = triangulator.rig().camera;
  GeometricDepthTable table;
  const int w = camera.width, h = camera.height;
  table.width = w;
  table.height = h;
  table.period = float(period);
  table.coordinate_max = float(extent) - 0.5f;
  table.z_min = float(z_min);
  table.z_max = float(z_max);
  for (Image<float>* image :
       {&table.base, &table.c0, &table.c1, &table.c2, &table.c3, &table.ray_x, &table.ray_y}) {
    image->reset(w, h);
  }
  // Interpolating cubic through fixed nodes: coefficients = V^-1 * values, V the same for
  // every pixel.
  Eigen::Matrix4d vandermonde;
  for (int j = 0; j < kNodes; ++j) {
    const double t = chebyshevNode(j);
    vandermonde.row(j) << 1.0, t, t * t, t * t * t;
  }
  const Eigen::Matrix4d solve = vandermonde.inverse();
  double worst = 0.0, window_end = std::numeric_limits<double>::infinity();
  uint64_t usable = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      table.ray_x.at(x, y) = triangulator.rayX(x, y);
      table.ray_y.at(x, y) = triangulator.rayY(x, y);
      const double u0 = triangulator.coordinateAtDepth(x, y, z_min);
      const double u1 = triangulator.coordinateAtDepth(x, y, z_min * 1.01);
      const double base = u1 >= u0 ? u0 : u0 - period;
      table.base.at(x, y) = float(base / period);
      Eigen::Vector4d inverse_depth;
      bool ok = std::isfinite(u0) && std::isfinite(u1);
      for (int j = 0; j < kNodes && ok; ++j) {
        const float z = triangulator.depthAt(x, y, float(base + period * chebyshevNode(j)));
        ok = std::isfinite(z) && z > 0.0f;
        inverse_depth[j] = 1.0 / double(z);
      }
      const Eigen::Vector4d c =
          ok ? Eigen::Vector4d(solve * inverse_depth) : Eigen::Vector4d::Constant(kNaN);
      table.c0.at(x, y) = float(c[0]);
      table.c1.at(x, y) = float(c[1]);
      table.c2.at(x, y) = float(c[2]);
      table.c3.at(x, y) = float(c[3]);
      usable += ok;
      if (!ok || x % 8 != 0 || y % 8 != 0) continue;
      // Fit against the exact triangulation between the nodes, where it is used.
      for (int k = 0; k <= 16; ++k) {
        const double t = k / 16.0;
        const double exact = triangulator.depthAt(x, y, float(base + period * t));
        if (k == 16 && u1 >= u0) window_end = std::min(window_end, exact);
        if (k == 0 && u1 < u0) window_end = std::min(window_end, exact);
        if (!(exact >= z_min && exact <= z_max)) continue;
        const double fitted = 1.0 / (c[0] + t * (c[1] + t * (c[2] + t * c[3])));
        worst = std::max(worst, std::fabs(fitted - exact));
      }
    }
  }
  if (usable == 0)
    return invalidArgument(
        "no camera ray meets the projector's fringes inside the working depth range");
  table.max_fit_error_mm = worst;
  table.max_depth = window_end;
  return table;
}

GeometricDepthStats geometricDepthReference(const GeometricDepthTable& table, ImageView<const float> phase,
                                            ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                            const GeometricDepthOutputs& out) {
  GeometricDepthStats stats;
  for (int y = 0; y < table.height; ++y) {
    for (int x = 0; x < table.width; ++x) detail::depthPixel<false>(table, x, y, phase, modulation, texture, out, stats);
  }
  return stats;
}

GeometricDepthStats depthFromCoordinatesReference(const GeometricDepthTable& table,
                                                  ImageView<const float> coordinate,
                                                  ImageView<const float> modulation,
                                                  ImageView<const uint8_t> texture,
                                                  const GeometricDepthOutputs& out) {
  GeometricDepthStats stats;
  for (int y = 0; y < table.height; ++y) {
    for (int x = 0; x < table.width; ++x) detail::depthPixel<true>(table, x, y, coordinate, modulation, texture, out, stats);
  }
  return stats;
}

}  // namespace fringe::decode
