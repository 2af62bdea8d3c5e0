// A calibration session on disk and the whole calibration run over it.
//
// Folder layout (what `fringe calibrate ... --session DIR` reads, what the live and virtual
// captures write):
//   DIR/session.json       board, projector size, fringe period, projected checker, views
//   DIR/VIEW/board.png     the board under the projector's white: printed corners (camera)
//   DIR/VIEW/black.png     projector black          } inverse-camera method
//   DIR/VIEW/checker.png   the projected checker    }
//   DIR/VIEW/col-*.png     Gray-code + phase set along projector columns } local homographies
//   DIR/VIEW/row-*.png     ... and along rows                            }
// A camera-only folder needs only board.png in each view, or is a plain folder of images.
// Views missing the files of a method are left out of that method, and the report says so.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "fringe/calibrate/board.h"
#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/pattern_set.h"
#include "fringe/calibrate/lens_calibration.h"
#include "fringe/calibrate/projector_corners.h"

namespace fringe::calibrate {

enum class ProjectorMethod { kHomography, kInverseCamera };
const char* toString(ProjectorMethod method);

struct SessionView {
  std::string name;                  // its folder
  cv::Point2i checker_origin{0, 0};  // where the projected checker was shown
};

struct SessionSpec {
  BoardSpec board;
  int projector_width = 0, projector_height = 0;
  double period = 16.0;      // finest fringe period of the Gray-code + phase sets, projector pixels
  ProjectedChecker checker;  // size; the origin is per view
  std::vector<SessionView> views;
  decode::PatternSetSpec columnSet() const;
  decode::PatternSetSpec rowSet() const;
  std::vector<std::string> check() const;
};

Status writeSessionSpec(const std::filesystem::path& dir, const SessionSpec& spec);
Result<SessionSpec> readSessionSpec(const std::filesystem::path& dir);
// "col-phase-1.png" ...: the file of frame `index` of the column (or row) set.
std::string structuredLightFile(const decode::PatternSetSpec& set, bool columns, int index);

// Accepts or rejects views as they come (a folder, or a live camera): blurred views, views that
// add nothing new (the board where an accepted view had it), views with too few corners.
struct ViewScreenOptions {
  double max_blur_px = 2.0;  // edge blur sigma, pixels
  double min_motion_px = 0;  // mean corner motion from every accepted view; 0: 1.5% of the diagonal
  int min_corners = 6;
};
class ViewScreener {
 public:
  ViewScreener(int width, int height, const ViewScreenOptions& options);
  // "" when `detection` is a useful new view (then remembered), else why not, in a sentence.
  std::string offer(const std::string& name, const BoardDetection& detection);
  int accepted() const { return int(accepted_.size()); }
  const CoverageMap& coverage() const { return coverage_; }

 private:
  struct Accepted {
    std::string name;
    std::vector<int> ids;
    std::vector<cv::Point2f> image;
  };
  ViewScreenOptions options_;
  CoverageMap coverage_;
  std::vector<Accepted> accepted_;
};

struct CalibrationOptions {
  LensFitOptions camera_fit, projector_fit;
  LocalHomographyOptions homography;
  ViewScreenOptions screen;
  ProjectorMethod method = ProjectorMethod::kHomography;
  bool refine_all = true;        // joint refinement of lenses and pose at the end
  float noise_threshold = 6.0f;  // structured-light decode: minimum fringe amplitude, 8-bit levels
  decode::ResponseModel response;    // projector response to correct the phase by (from --calib)
  std::vector<std::string> exclude;  // view names to leave out
  double saturation_warning = 0.02;  // share of the board's pixels saturated that warns
  double wavy_warning_px = 0.05;     // local-homography third-harmonic wave that warns of gamma
  std::vector<std::string> check() const;
};

struct ViewReport {
  std::string name;
  bool camera = false, projector = false;  // used in each fit
  std::string note;                        // why left out, or what is odd about it
  int corners = 0;
  double blur_px = 0;
  double saturated = 0;               // share of the board's pixels
  double homography_residual_px = 0;  // local-homography method: rms about the fits
  double wave_px = 0;                 // ... and its third-harmonic wave (gamma)
};

struct CalibrationReport {
  std::vector<ViewReport> views;
  bool has_camera = false, has_projector = false;
  LensFit camera, projector;
  StereoFit stereo;
  decode::RigCalibration rig;
  std::vector<std::string> warnings;  // every fit's warnings and the captures' own
  // The report as text for the terminal: errors per view, coverage maps, warnings.
  std::vector<std::string> summary() const;
  std::string json() const;
};

// 8-bit grey images named by view; 16-bit files are scaled down.
struct NamedImage {
  std::string name;
  Image<uint8_t> pixels;
};
Result<std::vector<NamedImage>> loadBoardImages(const std::filesystem::path& dir);
Result<Image<uint8_t>> loadGrey8(const std::filesystem::path& path);

// Camera intrinsics from board images; `report` gets every view's verdict.
Result<CalibrationReport> calibrateCamera(const BoardSpec& board,
                                          const std::vector<NamedImage>& images,
                                          const CalibrationOptions& options);

// Projector (and, when `camera` is null, camera) from a session folder. The result's rig holds
// both lenses and the pose; the response is the caller's to keep.
Result<CalibrationReport> calibrateSession(const std::filesystem::path& dir,
                                           const SessionSpec& spec, const decode::LensModel* camera,
                                           const CalibrationOptions& options);

}  // namespace fringe::calibrate
