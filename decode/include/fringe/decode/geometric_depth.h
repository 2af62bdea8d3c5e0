// Video-rate metric depth for the geometric-constraint method (An, Hyun & Zhang 2016): one
// pass from wrapped phase to depth, points and confidence, with no per-pixel iteration.
//
// Inside the working window a pixel's projector coordinate u lies in one fringe interval
// [u_base, u_base + P): u_base is where the ray meets depth z_min (moved back one period when
// u falls with depth). So with t = fract(-phase / 2 pi - u_base / P), u = u_base + P t: the
// fringe order comes for free. Along the ray 1/Z is a smooth function of u (linear-fractional
// for a distortion-free projector), fitted once per calibration by a cubic in t through the
// exact ray-surface triangulation (triangulation.h, projector distortion included) at four
// Chebyshev nodes; the fit error is measured while building and reported.
//
//   inputs   wrapped phase, fringe amplitude, texture, state (0 = has fringes)
//   outputs  coordinate u, Z, X, Y (mm, camera frame; NaN = none), confidence, state
//            (kUnwrapped where depth exists, kRemoved where it fell outside the pattern or
//            [z_min, z_max]), and the packed point cloud
// geometricDepthReference is the scalar definition; geometricDepth the SIMD path (the same
// arithmetic per pixel up to fused multiply-add rounding). Neither allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/depth.h"
#include "fringe/decode/triangulation.h"

namespace fringe::decode {

struct GeometricDepthTable {
  int width = 0, height = 0;
  float period = 0.0f;
  float coordinate_min = -0.5f, coordinate_max = 0.0f;  // the pattern's extent, pixel edges
  float z_min = 0.0f, z_max = 0.0f;
  Image<float> base;              // u_base / P
  Image<float> c0, c1, c2, c3;    // 1/Z = c0 + t (c1 + t (c2 + t c3)), 1/mm; NaN: no depth
  Image<float> ray_x, ray_y;      // undistorted normalised camera ray: X = Z ray_x
  double max_fit_error_mm = 0.0;  // worst |Z_fit - Z_exact| inside [z_min, z_max] at checks
  double max_depth = 0.0;         // smallest depth at t = 1 over the image: the window's end
};

// Builds the table for a prepared triangulator. Fails when the window leaves no pixel a depth.
Result<GeometricDepthTable> buildGeometricDepthTable(const Triangulator& triangulator,
                                                     double period, int extent, double z_min,
                                                     double z_max);

struct GeometricDepthOutputs {
  ImageView<float> coordinate, depth, x, y, confidence;
  ImageView<uint8_t> state;  // in: 0 where the pixel has fringes; out: as above
  CloudPoint* cloud;         // room for every pixel
};

struct GeometricDepthStats {
  std::size_t points = 0;
  uint64_t rejected = 0;  // had fringes, but fell outside the pattern or the depth range
};

GeometricDepthStats geometricDepthReference(const GeometricDepthTable& table,
                                            ImageView<const float> phase,
                                            ImageView<const float> modulation,
                                            ImageView<const uint8_t> texture,
                                            const GeometricDepthOutputs& out);
GeometricDepthStats geometricDepth(const GeometricDepthTable& table, ImageView<const float> phase,
                                   ImageView<const float> modulation,
                                   ImageView<const uint8_t> texture,
                                   const GeometricDepthOutputs& out);

// The same table used from an absolute coordinate (the tracked method's, found without the
// depth): t = u / P - u_base / P must lie in [0, 1] (the depth window), then 1/Z is the cubic in
// t. Inputs: coordinate (NaN: none), modulation, texture, state (0: has a coordinate); outputs
// as geometricDepth(), except that out.coordinate (optional: empty skips it; it may be the input
// coordinate itself) keeps u only where a depth exists, NaN elsewhere. A table built for the
// window's period (geometricPeriodFor, and a little more) covers every depth of it; one pass, no
// allocation. depthFromCoordinatesReference is the scalar definition, depthFromCoordinates the
// SIMD path.
GeometricDepthStats depthFromCoordinatesReference(const GeometricDepthTable& table,
                                                  ImageView<const float> coordinate,
                                                  ImageView<const float> modulation,
                                                  ImageView<const uint8_t> texture,
                                                  const GeometricDepthOutputs& out);
GeometricDepthStats depthFromCoordinates(const GeometricDepthTable& table,
                                         ImageView<const float> coordinate,
                                         ImageView<const float> modulation,
                                         ImageView<const uint8_t> texture,
                                         const GeometricDepthOutputs& out);

// Either SIMD pass over the rows [first_row, last_row) only (one band of a pass split across
// threads: core/row_bands.h): the images are still whole-image views, the points go to
// out.cloud from its start, in row order.
GeometricDepthStats geometricDepthRows(const GeometricDepthTable& table, ImageView<const float> phase,
                                       ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                       const GeometricDepthOutputs& out, int first_row, int last_row);
GeometricDepthStats depthFromCoordinatesRows(const GeometricDepthTable& table, ImageView<const float> coordinate,
                                             ImageView<const float> modulation, ImageView<const uint8_t> texture,
                                             const GeometricDepthOutputs& out, int first_row, int last_row);

}  // namespace fringe::decode
