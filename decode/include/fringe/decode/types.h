// Vocabulary shared by the decode stages: fringe orientation, phase-shift direction, and the
// per-pixel state byte that carries validity and unwrapping quality between stages.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace fringe::decode {

// Vertical fringes are vertical stripes: the projected phase varies along the image x axis.
// Horizontal fringes vary along y (the seed's portrait set-up, with the projector on its side).
enum class FringeOrientation { kVertical, kHorizontal };

// The order in which three frames step through the pattern's phase. kForward is the order of
// the seed's patterns i1, i2, i3 (and of `fringe patterns`): decoded with the seed's formula
// the phase falls along the fringe axis. kReverse is that order backwards; the decoder negates
// its phase so both orders give the same surface.
enum class ShiftDirection { kForward, kReverse };

const char* toString(FringeOrientation orientation);
const char* toString(ShiftDirection direction);
std::optional<FringeOrientation> parseOrientation(std::string_view text);
std::optional<ShiftDirection> parseShiftDirection(std::string_view text);

// The per-pixel state byte written by the wrapped-phase kernel and refined by later stages.
//   0..kMaxBadness  valid, not yet unwrapped; the value ranks how unreliable the pixel is
//                   (0 = best). The wrapped-phase kernel writes 0; the quality pass ranks.
//   kSaturated      at least one of the three samples reached the saturation level
//   kDark           fringe amplitude below the noise threshold
//   kRemoved        removed by erosion or because its region was too small
//   kUnwrapped      unwrapped: the pixel has a valid unwrapped phase and depth
namespace pixel_state {
constexpr uint8_t kMaxBadness = 250;
constexpr uint8_t kSaturated = 251;
constexpr uint8_t kDark = 252;
constexpr uint8_t kRemoved = 253;
constexpr uint8_t kUnwrapped = 255;
}  // namespace pixel_state

}  // namespace fringe::decode
