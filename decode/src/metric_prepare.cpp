// MetricDecoder: options, the per-rig preparation (tables, the marker window, every buffer the
// video loop reuses) and the period and stripe-spacing rules (see metric_decoder.h; the decode
// itself in metric_decoder.cpp).
#include "fringe/decode/metric_decoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "fringe/decode/types.h"
#include "metric_decoder_internal.h"

namespace fringe::decode {

using detail::kNaN;

std::vector<std::string> MetricDecodeOptions::check() const {
  std::vector<std::string> problems = patterns.check();
  for (auto& p : unwrap.check()) problems.push_back("unwrapping: " + p);
  if (!std::isfinite(noise_threshold) || noise_threshold < 0.0f || noise_threshold > 255.0f) {
    problems.push_back("noise threshold must be 0..255 grey levels");
  }
  if (!(std::isfinite(z_min) && z_min >= 1e-3 && z_min <= 1e7))
    problems.push_back("z-min must be a depth of 0.001..1e7 mm");
  if (!(std::isfinite(z_max) && z_max <= 1e7))
    problems.push_back("z-max must be a depth of at most 1e7 mm");
  else if (!(z_max > z_min))
    problems.push_back("z-max must be greater than z-min");
  if (!(response_blur_px < 0.0 || response_blur_px <= 50.0))
    problems.push_back("the response's harmonic blur must be 0..50 projector pixels (negative: measured)");
  if (coordinates_only && patterns.method == AbsoluteMethod::kGeometric)
    problems.push_back("the geometric method has no projector coordinate without depth: use gray or multi");
  return problems;
}

double geometricPeriodFor(const RigCalibration& rig, FringeOrientation coded_axis, double z_min,
                          double z_max) {
  Triangulator t;
  if (!t.prepare(rig, coded_axis).isOk()) return std::numeric_limits<double>::infinity();
  double widest = 0.0;
  for (int y = 0; y < rig.camera.height; y += 8) {
    for (int x = 0; x < rig.camera.width; x += 8) {
      widest = std::max(widest, std::fabs(t.coordinateAtDepth(x, y, z_max) - t.coordinateAtDepth(x, y, z_min)));
    }
  }
  return widest;
}

int markerFamiliesFor(int marker_spacing) {
  if (marker_spacing <= 0) return 1;
  return std::clamp(marker_spacing / kMinFamilySpacing, 1, kDefaultMarkerFamilies);
}

int markerSpacingFor(const RigCalibration& rig, FringeOrientation coded_axis, double z_min, double z_max,
                     double period, int extent) {
  const double span = geometricPeriodFor(rig, coded_axis, z_min, z_max);
  if (!std::isfinite(span) || !(period > 0)) return 0;
  // 1.05: the span above is sampled every 8 camera pixels; the decoder measures it exactly.
  const int spacing = std::max(kMinMarkerSpacing, int(std::ceil((1.5 * 1.05 * span + period) / period)));
  return 2.0 * spacing * period <= extent ? spacing : 0;
}

int motionTileFor(const Triangulator& triangulator, double z_min, double z_max, double period) {
  if (!triangulator.prepared() || !(period > 0.0)) return kMinMotionTile;
  // Projector pixels per camera pixel across the fringes, at the view's middle and the middle
  // of the window (a central difference over a few pixels: the coordinate is smooth there).
  const int x = triangulator.rig().camera.width / 2, y = triangulator.rig().camera.height / 2, d = 4;
  const double z = 0.5 * (z_min + z_max);
  const double gx = (triangulator.coordinateAtDepth(x + d, y, z) - triangulator.coordinateAtDepth(x - d, y, z)) / (2 * d);
  const double gy = (triangulator.coordinateAtDepth(x, y + d, z) - triangulator.coordinateAtDepth(x, y - d, z)) / (2 * d);
  const double per_camera_pixel = std::hypot(gx, gy);
  if (!std::isfinite(per_camera_pixel) || per_camera_pixel <= 0.0) return kMinMotionTile;
  // Whole multiples of kMinMotionTile (even, as the interpolation between tile centres needs),
  // so a rig whose fringes are under 2 kMinMotionTile / kMotionTileFringes camera px keeps the
  // tile the motion limits were tuned with.
  const double tile = kMotionTileFringes * period / per_camera_pixel;
  return std::clamp(kMinMotionTile * int(std::floor(tile / kMinMotionTile)), kMinMotionTile, kMaxMotionTile);
}

Status MetricDecoder::prepare(const RigCalibration& rig, const MetricDecodeOptions& options) {
  options_ = options;
  options_.patterns.projector_width = rig.projector.width;
  options_.patterns.projector_height = rig.projector.height;
  if (auto problems = options_.check(); !problems.empty()) return invalidArgument(joinProblems(problems));
  rig_ = rig;
  prepared_ = false;
  if (!options_.coordinates_only) FRINGE_RETURN_IF_ERROR(triangulator_.prepare(rig, options_.patterns.orientation));
  levels_ = options_.patterns.levels();
  chain_response_ = options_.correct_response ? rig.response : ResponseModel{};
  chain_precompensation_ = options_.correct_response ? options_.patterns.precompensation : ResponseModel{};
  attenuation_ = {};
  FRINGE_RETURN_IF_ERROR(buildPhaseCorrections(std::max(0.0, options_.response_blur_px)));
  estimate_attenuation_ = options_.response_blur_px < 0.0 && !phase_correction_.isIdentity();
  geometric_max_depth_ = std::numeric_limits<double>::infinity();
  if (options_.patterns.method == AbsoluteMethod::kTracked && !options_.coordinates_only) {
    // The tracked method's depth from its absolute coordinate: the geometric table for a period
    // that spans the whole window (one table interval holds every depth of it), so depth costs
    // a cubic per pixel instead of the exact triangulation.
    const double span = geometricPeriodFor(rig, options_.patterns.orientation, options_.z_min, options_.z_max);
    auto table = buildGeometricDepthTable(triangulator_, std::max(3.0, std::ceil(1.05 * span) + 2.0),
                                          options_.patterns.extent(), options_.z_min, options_.z_max);
    if (!table) return table.status();
    geometric_table_ = std::move(table.value());
  }
  motion_tile_ = options_.patterns.method == AbsoluteMethod::kTracked && !options_.coordinates_only
                     ? motionTileFor(triangulator_, options_.z_min, options_.z_max, levels_.back())
                     : kMinMotionTile;
  if (options_.patterns.method == AbsoluteMethod::kGeometric) {
    auto table = buildGeometricDepthTable(triangulator_, levels_.back(), options_.patterns.extent(), options_.z_min,
                                          options_.z_max);
    if (!table) return table.status();
    geometric_table_ = std::move(table.value());
    geometric_max_depth_ = geometric_table_.max_depth;
  }
  marker_fringes_.clear();
  for (int family = 0; family < options_.patterns.marker_families; ++family)
    marker_fringes_.push_back(options_.patterns.markerFringes(family));
  marker_window_middle_ = {};
  marker_window_half_ = 0.0;
  if (hasMarker(options_.patterns.method) && options_.patterns.marker_spacing > 0) {
    FRINGE_RETURN_IF_ERROR(prepareMarkerWindow());
  }
  if (hasMarker(options_.patterns.method)) {
    // The per-region and per-run work lists, sized for far more regions and runs than a frame
    // has, so the video loop does not grow them (the unwrapper keeps its own).
    constexpr std::size_t kRegions = 8192;
    runs_.reserve(std::size_t(rig.camera.height) * 32);
    run_label_.reserve(runs_.capacity());
    run_region_.reserve(runs_.capacity());
    band_bin_range_.reserve(2 * kRegions);
    for (auto* v : {&region_first_bin_, &region_bin_min_, &region_bin_max_}) v->reserve(kRegions);
    leaky_cuts_.reserve(kRegions);
    region_vote_.reserve(kRegions);
    band_votes_.reserve(2 * kRegions);
    row_has_steps_.reserve(std::size_t(rig.camera.height));
    row_has_edges_.reserve(std::size_t(rig.camera.height));
    region_order_.reserve(2 * kRegions);
    region_refused_.reserve(kRegions);
    region_split_.reserve(kRegions);
    for (auto* v : {&region_offset_sum_, &band_offset_sum_}) v->reserve(2 * kRegions);
    for (auto* v : {&region_offset_count_, &band_offset_count_}) v->reserve(2 * kRegions);
  }
  reserveBuffers();
  prepared_ = true;
  return Status::ok();
}

Status MetricDecoder::prepareMarkerWindow() {
  const PatternSetSpec& spec = options_.patterns;
  if (options_.coordinates_only) FRINGE_RETURN_IF_ERROR(triangulator_.prepare(rig_, spec.orientation));
  const int w = rig_.camera.width, h = rig_.camera.height;
  marker_window_middle_.reset(w, h);
  double half = 0.0;
  for (int y = 0; y < h; ++y) {
    float* middle = marker_window_middle_.row(y);
    for (int x = 0; x < w; ++x) {
      const double near = triangulator_.coordinateAtDepth(x, y, options_.z_min);
      const double far = triangulator_.coordinateAtDepth(x, y, options_.z_max);
      if (!std::isfinite(near) || !std::isfinite(far)) {
        middle[x] = kNaN;
        continue;
      }
      middle[x] = float(0.5 * (near + far));
      half = std::max(half, 0.5 * std::fabs(near - far));
    }
  }
  marker_window_half_ = half;
  // The stripe family of each pixel: the band of the projector row (column) that lights it, the
  // same at the window's near end, middle and far end and clear of the band's edges.
  const int families = spec.marker_families;
  if (families > 1) {
    marker_family_.reset(w, h);
    const bool vertical = spec.orientation == FringeOrientation::kVertical;
    for (int y = 0; y < h; ++y) {
      uint8_t* family = marker_family_.row(y);
      for (int x = 0; x < w; ++x) {
        int found = -1;
        for (const double z : {options_.z_min, 0.5 * (options_.z_min + options_.z_max), options_.z_max}) {
          const Eigen::Vector2d p = triangulator_.projectorPixelAtDepth(x, y, z);
          const double cross = vertical ? p.y() : p.x();
          const double limit = vertical ? spec.projector_height : spec.projector_width;
          const double in_band = cross + 0.5 - std::floor((cross + 0.5) / kMarkerBandPixels) * kMarkerBandPixels;
          if (!std::isfinite(cross) || cross < -0.5 || cross >= limit - 0.5 || in_band < kMarkerBandMargin ||
              in_band > kMarkerBandPixels - kMarkerBandMargin) {
            found = -2;
            break;
          }
          const int f = spec.markerFamilyAt(int(std::floor(cross + 0.5)));
          if (found == -1) found = f;
          if (found != f) {
            found = -2;
            break;
          }
        }
        family[x] = found >= 0 ? uint8_t(found) : kNoFamily;
      }
    }
  } else {
    marker_family_ = Image<uint8_t>();
  }
  // Stripes D = S P apart: inside the window a region's mean offset is within H of its true
  // order's, and the next stripe's is D - H away; refusing beyond H + P/2 needs D >= 3 H + P to
  // keep a surface up to a half window past either end from being taken for another stripe's.
  const double distance = spec.marker_spacing * levels_.back();
  if (distance < 3.0 * half + levels_.back()) {
    std::ostringstream m;
    m << "marker stripes " << spec.marker_spacing << " fringes apart are too close for the depth window "
      << options_.z_min << "-" << options_.z_max << " mm: it spans " << 2.0 * half
      << " projector px, so they need at least " << int(std::ceil((3.0 * half + levels_.back()) / levels_.back()))
      << " fringes (a set made for a narrower window, or the wrong marker spacing)";
    return invalidArgument(m.str());
  }
  return Status::ok();
}

Status MetricDecoder::buildPhaseCorrections(double blur_px) {
  response_blur_px_ = blur_px;
  auto tableFor = [&](double period) {
    return PhaseCorrection::build(chain_response_, chain_precompensation_,
                                  std::min(PhaseCorrection::kMaxBlurPeriods, blur_px / period));
  };
  auto fine = tableFor(levels_.back());
  if (!fine) return fine.status();
  phase_correction_ = std::move(fine.value());
  level_correction_.resize(levels_.size() - 1);
  for (std::size_t level = 0; level + 1 < levels_.size(); ++level) {
    auto table = tableFor(levels_[level]);
    if (!table) return table.status();
    level_correction_[level] = std::move(table.value());
  }
  return Status::ok();
}

// Every camera-sized buffer the method's decode uses, allocated (and so faulted in: see
// Image::reset) here rather than by the first window, which a live pipeline would see late.
void MetricDecoder::reserveBuffers() {
  const int w = rig_.camera.width, h = rig_.camera.height;
  MetricResult& r = result_;
  for (Image<float>* img : {&r.coordinate, &r.depth, &r.x, &r.y, &r.confidence, &r.wrapped, &r.modulation})
    img->reset(w, h);
  r.texture.reset(w, h);
  r.state.reset(w, h);
  if (r.cloud_storage.size() < r.depth.pixelCount()) r.cloud_storage.resize(r.depth.pixelCount());
  const AbsoluteMethod method = options_.patterns.method;
  if (method == AbsoluteMethod::kTracked || method == AbsoluteMethod::kGeometric || hasMarker(method)) {
    // The sliding window's motion reference (and the tracked method's compensation).
    for (Image<float>* img : {&previous_phase_, &scratch_modulation_, &motion_factor_}) img->reset(w, h);
    scratch_texture_.reset(w, h);
    scratch_state_.reset(w, h);
  }
  if (method == AbsoluteMethod::kTracked) {
    raw_phase_.reset(w, h);
    raw_state_.reset(w, h);
    compensated_state_.reset(w, h);
    pixel_vote_.reset(w, h);
  }
  if (hasMarker(method)) {
    unwrapped_.reset(w, h);
    labels_.reset(w, h);
    step_edge_.reset(w, h);
    step_barrier_.reset(w, h);
    barrier_rows_.reserve(std::size_t(h));
    barrier_scratch_.resize(2 * std::size_t(w) * std::size_t(kMaxBands));
    step_suspect_.reset(w, h);
    region_of_.reset(w, h);
    edge_pairs_.reserve(std::size_t(w));
    joins_.reserve(std::size_t(w));
  }
}

}  // namespace fringe::decode
