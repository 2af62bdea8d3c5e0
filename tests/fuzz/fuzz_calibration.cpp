// libFuzzer harness: the calibration file parser (OpenCV YAML underneath, then every check
// of the rig model). A crash, a sanitizer report or an exception escaping is a finding;
// a clear error is the expected answer to nonsense.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fringe/io/calibration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto rig = fringe::io::parseCalibration(text, "fuzz.yml");
  if (rig) (void)rig->check();
  return 0;
}
