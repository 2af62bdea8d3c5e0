// libFuzzer harness: the sync controller message decoder (what the host link runs on every
// packet from a device). A crash or sanitizer report is a finding; so is a message that
// decodes but does not re-encode to the same bytes (the codec must be a bijection on valid
// messages), which aborts.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "fringe/sync/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  auto message = fringe::sync::decodeMessage(data, size);
  if (!message) return 0;
  const auto bytes = fringe::sync::encodeMessage(*message);
  if (size != bytes.size() || std::memcmp(bytes.data(), data, size) != 0) std::abort();
  return 0;
}
