// The sync controller protocol on the host: fringe/sync_protocol.h's codec with errors a user
// can read. The wire format and every field's meaning are in that header.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fringe/core/result.h"
#include "fringe/sync_protocol.h"

namespace fringe::sync {

using Message = fringe_sync_message;
using MessageBytes = std::array<uint8_t, FRINGE_SYNC_MESSAGE_SIZE>;

MessageBytes encodeMessage(const Message& message);
// One message; errors name what is wrong ("wrong size 7 (a message is 20 bytes)", ...).
Result<Message> decodeMessage(const uint8_t* data, std::size_t size);
const char* messageKindName(uint8_t kind);

}  // namespace fringe::sync
