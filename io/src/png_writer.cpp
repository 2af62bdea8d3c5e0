// PNG writers on libpng: 8-bit grey/RGB and 16-bit depth with its encoding in tEXt chunks.
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>

#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::io {
namespace {

struct PngText {
  std::string key;
  std::string value;
};

// Writes rows produced by `row_bytes(y, buffer)`; `bit_depth` 8 or 16, colour type as libpng's.
template <typename RowFn>
Status writePngRows(const std::string& path, int width, int height, int bit_depth, int colour_type,
                    std::size_t bytes_per_row, const std::vector<PngText>& texts, RowFn&& row_fn) {
  AtomicOutput out(path);
  FILE* file = std::fopen(out.tempPath().c_str(), "wbx");
  if (!file) return ioError("cannot create " + path + ": " + std::strerror(errno));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::vector<uint8_t> row(bytes_per_row);
  if (!png || !info) {
    if (png) png_destroy_write_struct(&png, nullptr);
    std::fclose(file);
    return ioError("cannot write " + path + ": out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return ioError("cannot write " + path + " (disk full or write error)");
  }
  png_init_io(png, file);
  png_set_compression_level(png, 3);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), bit_depth, colour_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_text> text(texts.size());
  for (std::size_t i = 0; i < texts.size(); ++i) {
    text[i].compression = PNG_TEXT_COMPRESSION_NONE;
    text[i].key = const_cast<char*>(texts[i].key.c_str());
    text[i].text = const_cast<char*>(texts[i].value.c_str());
    text[i].text_length = texts[i].value.size();
  }
  if (!text.empty()) png_set_text(png, info, text.data(), int(text.size()));
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    row_fn(y, row.data());
    png_write_row(png, row.data());
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  const bool write_failed = std::ferror(file) != 0;
  if (std::fclose(file) != 0 || write_failed) {
    return ioError("cannot write " + path + " (disk full or write error)");
  }
  return out.commit();
}

}  // namespace

Status writePng8(const std::string& path, ImageView<const uint8_t> pixels, int width, int channels) {
  const int colour_type = channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY;
  const std::size_t bytes = std::size_t(width) * std::size_t(channels);
  return writePngRows(path, width, pixels.height(), 8, colour_type, bytes, {},
                      [&](int y, uint8_t* row) { std::memcpy(row, pixels.row(y), bytes); });
}

Status writePng16(const std::string& path, ImageView<const uint16_t> pixels) {
  return writePngRows(path, pixels.width(), pixels.height(), 16, PNG_COLOR_TYPE_GRAY,
                      std::size_t(pixels.width()) * 2, {}, [&](int y, uint8_t* row) {
                        const uint16_t* p = pixels.row(y);
                        for (int x = 0; x < pixels.width(); ++x) {
                          row[2 * x] = uint8_t(p[x] >> 8);  // PNG samples are big-endian
                          row[2 * x + 1] = uint8_t(p[x] & 0xff);
                        }
                      });
}

Result<DepthPngEncoding> writeDepthPng16(const std::string& path, ImageView<const float> depth,
                                         const std::string& unit) {
  float lo = std::numeric_limits<float>::infinity();
  float hi = -std::numeric_limits<float>::infinity();
  for (int y = 0; y < depth.height(); ++y) {
    const float* d = depth.row(y);
    for (int x = 0; x < depth.width(); ++x) {
      if (std::isfinite(d[x])) {
        lo = std::min(lo, d[x]);
        hi = std::max(hi, d[x]);
      }
    }
  }
  DepthPngEncoding enc;
  enc.unit = unit;
  if (lo <= hi) {
    enc.offset = lo;
    enc.scale = hi > lo ? 65534.0 / (double(hi) - double(lo)) : 1.0;
  }
  std::ostringstream offset_text, scale_text;
  offset_text.precision(17);
  scale_text.precision(17);
  offset_text << enc.offset;
  scale_text << enc.scale;
  const std::vector<PngText> texts = {
      {"fringe:depth_offset", offset_text.str()},
      {"fringe:depth_scale", scale_text.str()},
      {"fringe:depth_unit", unit},
      {"fringe:depth_formula", "depth = offset + (code - 1) / scale; code 0 = no data"},
      {"Software", "Fringe"}};
  Status status = writePngRows(
      path, depth.width(), depth.height(), 16, PNG_COLOR_TYPE_GRAY, std::size_t(depth.width()) * 2,
      texts, [&](int y, uint8_t* row) {
        const float* d = depth.row(y);
        for (int x = 0; x < depth.width(); ++x) {
          uint16_t code = 0;
          if (std::isfinite(d[x])) {
            const double c = 1.0 + std::round((double(d[x]) - enc.offset) * enc.scale);
            code = uint16_t(std::clamp(c, 1.0, 65535.0));
          }
          row[2 * x] = uint8_t(code >> 8);  // PNG stores 16-bit samples big-endian
          row[2 * x + 1] = uint8_t(code & 0xff);
        }
      });
  if (!status.isOk()) return status;
  return enc;
}

}  // namespace fringe::io
