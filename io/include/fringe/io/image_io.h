// Loading camera frames from image files (PNG, JPEG, TIFF, BMP, PGM ... via OpenCV), converted
// to the single luma plane the decoder reads, keeping the colour for textures.
#pragma once

#include <string>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

namespace fringe::io {

struct LoadedImage {
  int width = 0;
  int height = 0;
  int bit_depth = 8;       // 8 or 16
  bool colour = false;     // the file held colour; luma is ITU-R BT.601
  Image<uint8_t> luma8;    // bit_depth 8
  Image<uint16_t> luma16;  // bit_depth 16
  Image<uint8_t> rgb;      // colour files: interleaved R G B at 8 bits, width*3 x height
};

// Whether a file name ends in an image extension Fringe reads (.png .jpg .jpeg .tif .tiff .bmp
// .pgm, any case).
bool isImageFileName(const std::string& name);

// Fails with kNotFound for a missing file and kBadInput for one that is not a readable image
// or has an unsupported sample type (only 8- and 16-bit unsigned images are camera frames).
Result<LoadedImage> loadImage(const std::string& path);

}  // namespace fringe::io
