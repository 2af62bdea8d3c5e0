// Calibrated (metric) decoding: frames of a pattern set (pattern_set.h) -> absolute projector
// coordinate per pixel -> depth in millimetres, camera-frame points and a confidence.
//
// Stages: wrapped phase of every three-phase level (the SIMD kernel of wrapped_phase.h) ->
// response correction of that phase (response.h) -> for the geometric method, one SIMD pass
// to depth and points (geometric_depth.h); for the others ->
// fringe order per pixel by the set's method (no flood fill in any of them) -> projector
// coordinate u = P (n + frac(-phase / 2 pi)) -> reject coordinates outside the pattern ->
// ray-surface triangulation (triangulation.h) -> reject depths outside [z_min, z_max].
// The tracked method (order_track.h) decodes as the marker method, with three differences: in
// a sliding window its phase is motion-compensated to the newest frame (compensateMotion), its
// regions' orders are voted by the previous window's coordinates (trackOrders, splitByVotes),
// and its depth comes from a per-pixel cubic in the coordinate (geometric_depth.h's table for a
// period spanning the whole window) instead of the exact triangulation.
//
// Ownership and threading as ThreePhaseDecoder: one thread at a time; the decoder owns every
// output, result() borrows them until the next decode(). prepare() allocates; decode() on
// same-size frames does not.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/core/row_bands.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/depth.h"
#include "fringe/decode/geometric_depth.h"
#include "fringe/decode/order_track.h"
#include "fringe/decode/pattern_set.h"
#include "fringe/decode/response.h"
#include "fringe/decode/triangulation.h"
#include "fringe/decode/unwrap.h"
#include "fringe/decode/wrapped_phase.h"

namespace fringe::decode {

struct MetricDecodeOptions {
  PatternSetSpec patterns;          // the set the frames show; projector size from calibration
  float noise_threshold = 8.0f;     // minimum fringe amplitude, 8-bit grey levels
  double z_min = 400.0;             // working depth range, mm: nearer or farther is rejected;
  double z_max = 2000.0;            // z_min is also the geometric method's reference depth
  // Undo the phase error of the calibration's response (composed with the patterns'
  // pre-compensation) through a table (response.h); a linear chain costs nothing.
  bool correct_response = true;
  // The table's attenuation of the fringe's harmonics (response.h), Gaussian sigma in projector
  // pixels. Negative (the default): measured on the decode's own finest phase (each still
  // decode; a sliding window's first decode that has enough fringe pixels, then kept).
  double response_blur_px = -1.0;
  UnwrapOptions unwrap;             // the marker method's spatial unwrapping
  // Motion rule for sliding windows (decode with a motion reference): the window's phase is
  // compared with the previous window's (the same patterns one frame earlier, which share two
  // frames with it). A static pixel's phase changes by noise only; a pixel whose phase moved by
  // more than motion_reject_radians + 3.5 / B (B its fringe amplitude: three standard
  // deviations of the noise of the difference) moved within the window and gets no depth;
  // below that its confidence is scaled by 1 - change / threshold. Unlike comparing
  // intensities, this sees motion at every phase of the fringe.
  double motion_reject_radians = 0.06;
  // Calibration: stop at the absolute projector coordinate (result().coordinate, modulation,
  // texture), no triangulation and no depth range, so the rig needs only its image sizes.
  // Not for the geometric method, whose coordinate comes from the depth.
  bool coordinates_only = false;
  std::vector<std::string> check() const;
};

struct MetricTimings {
  double wrap_ms = 0, order_ms = 0, triangulate_ms = 0, cloud_ms = 0, total_ms = 0;
};

struct MetricResult {
  int width = 0, height = 0;
  Image<float> coordinate;  // absolute projector column (vertical fringes) or row; NaN = none
  Image<float> depth;       // Z, mm, camera frame; NaN = none
  Image<float> x, y;        // X, Y, mm, camera frame (x right, y down, z forward)
  Image<float> confidence;  // fringe amplitude / 127.5 grey levels, clamped to 1; 0 = none
  Image<float> wrapped;     // finest level's wrapped phase, radians
  Image<float> modulation;  // finest level's fringe amplitude, 8-bit grey levels
  Image<uint8_t> texture;
  Image<uint8_t> state;     // pixel_state: kUnwrapped where depth exists
  std::vector<CloudPoint> cloud_storage;  // camera frame, mm; first cloud_size valid
  std::size_t cloud_size = 0;
  uint64_t rejected_range = 0;   // outside the pattern or the depth range
  uint64_t rejected_no_marker = 0;  // marker method: in a region where no marker was found
  uint64_t rejected_discontinuity = 0;  // marker method: on a depth step between regions
  uint64_t rejected_motion = 0;     // the motion rule (decode with a motion reference)
  uint64_t rejected_track = 0;      // tracked method: a fringe away from the pixel's own prior
  int marker_regions = 0;           // marker method: regions unwrapped ...
  int marker_regions_resolved = 0;  // ... and those whose marker fixed their fringe order
  int marker_regions_refused = 0;   // ... and those a depth step runs through (no depth)
  int tracked_regions = 0;   // tracked method: regions whose order the previous frame gave or confirmed
  int tracking_refused = 0;  // ... and those refused: votes split, or against the marker
  MetricTimings timings;
};

// The smallest fringe period (projector pixels) for which the geometric method resolves every
// depth in [z_min, z_max] over the whole camera image: the largest disparity change there.
double geometricPeriodFor(const RigCalibration& rig, FringeOrientation coded_axis, double z_min,
                          double z_max);

// The marker spacing (PatternSetSpec::marker_spacing, fringes of `period`) that tells several
// stripes apart by the depth window [z_min, z_max]: a region's stripe is one of them, and the
// region's coordinate range in the window (per pixel, from the calibration) picks which. Stripes
// S P apart with S P >= 1.5 x the window's widest disparity range + one fringe leave no doubt
// inside the window and half a window's disparity beyond each end, where a surface is refused
// (no depth) rather than taken for one a stripe away. 0 where no spacing fits twice across the
// pattern (one stripe, in the middle).
int markerSpacingFor(const RigCalibration& rig, FringeOrientation coded_axis, double z_min, double z_max,
                     double period, int extent);

// The stripe families (PatternSetSpec::marker_families) for stripes `marker_spacing` fringes
// apart: kDefaultMarkerFamilies, fewer where two families' stripes would come closer than
// kMinFamilySpacing fringes; 1 for a single stripe (spacing 0). Three families put a stripe every
// 5.7 fringes for the built-in rig's window (17), so a face off the stripes, cut from the wall
// behind it by its outline, still meets one.
constexpr int kDefaultMarkerFamilies = 3;
constexpr int kMinFamilySpacing = 4;
int markerFamiliesFor(int marker_spacing);

// The tracked method's motion tile (camera pixels a side) for fringes of `period` projector
// pixels, from a prepared triangulator: the phase rate a pixel is compensated with is its tile's mean of this window's phase
// minus the previous window's (interpolated between tile centres), and that difference carries
// the motion's own ripple (up to the rate itself, twice per fringe), which a tile averages away
// only over enough of a fringe; the tile's spread of rates is one of the motion checks. The
// tile is the largest multiple of kMinMotionTile within kMotionTileFringes of the fringe period
// the camera sees at the middle of the view and the depth window (the built-in rig: a fringe is
// 12.5 camera px at 640x480, 8 px tiles; 22.5 px at 1280x1024, 16 px tiles), at most
// kMaxMotionTile. The 8 px tile at 1280x1024 (0.36 of a fringe) left the moving sphere's sides
// up to 0.2 rad/frame off: 0.11-0.19 % of its lit pixels more than 5 mm off, 0.01-0.07 % with
// 16. The price: the band along a moving outline where a tile sees both surfaces, and its
// pixels no depth, is a tile wide.
constexpr double kMotionTileFringes = 0.8;
constexpr int kMinMotionTile = 8;
constexpr int kMaxMotionTile = 32;
int motionTileFor(const Triangulator& triangulator, double z_min, double z_max, double period);

class MetricDecoder {
 public:
  // Checks the options against the calibration and precomputes per-pixel geometry.
  Status prepare(const RigCalibration& rig, const MetricDecodeOptions& options);
  // Depth window the geometric method can resolve at this period: [z_min, this]; infinite for
  // the other methods. Valid after prepare().
  double geometricMaxDepth() const { return geometric_max_depth_; }
  // Geometric method: the table its one-pass depth uses (fit error included).
  const GeometricDepthTable& geometricTable() const { return geometric_table_; }

  // Frames in pattern-set order (spec.frameCount() of them), camera-sized.
  Status decode(const std::vector<ImageView<const uint8_t>>& frames);
  Status decode(const std::vector<ImageView<const uint16_t>>& frames, int bit_depth);
  // Three-frame sets in a sliding window: also applies the motion rule (options). `newest` is
  // the window's newest frame (one of `frames`), `cycle_before` the frame with the same
  // pattern one cycle earlier. `newest_sequence`, where the caller numbers its frames: the
  // tracked method's motion reference (the window one frame earlier: these frames with the
  // newest replaced by cycle_before) is the previous decode's own wrapped phase when that
  // decode, on this decoder, was of the window whose newest frame is newest_sequence - 1, so
  // it is not computed twice. The caller promises that numbering: the same frames under the
  // same numbers (a pipeline's sliding window).
  static constexpr uint64_t kNoSequence = ~uint64_t(0);
  Status decode(const std::vector<ImageView<const uint8_t>>& frames, ImageView<const uint8_t> newest,
                ImageView<const uint8_t> cycle_before, uint64_t newest_sequence = kNoSequence);
  Status decode(const std::vector<ImageView<const uint16_t>>& frames, int bit_depth, ImageView<const uint16_t> newest,
                ImageView<const uint16_t> cycle_before, uint64_t newest_sequence = kNoSequence);

  // Tracked method: the link to the previous and next windows (order_track.h); null (the
  // default) decodes each window alone, as the marker method. Every decode() publishes to it
  // exactly once, an empty view when the window gave no coordinates. Not owned.
  void setOrderTrack(OrderTrackLink* link) { order_track_ = link; }
  // Threads for the row-independent passes of a decode (the wraps, the motion compensation,
  // depth): a window split across them decodes sooner. Results are the same bit for bit with
  // any number of bands. Null (the default): the caller's thread alone. Not owned; at most
  // kMaxBands threads.
  static constexpr int kMaxBands = 16;
  void setRowBands(RowBands* bands) { bands_ = bands && bands->threads() <= kMaxBands ? bands : nullptr; }

  // Exchanges the depth, confidence and texture images and the point storage with the
  // caller's (same-size buffers: no allocation), so results can go to pooled depth frames
  // without a copy. result() keeps the other fields.
  void swapOutputs(Image<float>& depth, Image<float>& confidence, Image<uint8_t>& texture,
                   std::vector<CloudPoint>& cloud);

  const MetricResult& result() const { return result_; }
  const MetricDecodeOptions& options() const { return options_; }
  const Triangulator& triangulator() const { return triangulator_; }
  // The response correction in use (identity when the chain is linear or correction is off),
  // for the finest level.
  const PhaseCorrection& phaseCorrection() const { return phase_correction_; }
  // The harmonic attenuation measured (response_blur_px < 0 and a non-linear chain), and the
  // one the tables use, projector pixels.
  const ResponseAttenuation& responseAttenuation() const { return attenuation_; }
  double responseBlurPx() const { return response_blur_px_; }
  // Tracked method: the side of the square tiles its motion compensation averages the phase
  // rate over, camera pixels (prepare() sizes it to the fringes: motionTileFor()).
  int motionTile() const { return motion_tile_; }

 private:
  template <typename T>
  Status decodeImpl(const std::vector<ImageView<const T>>& frames, float max_value, float saturation,
                    ImageView<const T> newest = {}, ImageView<const T> cycle_before = {},
                    uint64_t newest_sequence = kNoSequence);
  template <typename T>
  void grayOrders(const std::vector<ImageView<const T>>& frames);
  void separateDepthSteps();
  void markerCoordinates();
  void trackOrders(int regions);
  void splitByVotes();
  template <typename T>
  void compensateMotion(const std::vector<ImageView<const T>>& frames, ImageView<const T> cycle_before,
                        int newest_slot, float to_8bit);
  Status finishTracking(Status status);
  GeometricDepthOutputs depthOutputs();  // the result's images as the depth passes' outputs
  void reserveBuffers();                 // prepare(): the camera-sized buffers, faulted in
  // The response tables of every level for `blur_px` of harmonic attenuation.
  Status buildPhaseCorrections(double blur_px);
  Status prepareMarkerWindow();  // marker_window_middle_, marker_window_half_ (marker_spacing > 0), marker_family_
  int bandCount() const { return bands_ ? bands_->threads() : 1; }
  // body(band, first_row, last_row) over bandCount() bands of `rows` rows (RowBands::bandRows).
  template <typename Body>
  void forBands(int rows, Body&& body) {
    if (bandCount() > 1) bands_->run(rows, 1, body);
    else body(0, 0, rows);
  }
  // The geometric table's depth pass over row bands (from the wrapped phase, or from the
  // tracked method's coordinates), the cloud compacted in row order; the confidence scaled by
  // the motion factor where `motion` is set.
  GeometricDepthStats depthInBands(bool from_coordinate, ImageView<const float> input, bool motion);

  MetricDecodeOptions options_;
  bool prepared_ = false;
  RigCalibration rig_;
  Triangulator triangulator_;
  PhaseCorrection phase_correction_;            // finest level
  std::vector<PhaseCorrection> level_correction_;  // coarser levels (multi-frequency)
  ResponseModel chain_response_, chain_precompensation_;  // what the tables undo
  bool estimate_attenuation_ = false;
  ResponseAttenuation attenuation_;
  double response_blur_px_ = 0.0;
  GeometricDepthTable geometric_table_;  // geometric: the one-pass depth table
  double geometric_max_depth_ = 0.0;
  std::vector<double> levels_;
  MetricResult result_;
  std::vector<Image<float>> level_phase_;  // coarser levels' wrapped phase (multi-frequency)
  Image<float> scratch_modulation_;
  Image<float> motion_factor_;
  Image<float> previous_phase_;
  // Tracked method with a motion reference: this window's wrapped phase and state before the
  // motion compensation (which writes result_.wrapped/state from them); the next window's
  // motion reference when raw_sequence_ is its newest frame's sequence - 1.
  Image<float> raw_phase_;
  Image<uint8_t> raw_state_;
  uint64_t raw_sequence_ = kNoSequence;
  Image<uint8_t> scratch_texture_, scratch_state_;
  Image<int32_t> gray_index_;
  // Marker method: spatial unwrapping, region labels, per-region contrast profiles.
  // The spatial unwrapping runs in kUnwrapBands fixed row bands (the same regions whatever the
  // number of threads), side by side where there are threads, joined along their edges: a
  // region of one band and one of the other that touch take one numbering where their pixels
  // across the edge agree on the whole fringes between them; pixel pairs that do not agree are
  // removed, so no region spans the edge with two numberings.
  static constexpr int kUnwrapBands = 2;
  std::array<PhaseUnwrapper, kUnwrapBands> band_unwrappers_;
  std::array<UnwrapStats, kUnwrapBands> band_unwrap_stats_;
  Image<int32_t> region_of_;  // each unwrapped pixel's region within its band
  struct EdgePair {
    int32_t top, bottom, order;  // regions (bottom band's numbered after the top's); fringes
    bool operator<(const EdgePair& o) const {
      return top != o.top ? top < o.top : bottom != o.bottom ? bottom < o.bottom : order < o.order;
    }
  };
  std::vector<EdgePair> edge_pairs_, joins_;
  std::vector<int32_t> join_parent_, join_offset_;
  void blockBrightnessSteps();  // step_barrier_; before unwrapInBands
  void unwrapInBands();
  void joinUnwrapBands(int edge_row);
  Image<float> unwrapped_;
  Image<int32_t> labels_;
  Image<uint8_t> step_edge_;  // marker method: pixels on a suspected depth step
  Image<uint8_t> step_barrier_;  // pixels of a brightness step, removed before the unwrapping
  std::vector<uint8_t> barrier_rows_;  // per row: any step_barrier_ pixel
  std::vector<uint8_t> barrier_scratch_;  // per band: two rows of per-column flags
  std::vector<std::pair<int32_t, int32_t>> cut_edges_;  // (pixel, stride to its neighbour)
  std::vector<uint32_t> leaky_cuts_;                     // per region
  std::vector<uint8_t> region_refused_;                  // per region: a depth step runs through
  // Tracked method: the link, whether this decode published, the per-region vote.
  OrderTrackLink* order_track_ = nullptr;
  RowBands* bands_ = nullptr;
  bool published_ = false;
  // Per region: the votes' Boyer-Moore candidate and weight, how many voted and how many for
  // the candidate; band_votes_ holds each row band's share (bands x regions), merged in band
  // order into these (a strict majority of the whole survives any split, so the decisions do
  // not depend on the band count).
  struct RegionVote {
    int64_t candidate = 0;
    uint32_t weight = 0, total = 0, support = 0;
  };
  std::vector<RegionVote> region_vote_, band_votes_;
  std::vector<uint8_t> region_split_;
  std::vector<int32_t> patch_pixels_;
  Image<int32_t> pixel_vote_;  // tracked method: each pixel's voted order (INT32_MIN: none)
  ImageView<const float> track_previous_;  // during markerCoordinates(): the prior, if any
  // Tracked method's motion compensation: per tile (motion_tile_ pixels a side), the phase
  // rate's mean and spread.
  int motion_tile_ = kMinMotionTile;
  std::vector<float> tile_sum_, tile_square_, tile_count_;
  std::vector<float> column_sum_, column_square_, column_count_;  // a tile row's, per column
  std::vector<float> row_rate_;                // a row's rates between tile rows, per tile
  std::vector<float> omega_row_, spread_row_;  // ... and per pixel
  Image<uint8_t> compensated_state_;
  // separateDepthSteps(): each row's suspected steps, whether a row has any, and each row
  // band's cut edges (concatenated in band order into cut_edges_).
  Image<uint8_t> step_suspect_;
  std::vector<uint8_t> row_has_steps_, row_has_edges_;
  std::array<std::vector<std::pair<int32_t, int32_t>>, kMaxBands> band_cut_edges_;
  std::array<std::vector<std::pair<int32_t, int32_t>>, kMaxBands> band_barrier_edges_;  // blockBrightnessSteps'
  struct Run {
    int32_t y, x_begin, x_end, parent;  // a row run of unwrapped pixels; union-find parent
  };
  std::vector<Run> runs_;
  // markerCoordinates(): each row band's runs (parents local to the band), each run's region,
  // and each band's share of the regions' fringe ranges (bands x regions).
  std::array<std::vector<Run>, kMaxBands> band_runs_;
  std::vector<int32_t> run_region_;
  std::vector<std::pair<int32_t, int32_t>> band_bin_range_;
  // The runs of rows [y0, y1) (runs_ is in raster order).
  std::pair<std::vector<Run>::const_iterator, std::vector<Run>::const_iterator> runsOfRows(int y0, int y1) const;
  std::vector<int32_t> run_label_;
  std::vector<int32_t> label_stack_;
  std::vector<int32_t> region_first_bin_, region_bin_min_, region_bin_max_;
  std::vector<int64_t> region_order_;
  std::vector<int64_t> bin_ratio_sum_, band_bin_sum_;  // B/A, fixed point 2^-24; per band
  std::vector<uint32_t> bin_count_, band_bin_count_;
  // Several marker stripes (marker_spacing > 0): per pixel the middle of the coordinate range
  // the depth window allows, and the widest half range; per region (and band) the sum of its
  // pixels' offsets, window middle - relative coordinate (fixed point 2^-8 px, so the bands'
  // sums merge exactly), and their count. A region's order puts its mean offset at the middle.
  // Per stripe family: PatternSetSpec::markerFringes(family), kept: no allocation per window.
  std::vector<std::vector<int>> marker_fringes_;
  // Several stripe families: per pixel the family of the band that lights it at every depth of
  // the window, kNoFamily where that differs or lies within kMarkerBandMargin of a band's edge
  // (such pixels enter no family's contrast profile).
  static constexpr uint8_t kNoFamily = 255;
  static constexpr double kMarkerBandMargin = 2.0;  // projector pixels
  Image<uint8_t> marker_family_;
  Image<float> marker_window_middle_;
  double marker_window_half_ = 0.0;
  std::vector<int64_t> region_offset_sum_, band_offset_sum_;
  std::vector<uint64_t> region_offset_count_, band_offset_count_;
};

}  // namespace fringe::decode
