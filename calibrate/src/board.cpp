// Calibration boards: spec parsing, drawing, detection; see board.h.
#include "fringe/calibrate/board.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

namespace fringe::calibrate {
namespace {

const std::map<std::string, int>& dictionaries() {
  static const std::map<std::string, int> names = {
      {"4x4_50", cv::aruco::DICT_4X4_50},   {"4x4_100", cv::aruco::DICT_4X4_100},
      {"5x5_100", cv::aruco::DICT_5X5_100}, {"5x5_250", cv::aruco::DICT_5X5_250},
      {"6x6_250", cv::aruco::DICT_6X6_250},
  };
  return names;
}

std::vector<std::string> split(std::string_view text, char by) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == by) {
      parts.emplace_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return parts;
}

bool parseNumber(const std::string& text, double* value) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

cv::Ptr<cv::aruco::CharucoBoard> charucoBoard(const BoardSpec& board) {
  auto dictionary = cv::aruco::getPredefinedDictionary(dictionaries().at(board.dictionary));
  return cv::aruco::CharucoBoard::create(board.squares_x, board.squares_y, float(board.square_mm),
                                         float(board.marker_mm), dictionary);
}

// Blur of a board image: for a step edge of contrast C blurred by a Gaussian of sigma s the
// steepest gradient is C / (s sqrt(2 pi)), so s = C / (g sqrt(2 pi)) with C the spread of
// grey levels over the board and g its strongest gradients (the 99th percentile: edges are a
// few percent of the board's pixels).
double blurSigma(const cv::Mat& grey, const std::vector<cv::Point2f>& corners) {
  std::vector<cv::Point2f> hull_points;
  cv::convexHull(corners, hull_points);
  std::vector<cv::Point> hull;
  for (const auto& p : hull_points) hull.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8U);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  cv::Mat gx, gy, magnitude;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::magnitude(gx, gy, magnitude);
  std::vector<float> levels, gradients;
  for (int y = 0; y < grey.rows; ++y) {
    const uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) {
      if (m[x] == 0) continue;
      levels.push_back(grey.at<uint8_t>(y, x));
      gradients.push_back(magnitude.at<float>(y, x));
    }
  }
  if (levels.size() < 100) return 0.0;
  auto percentile = [](std::vector<float>& v, double q) {
    const auto k = std::size_t(q * double(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return double(v[k]);
  };
  const double contrast = percentile(levels, 0.95) - percentile(levels, 0.05);
  const double steepest = percentile(gradients, 0.99);
  if (steepest <= 0.0) return 1e9;
  return contrast / (steepest * std::sqrt(2.0 * 3.14159265358979323846));
}

// The detectors may start the grid at any of its corners and run it either way: a mirrored
// order (the board seen from behind) admits no rigid pose and would bend the fit. Seen from the
// front, the board's x (along a row) and y (down the rows) axes keep their handedness in the
// image; a grid that does not is reversed along its rows. Of the two 180-degree orders left,
// both are valid poses of a symmetric grid; the one starting nearer the image's top left keeps
// views alike.
void orientCorners(std::vector<cv::Point2f>& corners, int cols, int rows) {
  const cv::Point2f along_row = corners[std::size_t(cols - 1)] - corners[0];
  const cv::Point2f down = corners[std::size_t((rows - 1) * cols)] - corners[0];
  if (along_row.x * down.y - along_row.y * down.x < 0) {
    for (int j = 0; j < rows; ++j)
      std::reverse(corners.begin() + j * cols, corners.begin() + (j + 1) * cols);
  }
  if (corners.front().x + corners.front().y > corners.back().x + corners.back().y)
    std::reverse(corners.begin(), corners.end());
}

// Corners that disagree with their neighbours: each corner against the homography of the
// corners within two grid steps of it (lens distortion is negligible over that span), by more
// than `limit` pixels. A detector's poor first guess can pull cornerSubPix onto a square's
// edge; this catches it. `grid` gives each corner's (column, row).
int inconsistentCorners(const std::vector<cv::Point2f>& corners,
                        const std::vector<cv::Point2i>& grid, double limit) {
  int bad = 0;
  std::vector<cv::Point2f> from, to;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    from.clear();
    to.clear();
    for (std::size_t m = 0; m < corners.size(); ++m) {
      if (m == k || std::abs(grid[m].x - grid[k].x) > 2 || std::abs(grid[m].y - grid[k].y) > 2)
        continue;
      from.emplace_back(float(grid[m].x), float(grid[m].y));
      to.push_back(corners[m]);
    }
    if (from.size() < 5) continue;
    const cv::Mat H = cv::findHomography(from, to, 0);
    if (H.empty()) continue;
    std::vector<cv::Point2f> predicted;
    cv::perspectiveTransform(
        std::vector<cv::Point2f>{cv::Point2f(float(grid[k].x), float(grid[k].y))}, predicted, H);
    if (cv::norm(predicted[0] - corners[k]) > limit) ++bad;
  }
  return bad;
}

std::vector<cv::Point2i> gridOf(const std::vector<int>& ids, int cols) {
  std::vector<cv::Point2i> grid;
  for (int id : ids) grid.emplace_back(id % cols, id / cols);
  return grid;
}

std::vector<cv::Point2i> fullGrid(int cols, int rows) {
  std::vector<cv::Point2i> grid;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) grid.emplace_back(i, j);
  return grid;
}

constexpr double kInconsistentPx = 1.0;

// findChessboardCornersSB's own sub-pixel estimate (CALIB_CB_ACCURACY) drifts by a tenth of a
// pixel or more when the board is steeply tilted (measured on the virtual rig: 0.1-0.2 px rms
// at 40-50 degrees, 0.03 px after this); the gradient-orthogonality
// criterion of cornerSubPix holds for two straight edges crossing at any angle, so it is
// unbiased under perspective. The window stays inside the nearest squares.
void refineCorners(const cv::Mat& grey, std::vector<cv::Point2f>& corners) {
  if (corners.size() < 2) return;
  double spacing = 1e9;
  for (std::size_t i = 0; i < corners.size(); ++i)
    for (std::size_t j = i + 1; j < corners.size(); ++j)
      spacing = std::min(spacing, double(cv::norm(corners[i] - corners[j])));
  const int half = std::clamp(int(0.35 * spacing), 2, 11);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 60, 1e-4));
}

// A checkerboard's corners, refined, oriented and checked: nullopt when none is found, an empty
// vector when one is found but its corners are inconsistent. The classic detector is fast
// and finds steeply tilted boards; the sector-based one (SB) copes better with blur and noise
// but is far slower (fringe bench calibrate), so it is the second try.
std::optional<std::vector<cv::Point2f>> findChecker(const cv::Mat& grey, int cols, int rows,
                                                    bool thorough) {
  const cv::Size size(cols, rows);
  bool seen = false;
  for (int attempt = 0; attempt < (thorough ? 2 : 1); ++attempt) {
    std::vector<cv::Point2f> corners;
    const bool ok =
        attempt == 0
            ? cv::findChessboardCorners(grey, size, corners,
                                        cv::CALIB_CB_ADAPTIVE_THRESH |
                                            cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK)
            : cv::findChessboardCornersSB(grey, size, corners, cv::CALIB_CB_EXHAUSTIVE);
    if (!ok || corners.size() != std::size_t(cols * rows)) continue;
    seen = true;
    refineCorners(grey, corners);
    orientCorners(corners, cols, rows);
    if (inconsistentCorners(corners, fullGrid(cols, rows), kInconsistentPx) == 0) return corners;
  }
  if (seen) return std::vector<cv::Point2f>{};
  return std::nullopt;
}

}  // namespace

cv::Mat asMat(ImageView<const uint8_t> image) {
  // OpenCV takes a non-const pointer for a header; nothing here writes through it.
  return cv::Mat(image.height(), image.width(), CV_8U, const_cast<uint8_t*>(image.data()),
                 std::size_t(image.stride()));
}

std::vector<cv::Point3f> BoardSpec::corners() const {
  std::vector<cv::Point3f> points;
  for (int j = 0; j < cornersY(); ++j) {
    for (int i = 0; i < cornersX(); ++i) {
      points.emplace_back(float((i + 1) * square_mm), float((j + 1) * square_mm), 0.0f);
    }
  }
  return points;
}

std::string BoardSpec::toString() const {
  std::ostringstream s;
  s << (kind == BoardKind::kChecker ? "checker:" : "charuco:") << squares_x << "x" << squares_y
    << ":" << square_mm;
  if (kind == BoardKind::kCharuco) s << ":" << marker_mm << ":" << dictionary;
  if (blank_mm > 0) s << ":blank=" << blank_mm;
  return s.str();
}

std::vector<std::string> BoardSpec::check() const {
  std::vector<std::string> problems;
  if (squares_x < 3 || squares_y < 3 || squares_x > 60 || squares_y > 60)
    problems.push_back("a board needs 3 to 60 squares each way");
  if (kind == BoardKind::kChecker && squares_x == squares_y)
    problems.push_back(
        "a checkerboard needs different square counts across and down, so its orientation is "
        "unique");
  if (!(square_mm > 0.5 && square_mm < 1000.0))
    problems.push_back("square size must be 0.5-1000 mm");
  if (kind == BoardKind::kCharuco) {
    if (!(marker_mm > 0.0 && marker_mm < square_mm))
      problems.push_back("the ChArUco marker must be smaller than the square");
    if (!dictionaries().count(dictionary))
      problems.push_back("unknown ArUco dictionary " + dictionary);
    else if (squares_x * squares_y / 2 >
             int(cv::aruco::getPredefinedDictionary(dictionaries().at(dictionary))->bytesList.rows))
      problems.push_back("the board has more markers than dictionary " + dictionary + " holds");
  }
  if (!(blank_mm >= 0.0 && blank_mm < 5000.0)) problems.push_back("blank strip must be 0-5000 mm");
  return problems;
}

Result<BoardSpec> parseBoardSpec(std::string_view text) {
  const std::string usage =
      "board \"" + std::string(text) +
      "\": expected checker:CxR:SQUARE_MM or charuco:CxR:SQUARE_MM:MARKER_MM[:DICT], "
      "optionally :blank=MM";
  std::vector<std::string> parts = split(text, ':');
  BoardSpec board;
  if (!parts.empty() && parts.back().rfind("blank=", 0) == 0) {
    if (!parseNumber(parts.back().substr(6), &board.blank_mm)) return invalidArgument(usage);
    parts.pop_back();
  }
  if (parts.size() < 3) return invalidArgument(usage);
  if (parts[0] == "checker") {
    board.kind = BoardKind::kChecker;
    if (parts.size() != 3) return invalidArgument(usage);
  } else if (parts[0] == "charuco") {
    board.kind = BoardKind::kCharuco;
    if (parts.size() != 4 && parts.size() != 5) return invalidArgument(usage);
    if (!parseNumber(parts[3], &board.marker_mm)) return invalidArgument(usage);
    if (parts.size() == 5) board.dictionary = parts[4];
  } else {
    return invalidArgument(usage);
  }
  const auto dims = split(parts[1], 'x');
  double cx = 0, cy = 0;
  if (dims.size() != 2 || !parseNumber(dims[0], &cx) || !parseNumber(dims[1], &cy) ||
      cx != std::floor(cx) || cy != std::floor(cy) || cx > 1000 || cy > 1000)
    return invalidArgument(usage);
  board.squares_x = int(cx);
  board.squares_y = int(cy);
  if (!parseNumber(parts[2], &board.square_mm)) return invalidArgument(usage);
  if (auto problems = board.check(); !problems.empty())
    return invalidArgument("board \"" + std::string(text) + "\": " + joinProblems(problems));
  return board;
}

Result<SheetImage> drawSheet(const BoardSpec& board, double mm_per_pixel, double margin_mm,
                             uint8_t black) {
  auto whole = [&](double mm, const char* what) -> Result<int> {
    const double n = mm / mm_per_pixel;
    if (std::fabs(n - std::round(n)) > 1e-6)
      return invalidArgument(std::string("the ") + what + " is not a whole number of " +
                             std::to_string(mm_per_pixel) + " mm pixels");
    return int(std::lround(n));
  };
  auto square = whole(board.square_mm, "square size");
  if (!square) return square.status();
  auto margin = whole(margin_mm, "margin");
  if (!margin) return margin.status();
  auto blank = whole(board.blank_mm, "blank strip");
  if (!blank) return blank.status();
  const int pattern_w = board.squares_x * *square, pattern_h = board.squares_y * *square;
  const int width = pattern_w + *blank + 2 * *margin, height = pattern_h + 2 * *margin;
  if (double(width) * double(height) > 4e8)
    return invalidArgument("the sheet would be over 400 megapixels");
  SheetImage sheet;
  sheet.mm_per_pixel = mm_per_pixel;
  sheet.pattern_origin_mm = {*margin * mm_per_pixel, *margin * mm_per_pixel};
  sheet.pixels.reset(width, height);
  sheet.pixels.fill(255);
  cv::Mat pattern;
  if (board.kind == BoardKind::kCharuco) {
    charucoBoard(board)->draw(cv::Size(pattern_w, pattern_h), pattern, 0, 1);
  } else {
    pattern = cv::Mat(pattern_h, pattern_w, CV_8U, cv::Scalar(255));
    for (int j = 0; j < board.squares_y; ++j)
      for (int i = 0; i < board.squares_x; ++i)
        if ((i + j) % 2 == 0)
          pattern(cv::Rect(i * *square, j * *square, *square, *square)).setTo(0);
  }
  cv::Mat out(height, width, CV_8U, sheet.pixels.data(), std::size_t(sheet.pixels.width()));
  pattern.copyTo(out(cv::Rect(*margin, *margin, pattern_w, pattern_h)));
  if (black != 0) {
    cv::Mat region = out(cv::Rect(*margin, *margin, pattern_w, pattern_h));
    region.setTo(black, region < 128);
  }
  return sheet;
}

Result<BoardDetection> detectBoard(const BoardSpec& board, ImageView<const uint8_t> image,
                                   bool thorough) {
  const cv::Mat grey = asMat(image);
  BoardDetection found;
  if (board.kind == BoardKind::kChecker) {
    auto checker = findChecker(grey, board.cornersX(), board.cornersY(), thorough);
    if (!checker)
      return notFound("no " + std::to_string(board.cornersX()) + "x" +
                      std::to_string(board.cornersY()) +
                      "-corner checkerboard found (is all of it in view, with a white border, in "
                      "focus, and not "
                      "over-exposed?)");
    if (checker->empty())
      return notFound(
          "a checkerboard was seen but its corners do not form a consistent grid (partly hidden, "
          "bent, or a glare across it?)");
    std::vector<cv::Point2f> corners = std::move(*checker);
    const auto object = board.corners();
    found.image = corners;
    found.object = object;
    for (int i = 0; i < board.cornerCount(); ++i) found.ids.push_back(i);
  } else {
    const auto charuco = charucoBoard(board);
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    auto parameters = cv::aruco::DetectorParameters::create();
    cv::aruco::detectMarkers(grey, charuco->dictionary, marker_corners, marker_ids, parameters);
    found.markers = int(marker_ids.size());
    if (marker_ids.size() < 2)
      return notFound("no ChArUco board found (" + std::to_string(marker_ids.size()) +
                      " markers seen; is it the " + board.dictionary +
                      " dictionary, lit and in focus?)");
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, charuco, corners, ids);
    if (ids.size() < 6)
      return notFound("ChArUco board seen but only " + std::to_string(ids.size()) +
                      " corners found (need 6)");
    if (inconsistentCorners(corners, gridOf(ids, board.cornersX()), kInconsistentPx) > 0)
      return notFound(
          "a ChArUco board was seen but its corners do not form a consistent grid (bent, or a "
          "glare "
          "across it?)");
    const auto object = board.corners();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      found.image.push_back(corners[k]);
      found.object.push_back(object[std::size_t(ids[k])]);
      found.ids.push_back(ids[k]);
    }
  }
  found.sharpness = blurSigma(grey, found.image);
  return found;
}

std::vector<cv::Point2f> ProjectedChecker::corners() const {
  std::vector<cv::Point2f> points;
  for (int j = 1; j < squares_y; ++j)
    for (int i = 1; i < squares_x; ++i)
      points.emplace_back(float(origin.x + i * square_px) - 0.5f,
                          float(origin.y + j * square_px) - 0.5f);
  return points;
}

Image<float> drawProjectedChecker(const ProjectedChecker& checker, int projector_width,
                                  int projector_height) {
  Image<float> pattern(projector_width, projector_height);
  for (int y = 0; y < projector_height; ++y) {
    float* row = pattern.row(y);
    for (int x = 0; x < projector_width; ++x) {
      const int i = (x - checker.origin.x), j = (y - checker.origin.y);
      if (i < 0 || j < 0 || i >= checker.widthPx() || j >= checker.heightPx()) {
        row[x] = 0.0f;
        continue;
      }
      row[x] = ((i / checker.square_px + j / checker.square_px) % 2 == 0) ? 0.0f : 1.0f;
    }
  }
  return pattern;
}

Result<std::vector<cv::Point2f>> detectProjectedChecker(const ProjectedChecker& checker,
                                                        ImageView<const uint8_t> image) {
  const cv::Size size(checker.squares_x - 1, checker.squares_y - 1);
  auto found = findChecker(asMat(image), size.width, size.height, true);
  if (!found)
    return notFound("the projected checkerboard (" + std::to_string(size.width) + "x" +
                    std::to_string(size.height) +
                    " corners) is not in view: it must fall whole on the board's blank strip");
  if (found->empty())
    return notFound(
        "the projected checkerboard's corners do not form a consistent grid (does it run off the "
        "blank strip?)");
  std::vector<cv::Point2f> corners = std::move(*found);
  const auto projector = checker.corners();
  const cv::Point2f along_projector = projector.back() - projector.front();
  const cv::Point2f along_camera = corners.back() - corners.front();
  if (along_projector.dot(along_camera) < 0) std::reverse(corners.begin(), corners.end());
  return corners;
}

}  // namespace fringe::calibrate
