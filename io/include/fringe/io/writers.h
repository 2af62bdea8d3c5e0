// Output formats. Every writer goes through AtomicOutput: the file appears complete under its
// final name or not at all. World failures (disk full, permissions) come back as kIo.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/depth.h"

namespace fringe::io {

// Binary little-endian PLY (default) or ASCII: x y z float32, red green blue uchar.
Status writePly(const std::string& path, const decode::CloudPoint* points, std::size_t count,
                bool ascii = false);

// Grid mesh over the depth map: a vertex per finite depth pixel (positions as in the point
// cloud, see depth.h), two triangles per 2x2 cell whose corners are all finite and whose depths
// differ by at most max_depth_step, so surfaces are not bridged across discontinuities.
// Vertex texture coordinates (vt) map the pixel onto texture.png.
struct MeshStats {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  std::size_t dropped_triangles = 0;  // rejected for a depth step
};
Result<MeshStats> writeObjGridMesh(const std::string& path, ImageView<const float> depth,
                                   float max_depth_step, const std::string& texture_name = "");
// Metric grid mesh: vertex positions are (x_mm, y_mm, depth) of the calibrated camera frame.
Result<MeshStats> writeObjGridMesh(const std::string& path, ImageView<const float> depth,
                                   ImageView<const float> x_mm, ImageView<const float> y_mm,
                                   float max_depth_step, const std::string& texture_name = "");

// 8-bit PNG, grey (channels 1) or RGB (channels 3, `pixels` width*3 bytes a row).
Status writePng8(const std::string& path, ImageView<const uint8_t> pixels, int width, int channels);

// 16-bit grey PNG.
Status writePng16(const std::string& path, ImageView<const uint16_t> pixels);

// 16-bit depth PNG: 0 = no data; code c >= 1 means depth = offset + (c - 1) / scale. The
// encoding is stored in the file's tEXt chunks (fringe:depth_offset, fringe:depth_scale,
// fringe:depth_unit, fringe:depth_formula) and returned for the report.
struct DepthPngEncoding {
  double offset = 0.0;
  double scale = 1.0;  // codes per depth unit
  std::string unit;
};
Result<DepthPngEncoding> writeDepthPng16(const std::string& path, ImageView<const float> depth,
                                         const std::string& unit);

// OpenEXR, float32 channels (NaN = no data), ZIP compressed.
struct ExrChannel {
  std::string name;
  ImageView<const float> plane;
};
Status writeExr(const std::string& path, const std::vector<ExrChannel>& channels);
// With string attributes in the header (e.g. sequence number, timestamp) and a choice of
// compression: ZIP (16 scanlines per block, best ratio) or ZIPS (one scanline: faster).
struct ExrOptions {
  std::vector<std::pair<std::string, std::string>> attributes;
  bool fast_compression = false;
};
Status writeExr(const std::string& path, const std::vector<ExrChannel>& channels, const ExrOptions& options);

// Reads every float channel of an EXR file (for tools and tests).
struct ExrImage {
  int width = 0;
  int height = 0;
  std::vector<std::pair<std::string, std::vector<float>>> channels;
  std::vector<std::pair<std::string, std::string>> attributes;  // string attributes only
};
Result<ExrImage> readExr(const std::string& path);

}  // namespace fringe::io
