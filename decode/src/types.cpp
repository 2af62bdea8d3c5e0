// String forms of the decode vocabulary, as the CLI and report.json spell them.
#include "fringe/decode/types.h"

namespace fringe::decode {

const char* toString(FringeOrientation orientation) {
  return orientation == FringeOrientation::kVertical ? "vertical" : "horizontal";
}

const char* toString(ShiftDirection direction) {
  return direction == ShiftDirection::kForward ? "forward" : "reverse";
}

std::optional<FringeOrientation> parseOrientation(std::string_view text) {
  if (text == "vertical") return FringeOrientation::kVertical;
  if (text == "horizontal") return FringeOrientation::kHorizontal;
  return std::nullopt;
}

std::optional<ShiftDirection> parseShiftDirection(std::string_view text) {
  if (text == "forward") return ShiftDirection::kForward;
  if (text == "reverse") return ShiftDirection::kReverse;
  return std::nullopt;
}

}  // namespace fringe::decode
