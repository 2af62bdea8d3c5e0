// MCAP writer and reader; see mcap.h. Field layouts follow the specification's record table.
#include "fringe/io/mcap.h"

#include <fcntl.h>
#include <libdeflate.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace fringe::io::mcap {
namespace {

constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// CRC-32 (the zlib polynomial MCAP specifies) by libdeflate: carry-less multiplication where
// the CPU has it, 3x zlib's speed on a frame's chunk.
uint32_t crc(uint32_t running, const uint8_t* data, std::size_t size) {
  return libdeflate_crc32(running, data, size);
}

// Little-endian serialisation into a byte vector.
template <typename Bytes>
struct Out {
  Bytes& b;
  void u8(uint8_t v) { b.push_back(v); }
  void u16(uint16_t v) { put(v, 2); }
  void u32(uint32_t v) { put(v, 4); }
  void u64(uint64_t v) { put(v, 8); }
  void put(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(uint8_t(v >> (8 * i)));
  }
  void str(const std::string& s) {
    u32(uint32_t(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void bytes32(const std::string& s) { str(s); }
  void stringMap(const std::map<std::string, std::string>& m) {
    std::vector<uint8_t> inner;
    Out<std::vector<uint8_t>> o{inner};
    for (const auto& [k, v] : m) {
      o.str(k);
      o.str(v);
    }
    u32(uint32_t(inner.size()));
    b.insert(b.end(), inner.begin(), inner.end());
  }
};
// Spelled out: clang before 17 does not deduce an aggregate's template arguments (P1816).
template <typename Bytes>
Out(Bytes&) -> Out<Bytes>;

// Bounds-checked little-endian reading; any overrun marks the reader failed.
struct In {
  const uint8_t* p;
  std::size_t n;
  std::size_t i = 0;
  bool ok = true;
  bool need(std::size_t k) {
    if (!ok || n - i < k || i > n) ok = false;
    return ok;
  }
  uint64_t get(int k) {
    if (!need(std::size_t(k))) return 0;
    uint64_t v = 0;
    for (int j = 0; j < k; ++j) v |= uint64_t(p[i + std::size_t(j)]) << (8 * j);
    i += std::size_t(k);
    return v;
  }
  uint8_t u8() { return uint8_t(get(1)); }
  uint16_t u16() { return uint16_t(get(2)); }
  uint32_t u32() { return uint32_t(get(4)); }
  uint64_t u64() { return get(8); }
  std::string str() {
    const uint32_t len = u32();
    if (!need(len)) return {};
    std::string s(reinterpret_cast<const char*>(p + i), len);
    i += len;
    return s;
  }
  std::map<std::string, std::string> stringMap() {
    const uint32_t len = u32();
    if (!need(len)) return {};
    In inner{p + i, len};
    std::map<std::string, std::string> m;
    while (inner.ok && inner.i < inner.n) {
      std::string k = inner.str();
      std::string v = inner.str();
      if (inner.ok) m[k] = v;
    }
    if (!inner.ok) ok = false;
    i += len;
    return m;
  }
};

}  // namespace

const char* toString(Compression c) {
  switch (c) {
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
    case Compression::kNone:
      break;
  }
  return "";
}

bool parseCompression(const std::string& name, Compression& out) {
  if (name == "none")
    out = Compression::kNone;
  else if (name == "zstd")
    out = Compression::kZstd;
  else if (name == "lz4")
    out = Compression::kLz4;
  else
    return false;
  return true;
}

long FileOps::pwrite(int fd, const void* data, std::size_t size, uint64_t offset) {
  return long(::pwrite(fd, data, size, off_t(offset)));
}
int FileOps::fdatasync(int fd) {
  return ::fdatasync(fd);
}
int FileOps::fallocate(int fd, uint64_t offset, uint64_t length) {
  return ::posix_fallocate(fd, off_t(offset), off_t(length));
}

Result<std::unique_ptr<Writer>> Writer::create(const std::string& path,
                                               const WriterOptions& options) {
  std::unique_ptr<Writer> w(new Writer());
  w->options_ = options;
  w->ops_ = options.file_ops ? options.file_ops : std::make_shared<FileOps>();
  w->fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w->fd_ < 0) return ioError("cannot create " + path + ": " + std::strerror(errno));
  FRINGE_RETURN_IF_ERROR(w->writeRaw(kMagic, sizeof(kMagic)));
  std::vector<uint8_t> body;
  Out o{body};
  o.str(options.profile);
  o.str(options.library);
  FRINGE_RETURN_IF_ERROR(w->writeRecord(kHeader, body));
  return w;
}

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_);
  if (lz4_context_) LZ4F_freeCompressionContext(static_cast<LZ4F_cctx*>(lz4_context_));
}

// Space for everything close() writes (data end, summary, footer) and the last events: kept
// preallocated so that a disk that fills up still gets a closed, indexed file.
uint64_t Writer::closingReserve() const {
  uint64_t bytes = 64 * 1024 + 192 * (chunk_indexes_.size() + 1) +
                   128 * (attachment_indexes_.size() + metadata_indexes_.size());
  for (const SchemaInfo& schema : schemas_) bytes += 64 + schema.name.size() + schema.data.size();
  for (const ChannelInfo& channel : channels_) {
    bytes += 64 + channel.topic.size();
    for (const auto& [k, v] : channel.metadata) bytes += 8 + k.size() + v.size();
  }
  return bytes;
}

Status Writer::writeRaw(const uint8_t* data, std::size_t size) {
  if (options_.preallocate && preallocation_works_ && !reserve_released_) {
    // Space is claimed ahead of the data, with the closing reserve on top, so a full disk
    // shows up here — before anything is written, between whole records — and not as a torn
    // record with no room left for the index.
    const uint64_t needed = offset_ + size + closingReserve();
    if (needed > preallocated_to_) {
      const int ahead =
          ops_->fallocate(fd_, offset_, needed + options_.preallocate_bytes - offset_);
      if (ahead == 0) {
        preallocated_to_ = needed + options_.preallocate_bytes;
      } else if (ahead == ENOSPC) {
        if (ops_->fallocate(fd_, offset_, needed - offset_) == 0) {
          preallocated_to_ = needed;  // the last of the disk
        } else {
          reserve_released_ = true;  // close() may now use the reserve
          return ioError("disk full after " + std::to_string(offset_) +
                         " bytes (space kept to close the file)");
        }
      } else {
        preallocation_works_ = false;  // not supported here: plain writes tell of a full disk
      }
    }
  }
  std::size_t done = 0;
  while (done < size) {
    // A short write is legal (a signal, a nearly full disk): write the rest; the next call
    // then reports the real error.
    const long n = ops_->pwrite(fd_, data + done, size - done, offset_ + done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return ioError(std::string(errno == ENOSPC ? "disk full" : std::strerror(errno)) + " after " +
                     std::to_string(offset_ + done) + " bytes");
    }
    if (n == 0) return ioError("short write after " + std::to_string(offset_ + done) + " bytes");
    done += std::size_t(n);
  }
  if (!closed_) data_crc_ = crc(data_crc_, data, size);
  offset_ += size;
  return Status::ok();
}

Status Writer::writeRecord(uint8_t opcode, const std::vector<uint8_t>& body) {
  return writeRecord(opcode, body, nullptr, 0);
}

Status Writer::writeRecord(uint8_t opcode, const std::vector<uint8_t>& head, const uint8_t* tail,
                           std::size_t tail_size) {
  uint8_t opcode_and_length[9];
  opcode_and_length[0] = opcode;
  const uint64_t length = uint64_t(head.size()) + uint64_t(tail_size);
  for (int i = 0; i < 8; ++i) opcode_and_length[1 + i] = uint8_t(length >> (8 * i));
  // A record that fails half way is taken back: the next record (close()'s summary, when the
  // disk allows it) starts where the failed one did, so the file stays a sequence of whole
  // records.
  const uint64_t start = offset_;
  const uint32_t crc_before = data_crc_;
  Status s = writeRaw(opcode_and_length, sizeof(opcode_and_length));
  if (s.isOk()) s = writeRaw(head.data(), head.size());
  if (s.isOk() && tail_size > 0) s = writeRaw(tail, tail_size);
  if (!s.isOk()) {
    offset_ = start;
    data_crc_ = crc_before;
  }
  return s;
}

// One serialisation of each record body, for the chunk that first uses it and the summary.
const std::vector<uint8_t>& Writer::schemaBody(const SchemaInfo& schema,
                                               std::vector<uint8_t>& body) {
  body.clear();
  Out o{body};
  o.u16(schema.id);
  o.str(schema.name);
  o.str(schema.encoding);
  o.bytes32(schema.data);
  return body;
}

const std::vector<uint8_t>& Writer::channelBody(const ChannelInfo& channel,
                                                std::vector<uint8_t>& body) {
  body.clear();
  Out o{body};
  o.u16(channel.id);
  o.u16(channel.schema_id);
  o.str(channel.topic);
  o.str(channel.encoding);
  o.stringMap(channel.metadata);
  return body;
}

void Writer::appendRecord(ByteBuffer& out, uint8_t opcode, const std::vector<uint8_t>& body) {
  Out r{out};
  r.u8(opcode);
  r.u64(body.size());
  out.insert(out.end(), body.begin(), body.end());
}

uint16_t Writer::addSchema(const std::string& name, const std::string& encoding,
                           const std::string& data) {
  const uint16_t id = uint16_t(schemas_.size() + 1);
  schemas_.push_back({id, name, encoding, data});
  schema_written_.push_back(false);
  return id;
}

uint16_t Writer::addChannel(const std::string& topic, const std::string& message_encoding,
                            uint16_t schema_id,
                            const std::map<std::string, std::string>& metadata) {
  const uint16_t id = uint16_t(channels_.size() + 1);
  channels_.push_back({id, schema_id, topic, message_encoding, metadata});
  channel_written_.push_back(false);
  return id;
}

void Writer::addMessage(uint16_t channel, uint32_t sequence, uint64_t log_time,
                        uint64_t publish_time, const uint8_t* data, std::size_t size) {
  if (size > 0) std::memcpy(beginMessage(channel, sequence, log_time, publish_time, size), data, size);
  else beginMessage(channel, sequence, log_time, publish_time, 0);
}

uint8_t* Writer::beginMessage(uint16_t channel, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                              std::size_t size) {
  // Schemas and channels go into the chunk that first uses them, so every chunk a linear
  // scan recovers can be decoded on its own terms.
  const ChannelInfo& c = channels_[channel - 1];
  if (c.schema_id > 0 && !schema_written_[c.schema_id - 1]) {
    appendRecord(chunk_records_, kSchema, schemaBody(schemas_[c.schema_id - 1], scratch_));
    schema_written_[c.schema_id - 1] = true;
    chunk_first_schemas_.push_back(c.schema_id);
  }
  if (!channel_written_[channel - 1]) {
    appendRecord(chunk_records_, kChannel, channelBody(c, scratch_));
    channel_written_[channel - 1] = true;
    chunk_first_channels_.push_back(channel);
  }
  chunk_message_index_[channel].emplace_back(log_time, chunk_records_.size());
  Out r{chunk_records_};
  r.u8(kMessage);
  r.u64(2 + 4 + 8 + 8 + size);
  r.u16(channel);
  r.u32(sequence);
  r.u64(log_time);
  r.u64(publish_time);
  const std::size_t at = chunk_records_.size();
  chunk_records_.resize(at + size);
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  return chunk_records_.data() + at;
}

// The open chunk could not be written: its messages are not in the file, so they leave the
// statistics, and the schemas and channels it introduced go into the next chunk instead.
void Writer::discardChunk() {
  for (uint16_t id : chunk_first_schemas_) schema_written_[id - 1] = false;
  for (uint16_t id : chunk_first_channels_) channel_written_[id - 1] = false;
  clearChunk();
}

void Writer::clearChunk() {
  chunk_records_.clear();
  chunk_message_index_.clear();
  chunk_first_schemas_.clear();
  chunk_first_channels_.clear();
  chunk_start_ = UINT64_MAX;
  chunk_end_ = 0;
}

Status Writer::flushChunk() {
  return flushChunk(options_.compression);
}

Status Writer::flushChunk(Compression compression) {
  if (closed_) return invalidArgument("the recording is closed");
  if (chunk_records_.empty()) return Status::ok();
  const Status s = writeChunk(compression);
  if (!s.isOk()) discardChunk();
  return s;
}

Status Writer::writeChunk(Compression compression) {
  const uint32_t records_crc = crc(0, chunk_records_.data(), chunk_records_.size());
  const uint8_t* payload = chunk_records_.data();
  std::size_t payload_size = chunk_records_.size();
  // compressed_ only grows (to the largest bound yet), so compressing writes into memory that
  // is neither reallocated nor zero-filled frame after frame.
  auto reserveCompressed = [this](std::size_t bound) {
    if (compressed_.size() < bound) compressed_.resize(bound);
  };
  if (compression == Compression::kZstd) {
    reserveCompressed(ZSTD_compressBound(chunk_records_.size()));
    const std::size_t n =
        ZSTD_compress(compressed_.data(), compressed_.size(), chunk_records_.data(),
                      chunk_records_.size(), options_.zstd_level);
    if (ZSTD_isError(n)) return ioError(std::string("zstd: ") + ZSTD_getErrorName(n));
    payload = compressed_.data();
    payload_size = n;
  } else if (compression == Compression::kLz4) {
    // The LZ4 frame format, as the spec requires, with the content size in the frame header
    // so a reader can check it before allocating.
    if (!lz4_context_) {
      LZ4F_cctx* context = nullptr;
      if (LZ4F_isError(LZ4F_createCompressionContext(&context, LZ4F_VERSION)))
        return ioError("lz4: cannot create a compression context");
      lz4_context_ = context;
    }
    LZ4F_preferences_t preferences{};
    preferences.frameInfo.contentSize = chunk_records_.size();
    preferences.frameInfo.blockSizeID = LZ4F_max4MB;
    reserveCompressed(LZ4F_compressFrameBound(chunk_records_.size(), &preferences));
    LZ4F_cctx* context = static_cast<LZ4F_cctx*>(lz4_context_);
    std::size_t n =
        LZ4F_compressBegin(context, compressed_.data(), compressed_.size(), &preferences);
    if (LZ4F_isError(n)) return ioError(std::string("lz4: ") + LZ4F_getErrorName(n));
    std::size_t r = LZ4F_compressUpdate(context, compressed_.data() + n, compressed_.size() - n,
                                        chunk_records_.data(), chunk_records_.size(), nullptr);
    if (LZ4F_isError(r)) return ioError(std::string("lz4: ") + LZ4F_getErrorName(r));
    n += r;
    r = LZ4F_compressEnd(context, compressed_.data() + n, compressed_.size() - n, nullptr);
    if (LZ4F_isError(r)) return ioError(std::string("lz4: ") + LZ4F_getErrorName(r));
    n += r;
    payload = compressed_.data();
    payload_size = n;
  }
  ChunkIndex index{};
  index.start_time = chunk_start_;
  index.end_time = chunk_end_;
  index.offset = offset_;
  index.uncompressed_size = chunk_records_.size();
  index.compressed_size = payload_size;
  index.compression = payload == chunk_records_.data() ? Compression::kNone : compression;
  scratch_.clear();
  Out o{scratch_};
  o.u64(chunk_start_);
  o.u64(chunk_end_);
  o.u64(chunk_records_.size());
  o.u32(records_crc);
  o.str(toString(index.compression));
  o.u64(payload_size);
  FRINGE_RETURN_IF_ERROR(writeRecord(kChunk, scratch_, payload, payload_size));
  index.length = offset_ - index.offset;
  // The chunk is in the file (a linear scan recovers it); its messages count from here on,
  // even if an index record below fails.
  for (const auto& [channel, entries] : chunk_message_index_) {
    channel_message_counts_[channel] += entries.size();
    message_count_ += entries.size();
  }
  message_start_ = std::min(message_start_, chunk_start_);
  message_end_ = std::max(message_end_, chunk_end_);
  const uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_message_index_) {
    index.message_index_offsets[channel] = offset_;
    scratch_.clear();
    Out m{scratch_};
    m.u16(channel);
    m.u32(uint32_t(entries.size() * 16));
    for (const auto& [time, at] : entries) {
      m.u64(time);
      m.u64(at);
    }
    const Status s = writeRecord(kMessageIndex, scratch_);
    if (!s.isOk()) {
      // The chunk stays indexed in the summary, without message indexes (readers then scan
      // it); the chunk's records are not written twice.
      index.message_index_offsets.clear();
      index.message_index_length = 0;
      chunk_indexes_.push_back(index);
      clearChunk();
      return s;
    }
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(index);
  clearChunk();
  return Status::ok();
}

Status Writer::addAttachment(const std::string& name, const std::string& media_type,
                             uint64_t log_time, const std::string& data) {
  FRINGE_RETURN_IF_ERROR(flushChunk());
  std::vector<uint8_t> body;
  Out o{body};
  o.u64(log_time);
  o.u64(log_time);
  o.str(name);
  o.str(media_type);
  o.u64(data.size());
  body.insert(body.end(), data.begin(), data.end());
  o.u32(crc(0, body.data(), body.size()));
  const uint64_t at = offset_;
  FRINGE_RETURN_IF_ERROR(writeRecord(kAttachment, body));
  attachment_indexes_.push_back(
      {at, offset_ - at, log_time, log_time, data.size(), name, media_type});
  return Status::ok();
}

Status Writer::addMetadata(const std::string& name,
                           const std::map<std::string, std::string>& values) {
  FRINGE_RETURN_IF_ERROR(flushChunk());
  std::vector<uint8_t> body;
  Out o{body};
  o.str(name);
  o.stringMap(values);
  const uint64_t at = offset_;
  FRINGE_RETURN_IF_ERROR(writeRecord(kMetadata, body));
  metadata_indexes_.push_back({at, offset_ - at, name});
  return Status::ok();
}

Status Writer::sync() {
  if (ops_->fdatasync(fd_) != 0) return ioError(std::string("fdatasync: ") + std::strerror(errno));
  return Status::ok();
}

Status Writer::close() {
  if (closed_) return invalidArgument("the recording is already closed");
  FRINGE_RETURN_IF_ERROR(flushChunk());
  reserve_released_ = true;  // what follows is what the reserve was kept for
  std::vector<uint8_t> body;
  Out o{body};
  o.u32(data_crc_);
  FRINGE_RETURN_IF_ERROR(writeRecord(kDataEnd, body));
  closed_ = true;  // the data section CRC is complete; the summary has its own
  const uint64_t summary_start = offset_;
  uint32_t summary_crc = 0;
  auto record = [&](uint8_t op, const std::vector<uint8_t>& b) -> Status {
    const uint64_t before = offset_;
    (void)before;
    uint8_t head[9];
    head[0] = op;
    for (int i = 0; i < 8; ++i) head[1 + i] = uint8_t(uint64_t(b.size()) >> (8 * i));
    summary_crc = crc(summary_crc, head, 9);
    summary_crc = crc(summary_crc, b.data(), b.size());
    return writeRecord(op, b);
  };
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, uint64_t start) {
    if (offset_ > start) groups.push_back({op, start, offset_ - start});
  };
  uint64_t start = offset_;
  for (const SchemaInfo& s : schemas_) FRINGE_RETURN_IF_ERROR(record(kSchema, schemaBody(s, body)));
  group(kSchema, start);
  start = offset_;
  for (const ChannelInfo& c : channels_)
    FRINGE_RETURN_IF_ERROR(record(kChannel, channelBody(c, body)));
  group(kChannel, start);
  start = offset_;
  for (const ChunkIndex& ci : chunk_indexes_) {
    body.clear();
    Out b{body};
    b.u64(ci.start_time);
    b.u64(ci.end_time);
    b.u64(ci.offset);
    b.u64(ci.length);
    b.u32(uint32_t(ci.message_index_offsets.size() * 10));
    for (const auto& [channel, at] : ci.message_index_offsets) {
      b.u16(channel);
      b.u64(at);
    }
    b.u64(ci.message_index_length);
    b.str(toString(ci.compression));
    b.u64(ci.compressed_size);
    b.u64(ci.uncompressed_size);
    FRINGE_RETURN_IF_ERROR(record(kChunkIndex, body));
  }
  group(kChunkIndex, start);
  start = offset_;
  for (const AttachmentIndex& a : attachment_indexes_) {
    body.clear();
    Out b{body};
    b.u64(a.offset);
    b.u64(a.length);
    b.u64(a.log_time);
    b.u64(a.create_time);
    b.u64(a.size);
    b.str(a.name);
    b.str(a.media_type);
    FRINGE_RETURN_IF_ERROR(record(kAttachmentIndex, body));
  }
  group(kAttachmentIndex, start);
  start = offset_;
  for (const MetadataIndex& m : metadata_indexes_) {
    body.clear();
    Out b{body};
    b.u64(m.offset);
    b.u64(m.length);
    b.str(m.name);
    FRINGE_RETURN_IF_ERROR(record(kMetadataIndex, body));
  }
  group(kMetadataIndex, start);
  start = offset_;
  body.clear();
  {
    Out b{body};
    b.u64(message_count_);
    b.u16(uint16_t(schemas_.size()));
    b.u32(uint32_t(channels_.size()));
    b.u32(uint32_t(attachment_indexes_.size()));
    b.u32(uint32_t(metadata_indexes_.size()));
    b.u32(uint32_t(chunk_indexes_.size()));
    b.u64(message_count_ ? message_start_ : 0);
    b.u64(message_end_);
    b.u32(uint32_t(channel_message_counts_.size() * 10));
    for (const auto& [channel, n] : channel_message_counts_) {
      b.u16(channel);
      b.u64(n);
    }
  }
  FRINGE_RETURN_IF_ERROR(record(kStatistics, body));
  group(kStatistics, start);
  const uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    body.clear();
    Out b{body};
    b.u8(g.op);
    b.u64(g.start);
    b.u64(g.length);
    FRINGE_RETURN_IF_ERROR(record(kSummaryOffset, body));
  }
  // Footer: its CRC covers the summary, the summary offsets and the footer up to itself.
  body.clear();
  {
    Out b{body};
    b.u64(summary_start);
    b.u64(summary_offset_start);
  }
  uint8_t head[9];
  head[0] = kFooter;
  for (int i = 0; i < 8; ++i) head[1 + i] = uint8_t(uint64_t(20) >> (8 * i));
  summary_crc = crc(summary_crc, head, 9);
  summary_crc = crc(summary_crc, body.data(), body.size());
  Out{body}.u32(summary_crc);
  FRINGE_RETURN_IF_ERROR(writeRecord(kFooter, body));
  FRINGE_RETURN_IF_ERROR(writeRaw(kMagic, sizeof(kMagic)));
  if (::ftruncate(fd_, off_t(offset_)) != 0)
    return ioError(std::string("truncate: ") + std::strerror(errno));
  if (ops_->fdatasync(fd_) != 0) return ioError(std::string("fdatasync: ") + std::strerror(errno));
  ::close(fd_);
  fd_ = -1;
  return Status::ok();
}

namespace {

// Larger than any frame Fringe writes (a 1080p frame with its raw fringe images and point
// cloud is ~60 MB); a damaged size field must not make the reader allocate gigabytes.
constexpr uint64_t kMaxChunkBytes = 1ull << 30;

// An LZ4 frame that must decode to exactly `expected` bytes. When the frame header carries
// its content size it must agree before anything is allocated.
bool decompressLz4(const uint8_t* data, std::size_t size, uint64_t expected,
                   std::vector<uint8_t>& out) {
  LZ4F_dctx* context = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION))) return false;
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> owner(
      context, &LZ4F_freeDecompressionContext);
  LZ4F_frameInfo_t info{};
  std::size_t consumed = size;
  const std::size_t hint = LZ4F_getFrameInfo(context, &info, data, &consumed);
  if (LZ4F_isError(hint)) return false;
  if (info.contentSize != 0 && info.contentSize != expected) return false;
  out.resize(std::size_t(expected));
  std::size_t in_at = consumed, out_at = 0;
  while (in_at < size) {
    std::size_t in_n = size - in_at, out_n = out.size() - out_at;
    const std::size_t r =
        LZ4F_decompress(context, out.data() + out_at, &out_n, data + in_at, &in_n, nullptr);
    if (LZ4F_isError(r)) return false;
    in_at += in_n;
    out_at += out_n;
    if (r == 0) break;                          // the frame is complete
    if (in_n == 0 && out_n == 0) return false;  // no progress: truncated or more than expected
  }
  return out_at == expected && in_at == size;
}

struct Parser {
  const std::vector<uint8_t>& bytes;
  Contents& out;

  bool parseChannel(In& in) {
    ChannelRecord c;
    c.id = in.u16();
    c.schema_id = in.u16();
    c.topic = in.str();
    c.message_encoding = in.str();
    c.metadata = in.stringMap();
    if (!in.ok) return false;
    out.channels[c.id] = c;
    return true;
  }
  bool parseSchema(In& in) {
    SchemaRecord s;
    s.id = in.u16();
    s.name = in.str();
    s.encoding = in.str();
    s.data = in.str();
    if (!in.ok) return false;
    out.schemas[s.id] = s;
    return true;
  }
  bool parseMessage(In& in) {
    Message m;
    m.channel = in.u16();
    m.sequence = in.u32();
    m.log_time = in.u64();
    m.publish_time = in.u64();
    if (!in.ok) return false;
    m.data.assign(in.p + in.i, in.p + in.n);
    out.messages.push_back(std::move(m));
    return true;
  }
  // Records inside an uncompressed chunk (or the data section): schemas, channels, messages.
  bool parseInner(const uint8_t* p, std::size_t n) {
    In in{p, n};
    while (in.i < n) {
      const uint8_t op = in.u8();
      const uint64_t len = in.u64();
      if (!in.ok || !in.need(len)) return false;
      In body{p + in.i, std::size_t(len)};
      bool ok = true;
      if (op == kSchema)
        ok = parseSchema(body);
      else if (op == kChannel)
        ok = parseChannel(body);
      else if (op == kMessage)
        ok = parseMessage(body);
      if (!ok) return false;
      in.i += std::size_t(len);
    }
    return true;
  }
  // A chunk record's body: decompress, check the CRC, then its records. False: corrupt.
  bool parseChunk(In& in, std::vector<uint8_t>& scratch) {
    in.u64();
    in.u64();
    const uint64_t uncompressed_size = in.u64();
    const uint32_t expected_crc = in.u32();
    const std::string compression = in.str();
    const uint64_t size = in.u64();
    if (!in.ok || !in.need(size) || uncompressed_size > kMaxChunkBytes) return false;
    const uint8_t* data = in.p + in.i;
    const uint8_t* records = data;
    if (compression == "zstd") {
      // The frame states its own size: a damaged size field must not make us allocate it.
      if (ZSTD_getFrameContentSize(data, std::size_t(size)) != uncompressed_size) return false;
      scratch.resize(std::size_t(uncompressed_size));
      const std::size_t got =
          ZSTD_decompress(scratch.data(), scratch.size(), data, std::size_t(size));
      if (ZSTD_isError(got) || got != uncompressed_size) return false;
      records = scratch.data();
    } else if (compression == "lz4") {
      if (!decompressLz4(data, std::size_t(size), uncompressed_size, scratch)) return false;
      records = scratch.data();
    } else if (!compression.empty() || size != uncompressed_size) {
      return false;
    }
    if (expected_crc != 0 && crc(0, records, std::size_t(uncompressed_size)) != expected_crc)
      return false;
    // Parse into a copy so a malformed inner record leaves no half chunk behind.
    const std::size_t before = out.messages.size();
    if (!parseInner(records, std::size_t(uncompressed_size))) {
      out.messages.resize(before);
      return false;
    }
    return true;
  }
  bool parseAttachment(In& in) {
    const std::size_t start = in.i;
    in.u64();
    in.u64();
    std::string name = in.str();
    in.str();
    const uint64_t size = in.u64();
    if (!in.need(size)) return false;
    std::string data(reinterpret_cast<const char*>(in.p + in.i), std::size_t(size));
    in.i += std::size_t(size);
    const uint32_t expected = crc(0, in.p + start, in.i - start);
    const uint32_t stored = in.u32();
    if (!in.ok || (stored != 0 && stored != expected)) return false;
    out.attachments.emplace_back(name, data);
    return true;
  }
  bool parseMetadata(In& in) {
    std::string name = in.str();
    auto values = in.stringMap();
    if (!in.ok) return false;
    out.metadata.emplace_back(name, values);
    return true;
  }

  void linear() {
    ReadReport& r = out.report;
    std::vector<uint8_t> scratch;
    In in{bytes.data(), bytes.size(), 8};
    r.bytes_readable = 8;
    while (true) {
      if (in.i == bytes.size()) {
        r.stopped_because = "the file ends without a data-end record (it was not closed)";
        break;
      }
      if (bytes.size() - in.i < 9) {
        r.stopped_because = "a record is cut short at byte " + std::to_string(in.i);
        break;
      }
      const std::size_t at = in.i;
      const uint8_t op = in.u8();
      const uint64_t len = in.u64();
      if (!in.need(len)) {
        r.stopped_because = "a record is cut short at byte " + std::to_string(at);
        break;
      }
      In body{bytes.data() + in.i, std::size_t(len)};
      bool ok = true;
      switch (op) {
        case kHeader:
          out.profile = body.str();
          out.library = body.str();
          ok = body.ok;
          break;
        case kSchema:
          ok = parseSchema(body);
          break;
        case kChannel:
          ok = parseChannel(body);
          break;
        case kMessage:
          // Fringe writes every message inside a CRC-checked chunk. A message record outside
          // one cannot be checked (a single flipped bit turns a message index into one), so
          // it is counted and skipped, never returned.
          ++r.unchecked_messages_skipped;
          break;
        case kChunk:
          if (parseChunk(body, scratch))
            ++r.chunks_ok;
          else
            ++r.chunks_bad_crc;
          break;
        case kAttachment:
          ok = parseAttachment(body);
          break;
        case kMetadata:
          ok = parseMetadata(body);
          break;
        default:
          break;  // indexes and unknown records: skipped, as the spec asks
      }
      if (!ok) {
        r.stopped_because = "a malformed record at byte " + std::to_string(at);
        break;
      }
      in.i += std::size_t(len);
      r.bytes_readable = in.i;
      if (op == kDataEnd) break;
    }
  }

  // True when the summary led to every chunk; false: fall back to a linear scan.
  bool indexed() {
    const std::size_t n = bytes.size();
    if (n < 8 + 9 + 20 + 8 + 8 || std::memcmp(bytes.data() + n - 8, kMagic, 8) != 0) return false;
    In footer{bytes.data() + n - 8 - 29, 29};
    if (footer.u8() != kFooter || footer.u64() != 20) return false;
    const uint64_t summary_start = footer.u64();
    const uint64_t summary_offset_start = footer.u64();
    footer.u32();
    out.report.has_footer = true;
    if (summary_start == 0 || summary_start >= n) return false;
    out.report.has_summary = true;
    const uint64_t summary_end = summary_offset_start ? summary_offset_start : n - 8 - 29;
    if (summary_end > n || summary_end < summary_start) return false;
    struct Index {
      uint64_t offset, length;
    };
    std::vector<Index> chunks, attachments, metadata;
    In in{bytes.data() + summary_start, std::size_t(summary_end - summary_start)};
    while (in.ok && in.i < in.n) {
      const uint8_t op = in.u8();
      const uint64_t len = in.u64();
      if (!in.need(len)) return false;
      In body{in.p + in.i, std::size_t(len)};
      if (op == kSchema && !parseSchema(body)) return false;
      if (op == kChannel && !parseChannel(body)) return false;
      if (op == kChunkIndex) {
        body.u64();
        body.u64();
        const uint64_t offset = body.u64();
        const uint64_t length = body.u64();
        chunks.push_back({offset, length});
      }
      if (op == kAttachmentIndex) {
        const uint64_t offset = body.u64();
        attachments.push_back({offset, body.u64()});
      }
      if (op == kMetadataIndex) {
        const uint64_t offset = body.u64();
        metadata.push_back({offset, body.u64()});
      }
      if (!body.ok) return false;
      in.i += std::size_t(len);
    }
    if (!in.ok) return false;
    {
      In header{bytes.data() + 8, n - 8};
      if (header.u8() == kHeader && header.need(header.u64())) {
        out.profile = header.str();
        out.library = header.str();
      }
    }
    std::vector<uint8_t> scratch;
    auto recordAt = [&](const Index& x, uint8_t want, In* body) {
      if (x.offset + 9 > n || x.length < 9 || x.offset + x.length > n) return false;
      In head{bytes.data() + x.offset, 9};
      if (head.u8() != want || head.u64() + 9 != x.length) return false;
      *body = In{bytes.data() + x.offset + 9, std::size_t(x.length - 9)};
      return true;
    };
    for (const Index& c : chunks) {
      In body{nullptr, 0};
      if (!recordAt(c, kChunk, &body)) return false;
      if (parseChunk(body, scratch))
        ++out.report.chunks_ok;
      else
        ++out.report.chunks_bad_crc;
    }
    for (const Index& a : attachments) {
      In body{nullptr, 0};
      if (!recordAt(a, kAttachment, &body) || !parseAttachment(body)) return false;
    }
    for (const Index& m : metadata) {
      In body{nullptr, 0};
      if (!recordAt(m, kMetadata, &body) || !parseMetadata(body)) return false;
    }
    out.report.used_index = true;
    out.report.bytes_readable = n;
    return true;
  }
};

}  // namespace

Result<Contents> readBuffer(const std::vector<uint8_t>& bytes, ReadMode mode) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    return badInput("not an MCAP file (no MCAP magic at the start)");
  }
  Contents c;
  c.report.bytes_total = bytes.size();
  Parser parser{bytes, c};
  if (mode == ReadMode::kIndexed && parser.indexed()) return c;
  if (mode == ReadMode::kLinear) {
    // Still say whether the file was closed: a footer and magic at its end.
    const std::size_t n = bytes.size();
    if (n >= 8 + 29 + 8 && std::memcmp(bytes.data() + n - 8, kMagic, 8) == 0 &&
        bytes[n - 8 - 29] == kFooter) {
      c.report.has_footer = true;
      uint64_t summary_start = 0;
      for (int i = 0; i < 8; ++i)
        summary_start |= uint64_t(bytes[n - 8 - 20 + std::size_t(i)]) << (8 * i);
      c.report.has_summary = summary_start != 0;
    }
  }
  // A summary that did not lead to every chunk may have left partial results.
  const bool footer = c.report.has_footer, summary = c.report.has_summary;
  c = Contents{};
  c.report.bytes_total = bytes.size();
  c.report.has_footer = footer;
  c.report.has_summary = summary;
  Parser linear{bytes, c};
  linear.linear();
  return c;
}

Result<Contents> read(const std::string& path, ReadMode mode) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound(path + ": cannot open");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  auto got = readBuffer(bytes, mode);
  if (!got) return got.status().withContext(path);
  return got;
}

}  // namespace fringe::io::mcap
