// libFuzzer harness: the PLY (ascii, binary little- and big-endian) and OBJ model reader that
// `fringe view` and the virtual rig's scene meshes use.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fringe/io/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  (void)fringe::io::parseModel(in, "fuzz.ply");
  return 0;
}
