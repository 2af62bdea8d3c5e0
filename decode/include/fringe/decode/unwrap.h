// Spatial phase unwrapping over the valid pixels of a wrapped-phase map.
//
// Both modes grow each connected region of valid pixels from its best pixel (lowest badness,
// see quality.h), never from a fixed point such as the image centre, and unwrap every region.
// A pixel is unwrapped against the neighbour that reached it, with its fringe order chosen so
// the two differ by less than pi. Within a horizontal run the order is carried from pixel to
// pixel as an integer, so runs cost a few cycles per pixel.
//
//  - kQuality: multilevel quality-guided (after Zhang, Li & Yau 2007). Valid pixels are split
//    into `levels` bands of badness, band_radians wide (the last band takes the rest); the
//    fill covers band 0 before it enters band 1, and so on, so paths run through reliable
//    pixels first and noisy pixels are reached last, from reliable neighbours. The bands are
//    absolute, not quantiles: pixels whose badness is far below the pi that breaks unwrapping
//    are equally safe, share band 0 and are filled in long runs.
//  - kFast: one band: a scan-line (span) flood fill in row runs, the same path rules without
//    the ordering. Needs no ranking pass.
//
// Regions smaller than min_region_pixels are removed (state kRemoved). Ownership: the
// unwrapper owns its work stacks and keeps their capacity between calls, so steady-state
// decoding of same-size frames does not allocate.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/decode/quality.h"

namespace fringe::decode {

enum class UnwrapMode { kQuality, kFast };
const char* toString(UnwrapMode mode);

struct UnwrapOptions {
  UnwrapMode mode = UnwrapMode::kQuality;
  int levels = 6;               // quality bands, 2..16 (kQuality only)
  double band_radians = 0.3;    // width of each band in badness, radians (kQuality only)
  int min_region_pixels = 64;   // smaller regions are dropped as noise; 1 keeps everything
  std::vector<std::string> check() const;
};

struct RegionInfo {
  int seed_x = 0;
  int seed_y = 0;
  uint64_t pixels = 0;
  bool kept = true;
};

struct UnwrapStats {
  std::vector<RegionInfo> regions;  // kept and removed, in the order they were found
  uint64_t unwrapped_pixels = 0;
  uint64_t removed_pixels = 0;
  int regions_kept = 0;
};

class PhaseUnwrapper {
 public:
  // Unwraps in place over `state`: on return every unwrapped pixel has state kUnwrapped and
  // its phase (radians) in `unwrapped`; other pixels of `unwrapped` are left untouched.
  // For kQuality, `state` must hold ranked badness (rankPixelQuality) and `best_index` the
  // best pixel it returned; for kFast any valid codes and best_index -1 (a strong pixel is
  // then picked by fringe amplitude).
  // `region_of`, where given (the image's size): each unwrapped pixel gets the index of its
  // region in the stats' region list (other pixels are left untouched).
  void unwrap(ImageView<const float> wrapped, ImageView<const float> modulation,
              ImageView<uint8_t> state, int best_index,
              const UnwrapOptions& options, ImageView<float> unwrapped, UnwrapStats* stats,
              ImageView<int32_t> region_of = {});

 private:
  struct Seed {
    int32_t index;
    float reference;  // unwrapped phase of the neighbour that reached it; NaN at a region seed
  };
  struct Run {
    int32_t y, x_begin, x_end;  // inclusive
  };

  uint64_t fillRegion(int seed_index);
  uint64_t processLevel(int level);
  void pushDeferred(int index, float reference);
  int findBestInRegion(int start_index, uint64_t* pixels);

  // Borrowed for the length of unwrap().
  ImageView<const float> wrapped_;
  ImageView<const float> modulation_;
  ImageView<uint8_t> state_;
  ImageView<float> unwrapped_;
  int width_ = 0;
  int height_ = 0;

  int level_count_ = 1;
  int current_level_ = 0;
  std::array<uint8_t, 256> threshold_{};  // threshold_[k]: highest badness allowed at level k
  std::array<uint8_t, 256> level_of_{};   // band of each badness value
  std::vector<Seed> stacks_[16];
  std::vector<Run> runs_;
  std::vector<Run> label_runs_;
  std::vector<int32_t> label_stack_;
  Image<uint32_t> stamps_;
  uint32_t stamp_ = 0;
};

// The inner loop of both modes: unwraps the inclusive run [begin, end] of one row so that pixel
// `seed` gets fringe order `seed_order` (unwrapped = wrapped + 2*pi*order) and the order changes
// by one wherever two neighbouring wrapped phases differ by more than pi. unwrapRunReference
// is the scalar definition; unwrapRun the SIMD path (the same orders, so the same phases up to
// float contraction of wrapped + 2*pi*order).
void unwrapRunReference(const float* wrapped, float* unwrapped, int begin, int end, int seed,
                        int seed_order);
void unwrapRun(const float* wrapped, float* unwrapped, int begin, int end, int seed,
               int seed_order);

// Fraction of 4-neighbour pairs of unwrapped pixels whose phases differ by more than pi: zero
// for a perfect unwrap of a smooth surface; every unwrapping error adds its boundary length.
double unwrapInconsistency(ImageView<const float> unwrapped, ImageView<const uint8_t> state);

}  // namespace fringe::decode
