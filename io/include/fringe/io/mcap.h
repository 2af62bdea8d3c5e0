// MCAP (https://mcap.dev/spec), written and read by Fringe's own small implementation.
//
// Layout this writer produces (a valid MCAP file whenever it is closed):
//   <magic><Header>
//   [Schema, Channel records, each before its first use]
//   { <Chunk: one depth frame's messages (or one group of its channels), zstd, lz4 or
//     uncompressed, CRC of the uncompressed records> <Message Index per channel in that chunk> }
//     ...
//   [Attachment, Metadata records]
//   <Data End><Summary: schemas, channels, chunk indexes, attachment/metadata indexes,
//     statistics><Summary Offsets><Footer><magic>
// A file cut short (crash, kill, full disk) keeps every chunk written before the cut; the
// reader's linear mode recovers them without the summary, verifying each chunk's CRC, and
// `recover` rewrites the file with a fresh summary.
//
// Ownership and threading: McapWriter owns its file descriptor and buffers (reused between
// chunks); one thread uses it. McapReader reads the whole file into memory (recordings are
// read for export and checks, not streamed at camera rate) and returns views into it.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::io::mcap {

enum class Compression { kNone, kZstd, kLz4 };
const char* toString(Compression c);  // "", "zstd" or "lz4", as the spec names them
// "none" | "zstd" | "lz4"; false when the name is none of them.
bool parseCompression(const std::string& name, Compression& out);

// The system calls the writer makes, so that tests can make them fail the ways a real disk
// does (EIO at a given byte, ENOSPC, writes cut short) without a broken disk. Each returns
// what the system call returns and sets errno alike. The default forwards to the kernel.
class FileOps {
 public:
  virtual ~FileOps() = default;
  virtual long pwrite(int fd, const void* data, std::size_t size, uint64_t offset);
  virtual int fdatasync(int fd);
  virtual int fallocate(int fd, uint64_t offset, uint64_t length);  // posix_fallocate's result
};

struct WriterOptions {
  std::string profile = "ros2";
  std::string library = "fringe 0.1.0";
  Compression compression = Compression::kZstd;
  // zstd's fast mode: a 60 fps writer must keep up on one core beside the decoder. Measured at
  // 1280x1024 with point clouds (fringe bench record --points): level 1 17.9 ms of writer CPU
  // per frame, 2.54 MB; level -5 11.4 ms, 2.75 MB.
  int zstd_level = -5;
  // fallocate ahead of the data (where the filesystem can), keeping room to close the file:
  // on a full disk the data stops with "disk full" and close() still writes the summary.
  bool preallocate = true;
  uint64_t preallocate_bytes = 256ull << 20;
  std::shared_ptr<FileOps> file_ops;  // null: the kernel's
};

// A byte vector whose growth leaves the new bytes uninitialised: the writer's chunk and
// compression buffers are overwritten right after they grow, and zero-filling tens of
// megabytes per frame first cost the 60 fps writer a millisecond or two.
template <typename T>
struct UninitialisedAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  UninitialisedAllocator() = default;
  template <typename U>
  UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using ByteBuffer = std::vector<uint8_t, UninitialisedAllocator<uint8_t>>;

class Writer {
 public:
  // Creates (truncates) `path` and writes the magic and header.
  static Result<std::unique_ptr<Writer>> create(const std::string& path,
                                                const WriterOptions& options);
  ~Writer();

  uint16_t addSchema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t addChannel(const std::string& topic, const std::string& message_encoding,
                      uint16_t schema_id, const std::map<std::string, std::string>& metadata = {});
  // Appends a message to the open chunk.
  void addMessage(uint16_t channel, uint32_t sequence, uint64_t log_time_ns,
                  uint64_t publish_time_ns, const uint8_t* data, std::size_t size);
  // Appends a message of `size` bytes that the caller writes in place: the returned bytes,
  // inside the open chunk, are the message's data and must all be written before the next
  // call on the writer (large messages are serialised straight into the chunk, not copied).
  uint8_t* beginMessage(uint16_t channel, uint32_t sequence, uint64_t log_time_ns,
                        uint64_t publish_time_ns, std::size_t size);
  // Writes the open chunk (compressed with the writer's compression, or `compression`) and
  // its message indexes. A no-op when it is empty. When the chunk cannot be written its
  // messages are discarded (they are not in the file and not in the statistics).
  Status flushChunk();
  Status flushChunk(Compression compression);
  Status addAttachment(const std::string& name, const std::string& media_type, uint64_t log_time_ns,
                       const std::string& data);
  Status addMetadata(const std::string& name, const std::map<std::string, std::string>& values);
  // fdatasync: everything written so far survives a crash. Returns when it is on disk.
  Status sync();
  // Data End, summary, footer, magic; fsync; the file is complete. Further calls fail.
  Status close();

  uint64_t bytesWritten() const { return offset_; }
  uint64_t chunks() const { return chunk_indexes_.size(); }

 private:
  Writer() = default;
  Status writeRaw(const uint8_t* data, std::size_t size);
  uint64_t closingReserve() const;
  Status writeChunk(Compression compression);
  void discardChunk();
  void clearChunk();
  Status writeRecord(uint8_t opcode, const std::vector<uint8_t>& body);
  // A record whose body is `head` followed by `tail` (a chunk: its fields, then its payload).
  Status writeRecord(uint8_t opcode, const std::vector<uint8_t>& head, const uint8_t* tail, std::size_t tail_size);

  struct ChannelInfo {
    uint16_t id;
    uint16_t schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  struct SchemaInfo {
    uint16_t id;
    std::string name, encoding, data;
  };
  struct ChunkIndex {
    uint64_t start_time, end_time, offset, length;
    std::map<uint16_t, uint64_t> message_index_offsets;
    uint64_t message_index_length, compressed_size, uncompressed_size;
    Compression compression;
  };
  struct AttachmentIndex {
    uint64_t offset, length, log_time, create_time, size;
    std::string name, media_type;
  };
  struct MetadataIndex {
    uint64_t offset, length;
    std::string name;
  };

  static const std::vector<uint8_t>& schemaBody(const SchemaInfo& schema,
                                                std::vector<uint8_t>& body);
  static const std::vector<uint8_t>& channelBody(const ChannelInfo& channel,
                                                 std::vector<uint8_t>& body);
  static void appendRecord(ByteBuffer& out, uint8_t opcode, const std::vector<uint8_t>& body);

  WriterOptions options_;
  std::shared_ptr<FileOps> ops_;
  int fd_ = -1;
  uint64_t offset_ = 0;
  uint64_t preallocated_to_ = 0;
  bool preallocation_works_ = true;
  bool reserve_released_ = false;
  bool closed_ = false;
  uint32_t data_crc_ = 0;  // CRC of everything from the start to Data End
  std::vector<SchemaInfo> schemas_;
  std::vector<ChannelInfo> channels_;
  std::vector<bool> channel_written_, schema_written_;
  // The open chunk.
  ByteBuffer chunk_records_, compressed_;  // compressed_ keeps its largest size
  std::vector<uint8_t> scratch_;
  void* lz4_context_ = nullptr;  // LZ4F_cctx, created on first use and reused
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_message_index_;
  uint64_t chunk_start_ = UINT64_MAX, chunk_end_ = 0;
  std::vector<uint16_t> chunk_first_schemas_, chunk_first_channels_;  // introduced by this chunk
  // Summary.
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::map<uint16_t, uint64_t> channel_message_counts_;
  uint64_t message_count_ = 0, message_start_ = UINT64_MAX, message_end_ = 0;
};

struct Message {
  uint16_t channel = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::vector<uint8_t> data;
};

struct ChannelRecord {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct SchemaRecord {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct ReadReport {
  bool has_footer = false;  // the file ends in a footer and magic: closed cleanly
  bool has_summary = false;
  bool used_index = false;  // messages came through the summary's chunk indexes
  uint64_t chunks_ok = 0;
  uint64_t chunks_bad_crc = 0;  // chunks whose records did not match their CRC: skipped
  uint64_t bytes_total = 0;
  uint64_t bytes_readable = 0;              // up to the end of the last whole record
  std::string stopped_because;              // why a linear scan ended early, if it did
  uint64_t unchecked_messages_skipped = 0;  // message records outside chunks (no CRC): skipped
};

struct Contents {
  std::string profile, library;
  std::map<uint16_t, SchemaRecord> schemas;
  std::map<uint16_t, ChannelRecord> channels;
  std::vector<Message> messages;                                 // in file order
  std::vector<std::pair<std::string, std::string>> attachments;  // name, data
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  ReadReport report;
};

enum class ReadMode { kIndexed, kLinear };
// kIndexed uses the summary when the file has one (falls back to kLinear otherwise); kLinear
// scans records from the start, skipping chunks that fail their CRC and stopping cleanly at
// the first record that is cut short or malformed. Only messages inside chunks are returned
// (Fringe writes no others; a message record outside a chunk has no CRC to check), so nothing
// that failed or escaped a CRC is ever returned as data.
Result<Contents> read(const std::string& path, ReadMode mode = ReadMode::kIndexed);
Result<Contents> readBuffer(const std::vector<uint8_t>& bytes, ReadMode mode = ReadMode::kIndexed);

}  // namespace fringe::io::mcap
