// Calibration boards: what is printed, where its corners are, and finding them in an image.
//
// Spec text (--board):
//   checker:CxR:S             a checkerboard of C x R squares, S mm each; its (C-1) x
//                             inner corners are the points (OpenCV's detectors, then refined
//                             by cornerSubPix, which stays unbiased on steeply tilted boards)
//   charuco:CxR:S:M[:DICT]    a ChArUco board of C x R squares, S mm each, ArUco markers M mm
//                             wide in the white squares (DICT: 4x4_50, 4x4_100, 5x5_100 (the
//                             default), 5x5_250, 6x6_250); corners found from the markers, so a
//                             partly hidden board still counts
// and on either, ":blank=W" adds a blank (white) strip W mm wide to the right of the printed
// pattern: the area the projector's checkerboard falls on in the inverse-camera method.
// Board coordinates: x right, y down, z into the board, millimetres, origin at the top-left
// square's outer corner; inner corner (i, j) is at ((i + 1) S, (j + 1) S, 0) and has id
// j (C - 1) + i, the same numbering OpenCV's ChArUco board uses.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

namespace fringe::calibrate {

enum class BoardKind { kChecker, kCharuco };

struct BoardSpec {
  BoardKind kind = BoardKind::kChecker;
  int squares_x = 10, squares_y = 7;
  double square_mm = 25.0;
  double marker_mm = 0.0;  // ChArUco
  std::string dictionary = "5x5_100";
  double blank_mm = 0.0;  // white strip right of the pattern

  int cornersX() const { return squares_x - 1; }
  int cornersY() const { return squares_y - 1; }
  int cornerCount() const { return cornersX() * cornersY(); }
  double patternWidthMm() const { return squares_x * square_mm; }
  double patternHeightMm() const { return squares_y * square_mm; }
  // Every inner corner in board coordinates, by id.
  std::vector<cv::Point3f> corners() const;
  std::string toString() const;
  std::vector<std::string> check() const;
};

Result<BoardSpec> parseBoardSpec(std::string_view text);

// The printed sheet (pattern plus blank strip plus a white margin of margin_mm all round) at
// `mm_per_pixel`; square and marker edges fall on pixel edges when their sizes are multiples of
// mm_per_pixel. Black is `black`, white 255. Errors: sizes that do not fit the pixel grid.
struct SheetImage {
  Image<uint8_t> pixels;
  double mm_per_pixel = 0;
  cv::Point2d
      pattern_origin_mm;  // where board coordinate (0, 0) lies on the sheet, from its top left
};
Result<SheetImage> drawSheet(const BoardSpec& board, double mm_per_pixel, double margin_mm,
                             uint8_t black = 0);

struct BoardDetection {
  std::vector<cv::Point2f> image;   // corner pixels (integer = pixel centre)
  std::vector<cv::Point3f> object;  // the same corners on the board, mm
  std::vector<int> ids;             // corner ids (board.h numbering)
  double sharpness = 0;             // mean edge width at the corners, pixels (lower = sharper)
  int markers = 0;                  // ChArUco: markers found
};

// Finds the board; NotFound (with what was seen) when it is not there. An 8-bit grey image.
// `thorough` false skips the slow second detector (live previews).
Result<BoardDetection> detectBoard(const BoardSpec& board, ImageView<const uint8_t> image,
                                   bool thorough = true);

// A plain checkerboard of cx x cy squares, `square_px` projector pixels each, its top-left
// square's outer corner at `origin` (projector pixels), white (1) elsewhere black (0): the
// projected board of the inverse-camera method. Inner corner (i, j), numbered as above, is at
// origin + ((i + 1) square_px - 0.5, (j + 1) square_px - 0.5): on the edge between pixels.
struct ProjectedChecker {
  int squares_x = 8, squares_y = 6;
  int square_px = 48;
  cv::Point2i origin{0, 0};
  std::vector<cv::Point2f> corners() const;
  int widthPx() const { return squares_x * square_px; }
  int heightPx() const { return squares_y * square_px; }
};
Image<float> drawProjectedChecker(const ProjectedChecker& checker, int projector_width,
                                  int projector_height);

// The projected checker's corners in a camera image (8-bit), ordered like corners(): of the two
// orderings a 180-degree symmetric detection allows, the one running the same way as the
// projector's (camera and projector both upright and unmirrored).
Result<std::vector<cv::Point2f>> detectProjectedChecker(const ProjectedChecker& checker,
                                                        ImageView<const uint8_t> image);

cv::Mat asMat(ImageView<const uint8_t> image);  // a header on the same pixels, no copy

}  // namespace fringe::calibrate
