// Range checks for the commands' options structs: each check() collects one message per
// problem, naming the option as it is typed, and the command reports them all in one line.
#pragma once

#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::tools {

// Adds "--NAME must be between LO and HI, got VALUE" to `problems` unless LO <= VALUE <= HI
// (a NaN is outside every range). The wording is the one the parser's range errors had, which
// scripts and tests look for.
template <typename T>
void checkRange(std::vector<std::string>& problems, const std::string& name, T value,
                std::type_identity_t<T> lo, std::type_identity_t<T> hi) {
  if (value >= lo && value <= hi) return;
  std::ostringstream m;
  m << "--" << name << " must be between " << lo << " and " << hi << ", got " << value;
  problems.push_back(m.str());
}

// All of `text` as a T (whole, or finite), for the options bound to a std::optional.
template <typename T>
Status parseInto(const std::string& name, const std::string& text, std::optional<T>& field) {
  T value{};
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, value);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(double(value))) {
    return invalidArgument(
        "--" + name + (std::is_integral_v<T> ? " must be a whole number" : " must be a number") +
        ", got '" + text + "'");
  }
  field = value;
  return Status::ok();
}

}  // namespace fringe::tools
