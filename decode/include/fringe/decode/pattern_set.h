// Pattern sets for absolute (metric) decoding, and what each frame of a set is.
//
//   kGeometric       3 frames: the three-phase set. The fringe order of every pixel comes from
//                    the calibrated geometry and the nearest working depth (An, Hyun & Zhang
//                    2016), so a plain three-frame sequence stays absolute at video rate.
//   kGrayCode        3 phase frames, then G + 1 Gray-code frames (MSB first), G =
//                    ceil(log2(periods across the pattern)), each followed by its inverse when
//                    gray_inverse (else the phase frames' mean is the threshold). The extra
//                    (finest, half-period) bit is the complementary code: with it a stripe edge
//                    misread by up to a quarter period still gives the right fringe order.
//   kMultiFrequency  3 frames per period in `periods`, coarsest first; the coarsest must cover
//                    the whole pattern (one fringe or less), each finer level is unwrapped
//                    against the one before (hierarchical temporal unwrapping).
//   kMarker          3 frames: the three-phase set with embedded marker stripes, each one
//                    period wide, where the fringe contrast is kMarkerContrast: one in the
//                    middle (markerFringe()), or with marker_spacing S one every S fringes
//                    (markerFringes()). The decoder unwraps spatially (quality-guided flood
//                    fill) and finds a stripe in each region's contrast profile (B/A, which
//                    albedo, shading and ambient light leave alone): its place gives the
//                    region's fringe order, up to which stripe it is where there are several;
//                    the depth window tells those apart (S P wider than the disparity range
//                    of the window, markerSpacingFor()), so a surface anywhere in the
//                    projector's image finds a stripe, not only the one the middle stripe crosses.
//                    Regions that do not see the marker get no depth. Spatial unwrapping cannot
//                    cross a depth step that shifts the phase by more than half a fringe, so
//                    regions are cut where neighbours differ as no smooth surface does (phase
//                    slope, brightness), and a region a cut runs through without separating it
//                    (the step's jump a whole number of fringes along a stretch) is refused:
//                    no depth rather than one fringe order for two surfaces.
//   kTracked         3 frames: the marker set, decoded as a stream (order_track.h): each
//                    region's fringe order comes from the previous depth frame's coordinates
//                    (temporal tracking: a surface moves a small part of a fringe per frame),
//                    or from the marker where tracking has none yet; a disagreement between
//                    the two, or among the votes, leaves the region without depth. Decoded one
//                    window alone it is the marker method.
// The phase frames follow patterns.h: value 0.5 + 0.5 cos(2 pi u / P - (k - 1) 2 pi / 3), whose
// decoded phase is -2 pi u / P; u is the projector column (vertical fringes) or row.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/types.h"

namespace fringe::decode {

enum class AbsoluteMethod { kGeometric, kGrayCode, kMultiFrequency, kMarker, kTracked };

// Methods whose set carries the marker stripe (kMarker, kTracked).
constexpr bool hasMarker(AbsoluteMethod method) {
  return method == AbsoluteMethod::kMarker || method == AbsoluteMethod::kTracked;
}

// Fringe contrast inside the marker stripe of a kMarker set, relative to the rest.
constexpr double kMarkerContrast = 0.5;
// The closest marker stripes may be (fringes): a stripe is found against its two neighbours.
constexpr int kMinMarkerSpacing = 4;
// Projector rows (columns, for horizontal fringes) of one band of a stripe family (see
// PatternSetSpec::marker_families).
constexpr int kMarkerBandPixels = 32;
constexpr int kMaxMarkerFamilies = 4;
const char* toString(AbsoluteMethod method);
std::optional<AbsoluteMethod> parseAbsoluteMethod(std::string_view text);

struct PatternSetSpec {
  AbsoluteMethod method = AbsoluteMethod::kGeometric;
  FringeOrientation orientation = FringeOrientation::kVertical;
  int projector_width = 1280;
  int projector_height = 800;
  double period = 20.0;          // finest fringe period, projector pixels
  std::vector<double> periods;   // multi-frequency, coarsest first; empty: defaultPeriods()
  bool gray_inverse = true;
  // kMarker, kTracked: fringes from one marker stripe to the next; 0: one stripe, in the middle.
  // Several stripes are told apart by the depth window (see markerSpacingFor()).
  int marker_spacing = 0;
  // Stripe families F (1..kMaxMarkerFamilies; more than 1 needs a marker_spacing of at least
  // 2 F): the pattern is cut across its fringes into bands of kMarkerBandPixels, band b showing
  // family b mod F, whose stripes lie round(j S / F) fringes after family 0's (markerFringes(j)).
  // Every family alone has stripes S apart, told apart by the depth window as one family is;
  // together they put a stripe every S / F fringes, so a surface narrower than S fringes but
  // wider than S / F and taller than F bands (a face off the stripes, cut from the wall behind
  // it by its outline) still meets one.
  int marker_families = 1;
  // Response the sinusoids are pre-compensated for: each value p is sent as
  // precompensation.inverse(p), so a projector with that response emits the pure sinusoid.
  ResponseModel precompensation;

  std::vector<std::string> check() const;
  int extent() const { return orientation == FringeOrientation::kVertical ? projector_width : projector_height; }
  int grayBits() const;                 // G + 1
  int markerFringe() const;             // kMarker, kTracked: the middle stripe covers [n P, (n + 1) P), n this
  // Every stripe's n of family `family`, ascending (family 0: markerFringe() among them).
  std::vector<int> markerFringes(int family = 0) const;
  // The family of the band holding projector row (column, for horizontal fringes) `cross`.
  int markerFamilyAt(int cross) const {
    return marker_families > 1 ? (cross / kMarkerBandPixels) % marker_families : 0;
  }
  std::vector<double> levels() const;   // periods in use, coarsest first (one entry unless multi)
  int frameCount() const;
  std::string frameName(int index) const;  // e.g. "phase-1", "gray-3", "gray-3-inverse", "p128-2"
};

// Coarsest 1.1x the extent, finest `period`, three levels spaced geometrically.
std::vector<double> defaultPeriods(int extent, double period);

// Every frame of the set as values 0..1 at projector resolution.
Result<std::vector<Image<float>>> generatePatternSet(const PatternSetSpec& spec);

// A pattern of intensities in [0, 1] as the 8-bit image a projector shows: clamped, then
// rounded to the nearest of 0..255 (the one quantisation every projector output and pattern
// file uses).
Image<uint8_t> quantizePattern(const Image<float>& pattern);
std::vector<Image<uint8_t>> quantizePatterns(const std::vector<Image<float>>& patterns);

// Pattern value for one sinusoid frame (step 0..2) of period `period` at coordinate u,
// pre-compensated for `precompensation`.
double sinusoidValue(double u, double period, int step, const ResponseModel& precompensation);

}  // namespace fringe::decode
