// See protocol.h.
#include "fringe/sync/protocol.h"

namespace fringe::sync {

MessageBytes encodeMessage(const Message& message) {
  MessageBytes bytes{};
  fringe_sync_encode(&message, bytes.data());
  return bytes;
}

const char* messageKindName(uint8_t kind) {
  switch (kind) {
    case FRINGE_SYNC_EVENT_VSYNC:
      return "vsync event";
    case FRINGE_SYNC_EVENT_TRIGGER:
      return "trigger event";
    case FRINGE_SYNC_EVENT_STROBE:
      return "strobe event";
    case FRINGE_SYNC_EVENT_LOST:
      return "events-lost report";
    case FRINGE_SYNC_REPLY_HELLO:
      return "hello reply";
    case FRINGE_SYNC_REPLY_PONG:
      return "pong";
    case FRINGE_SYNC_REPLY_ACK:
      return "acknowledgement";
    case FRINGE_SYNC_CMD_HELLO:
      return "hello";
    case FRINGE_SYNC_CMD_CONFIGURE:
      return "configure";
    case FRINGE_SYNC_CMD_START:
      return "start";
    case FRINGE_SYNC_CMD_STOP:
      return "stop";
    case FRINGE_SYNC_CMD_PING:
      return "ping";
    default:
      return "unknown";
  }
}

Result<Message> decodeMessage(const uint8_t* data, std::size_t size) {
  Message m{};
  switch (fringe_sync_decode(data, size, &m)) {
    case FRINGE_SYNC_OK:
      return m;
    case FRINGE_SYNC_ERROR_SIZE:
      return badInput("sync message of " + std::to_string(size) + " bytes (a message is " +
                      std::to_string(FRINGE_SYNC_MESSAGE_SIZE) + ")");
    case FRINGE_SYNC_ERROR_MAGIC:
      return badInput("sync message does not start with the protocol's magic byte");
    case FRINGE_SYNC_ERROR_VERSION:
      return badInput("sync message of protocol version " + std::to_string(m.version) +
                      " (this Fringe speaks " + std::to_string(FRINGE_SYNC_PROTOCOL_VERSION) + ")");
    case FRINGE_SYNC_ERROR_KIND:
      return badInput("sync message of unknown kind " + std::to_string(m.kind));
    case FRINGE_SYNC_ERROR_FIELD:
      return badInput(std::string("sync ") + messageKindName(m.kind) +
                      " with a field outside its limits");
    default:
      return internalError("sync message decoder returned an unknown result");
  }
}

}  // namespace fringe::sync
