// libFuzzer harness: the PLY (ascii and binary little-endian) and OBJ mesh reader that loads
// scene meshes for the virtual rig.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fringe/capture/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  (void)fringe::capture::parseTriangleMesh(in, "fuzz.ply");
  return 0;
}
