// ThreePhaseDecoder: the stages of decoder.h in order, timed, on reused buffers.
#include "fringe/decode/decoder.h"

#include <cmath>
#include <sstream>

#include "fringe/core/clock.h"

namespace fringe::decode {

std::vector<std::string> DecodeOptions::check() const {
  std::vector<std::string> problems;
  if (!std::isfinite(noise_threshold) || noise_threshold < 0.0f || noise_threshold > 255.0f) {
    problems.push_back("noise threshold must be 0..255 grey levels");
  }
  if (saturation_level && (!std::isfinite(*saturation_level) || *saturation_level <= 0.0f)) {
    problems.push_back("saturation level must be a positive number of grey levels");
  }
  if (erode_pixels < 0 || erode_pixels > 16) problems.push_back("erosion must be 0..16 pixels");
  for (auto& p : unwrap.check()) problems.push_back(p);
  SeedDepthModel model{zscale, zskew, FringeOrientation::kVertical};
  for (auto& p : model.check()) problems.push_back(p);
  return problems;
}

ThreePhaseDecoder::ThreePhaseDecoder(DecodeOptions options) : options_(std::move(options)) {}

Status ThreePhaseDecoder::decode(const FrameTriplet<uint8_t>& frames, const uint8_t* rgb) {
  return decodeImpl(frames, 255.0f, rgb);
}

Status ThreePhaseDecoder::decode(const FrameTriplet<uint16_t>& frames, int bit_depth,
                                 const uint8_t* rgb) {
  if (bit_depth < 9 || bit_depth > 16) {
    return invalidArgument("16-bit frames must hold 9..16 significant bits");
  }
  return decodeImpl(frames, float((1u << bit_depth) - 1u), rgb);
}

template <typename T>
Status ThreePhaseDecoder::decodeImpl(const FrameTriplet<T>& frames, float max_value,
                                     const uint8_t* rgb) {
  const int width = frames[0].width();
  const int height = frames[0].height();
  if (frames[0].empty()) return badInput("frame 1 is empty");
  for (int i = 1; i < 3; ++i) {
    if (frames[std::size_t(i)].width() != width || frames[std::size_t(i)].height() != height) {
      std::ostringstream m;
      m << "frame " << i + 1 << " is " << frames[std::size_t(i)].width() << "x"
        << frames[std::size_t(i)].height() << " but frame 1 is " << width << "x" << height;
      return badInput(m.str());
    }
  }
  if (width < 3 || height < 3) return badInput("frames must be at least 3x3 pixels");

  DecodeResult& r = result_;
  r.width = width;
  r.height = height;
  r.wrapped.reset(width, height);
  r.modulation.reset(width, height);
  r.texture.reset(width, height);
  r.state.reset(width, height);
  r.unwrapped.reset(width, height);
  r.depth.reset(width, height);
  if (r.cloud_storage.size() < r.wrapped.pixelCount()) r.cloud_storage.resize(r.wrapped.pixelCount());

  Stopwatch total;
  Stopwatch lap;
  WrapParams params;
  params.noise_threshold = options_.noise_threshold;
  params.saturation_level = options_.saturation_level.value_or(max_value);
  params.to_8bit = 255.0f / max_value;
  r.wrap_stats = wrapPhase(frames, params,
                           {r.wrapped.view(), r.modulation.view(), r.texture.view(), r.state.view()});
  r.timings.wrap_ms = lap.lapMs();

  const uint64_t pixels = r.wrapped.pixelCount();
  if (r.wrap_stats.saturated + r.wrap_stats.dark >= pixels) {
    std::ostringstream m;
    m.precision(3);
    if (r.wrap_stats.dark > 0) {
      m << "no pixel has a fringe amplitude above the noise threshold (strongest "
        << r.wrap_stats.max_modulation << " grey levels, threshold " << options_.noise_threshold
        << "); the frames are too dark or show no fringes";
    } else {
      m << "every pixel is saturated; lower the camera exposure or projector brightness";
    }
    return badInput(m.str());
  }

  // Orientation and direction: from the options, else from the phase itself.
  r.orientation_detected = !options_.orientation.has_value();
  r.direction_detected = !options_.direction.has_value();
  if (r.orientation_detected) {
    const FringeAnalysis a = analyseFringes(r.wrapped.cview(), r.state.cview());
    r.orientation = a.orientation;
    r.direction = options_.direction.value_or(a.direction);
  } else {
    r.orientation = *options_.orientation;
    r.direction = r.direction_detected
                      ? detectShiftDirection(r.wrapped.cview(), r.state.cview(), r.orientation)
                      : *options_.direction;
  }
  if (r.direction == ShiftDirection::kReverse) negatePhase(r.wrapped.view());
  if (options_.erode_pixels > 0) {
    scratch_.reset(width, height);
    erodeValid(r.state.view(), options_.erode_pixels, scratch_.view());
  }
  r.timings.analyse_ms = lap.lapMs();

  int best_index = -1;
  if (options_.unwrap.mode == UnwrapMode::kQuality) {
    best_index = rankPixelQuality(r.wrapped.cview(), r.modulation.cview(), r.state.view());
  }
  r.timings.quality_ms = lap.lapMs();

  unwrapper_.unwrap(r.wrapped.cview(), r.modulation.cview(), r.state.view(), best_index,
                    options_.unwrap, r.unwrapped.view(), &r.unwrap_stats);
  r.timings.unwrap_ms = lap.lapMs();

  const SeedDepthModel model{options_.zscale, options_.zskew, r.orientation};
  r.cloud_size = computeSeedDepth(r.unwrapped.view(), r.state.cview(), r.texture.cview(), rgb,
                                  model, r.depth.view(), r.cloud_storage.data());
  r.timings.depth_ms = lap.lapMs();
  r.timings.total_ms = total.elapsedMs();
  if (r.cloud_size == 0) {
    return badInput("no region of valid pixels is large enough to unwrap (minimum " +
                    std::to_string(options_.unwrap.min_region_pixels) + " pixels)");
  }
  return Status::ok();
}

}  // namespace fringe::decode
