#include "log/mcap/writer.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "log/mcap/codec.hpp"

namespace semexp::mcap {

using detail::Out;

// Where the bytes go: a file descriptor or a caller's vector.
struct Writer::Sink {
  std::string path;
  int fd = -1;
  std::vector<uint8_t>* mem = nullptr;

  ~Sink() {
    if (fd >= 0) ::close(fd);
  }
  Status write(std::span<const uint8_t> b) {
    if (mem) {
      mem->insert(mem->end(), b.begin(), b.end());
      return {};
    }
    if (fd < 0) return error(ErrorCode::kIo, path + ": writer is closed");
    const uint8_t* p = b.data();
    size_t n = b.size();
    while (n > 0) {
      ssize_t w = ::write(fd, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        return error(ErrorCode::kIo, path + ": write failed: " + std::strerror(errno));
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
    return {};
  }
  Status sync() {
    if (fd >= 0 && ::fsync(fd) != 0) {
      return error(ErrorCode::kIo, path + ": fsync failed: " + std::strerror(errno));
    }
    return {};
  }
};

namespace {
constexpr size_t kDrainAt = 1 << 20;  // staged small-record bytes before they are written
}

Result<std::unique_ptr<Writer>> Writer::open(const std::string& path, WriterOptions options) {
  // O_NONBLOCK: a FIFO without a reader fails at once (ENXIO) instead of blocking for ever;
  // the descriptor is made blocking again for the writes.
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NONBLOCK, 0644);
  if (fd >= 0) {
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  }
  if (fd < 0) {
    return error(ErrorCode::kIo, path + ": cannot create: " +
                                     (errno == ENXIO ? std::string("a FIFO that nothing reads")
                                                     : std::string(std::strerror(errno))));
  }
  auto sink = std::make_unique<Sink>();
  sink->path = path;
  sink->fd = fd;
  std::unique_ptr<Writer> w(new Writer(std::move(sink), std::move(options)));
  if (Status st = w->drain(); !st) return st;
  return w;
}

std::unique_ptr<Writer> Writer::to_buffer(std::vector<uint8_t>* out, WriterOptions options) {
  auto sink = std::make_unique<Sink>();
  sink->path = "(buffer)";
  sink->mem = out;
  return std::unique_ptr<Writer>(new Writer(std::move(sink), std::move(options)));
}

Writer::Writer(std::unique_ptr<Sink> sink, WriterOptions options)
    : sink_(std::move(sink)), opt_(std::move(options)) {
  Out o(&out_);
  o.raw(kMagic, sizeof kMagic);
  detail::put_header(o, Header{opt_.profile, opt_.library}, opt_.pad_records);
  if (opt_.use_chunks) {
    chunk_.reserve(static_cast<size_t>(std::min<uint64_t>(opt_.chunk_size, 64 << 20)) + 4096);
  }
  if (opt_.compression == Compression::kZstd) {
    ZSTD_CCtx* z = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(z, ZSTD_c_compressionLevel, opt_.compression_level);
    ZSTD_CCtx_setParameter(z, ZSTD_c_checksumFlag, 0);
    zstd_ = z;
  } else if (opt_.compression == Compression::kLz4) {
    LZ4F_cctx* c = nullptr;
    LZ4F_createCompressionContext(&c, LZ4F_VERSION);
    lz4_ = c;
  }
  // Sink::write to memory cannot fail; a file sink's first write is checked by open().
  if (sink_->mem) (void)drain();
}

Writer::~Writer() {
  (void)close();
  if (zstd_) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
  if (lz4_) LZ4F_freeCompressionContext(static_cast<LZ4F_cctx*>(lz4_));
}

uint64_t Writer::now() const {
  if (opt_.now_ns) return opt_.now_ns();
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::steady_clock::now().time_since_epoch())
                                   .count());
}

void Writer::open_chunk() {
  if (chunk_open_) return;
  chunk_open_ = true;
  chunk_opened_ = opt_.flush_interval_ns != 0 ? now() : 0;
}

uint64_t Writer::bytes_written() const { return emitted_ + out_.size(); }

Status Writer::emit(std::span<const uint8_t> bytes) {
  if (bytes.empty()) return {};
  if (opt_.crc_data) data_crc_ = detail::crc32_update(data_crc_, bytes);
  if (Status st = sink_->write(bytes); !st) {
    failed_ = st;
    return st;
  }
  emitted_ += bytes.size();
  return {};
}

Status Writer::drain() {
  Status st = emit(out_);
  out_.clear();
  return st;
}

Status Writer::write_schema_record(const Schema& s) {
  if (opt_.use_chunks) {
    Out o(&chunk_);
    open_chunk();
    detail::put_schema(o, s);
    if (schema_epoch_.size() <= s.id) schema_epoch_.resize(s.id + 1, 0);
    schema_epoch_[s.id] = chunk_epoch_;
    return {};
  }
  Out o(&out_);
  detail::put_schema(o, s, opt_.pad_records);
  return out_.size() >= kDrainAt ? drain() : Status{};
}

Writer::ChunkSlot& Writer::slot_for(uint16_t channel_id) {
  if (slot_of_channel_.size() <= channel_id) slot_of_channel_.resize(channel_id + 1, -1);
  int32_t& s = slot_of_channel_[channel_id];
  if (s < 0) {
    if (slots_used_ == slots_.size()) slots_.push_back({});
    s = static_cast<int32_t>(slots_used_++);
    slots_[s].channel_id = channel_id;
    slots_[s].entries.clear();
  }
  return slots_[s];
}

Status Writer::write_channel_record(const Channel& c) {
  if (opt_.use_chunks) {
    open_chunk();
    Out o(&chunk_);
    detail::put_channel(o, c);
    if (channel_epoch_.size() <= c.id) channel_epoch_.resize(c.id + 1, 0);
    channel_epoch_[c.id] = chunk_epoch_;
    if (opt_.message_indexes) slot_for(c.id);
    return {};
  }
  Out o(&out_);
  detail::put_channel(o, c, opt_.pad_records);
  return out_.size() >= kDrainAt ? drain() : Status{};
}

Result<uint16_t> Writer::add_schema(std::string name, std::string encoding,
                                    std::vector<uint8_t> data) {
  uint16_t id = schemas_.empty() ? 1 : static_cast<uint16_t>(schemas_.rbegin()->first + 1);
  if (id == 0) return error(ErrorCode::kInvalidArgument, sink_->path + ": too many schemas");
  Schema s{id, std::move(name), std::move(encoding), std::move(data)};
  if (Status st = add_schema(s); !st) return st;
  return id;
}

Status Writer::add_schema(const Schema& schema) {
  if (Status st = check(); !st) return st;
  if (closed_) return error(ErrorCode::kInvalidArgument, sink_->path + ": writer is closed");
  if (schema.id == 0) {
    return error(ErrorCode::kInvalidArgument, sink_->path + ": schema id 0 is reserved");
  }
  if (auto it = schemas_.find(schema.id); it != schemas_.end()) {
    if (it->second == schema) return {};
    return error(ErrorCode::kInvalidArgument, sink_->path + ": schema id " +
                                                  std::to_string(schema.id) +
                                                  " is already used by a different schema");
  }
  const Schema& s = schemas_.emplace(schema.id, schema).first->second;
  ++stats_.schema_count;
  return write_schema_record(s);
}

Result<uint16_t> Writer::add_channel(uint16_t schema_id, std::string topic,
                                     std::string message_encoding,
                                     std::map<std::string, std::string> metadata) {
  uint16_t id = channels_.empty() ? 1 : static_cast<uint16_t>(channels_.rbegin()->first + 1);
  if (id == 0) return error(ErrorCode::kInvalidArgument, sink_->path + ": too many channels");
  Channel c{id, schema_id, std::move(topic), std::move(message_encoding), std::move(metadata)};
  if (Status st = add_channel(c); !st) return st;
  return id;
}

Status Writer::add_channel(const Channel& channel) {
  if (Status st = check(); !st) return st;
  if (closed_) return error(ErrorCode::kInvalidArgument, sink_->path + ": writer is closed");
  if (channel.schema_id != 0 && !schemas_.count(channel.schema_id)) {
    return error(ErrorCode::kInvalidArgument,
                 sink_->path + ": channel " + std::to_string(channel.id) + " (" + channel.topic +
                     ") names unknown schema " + std::to_string(channel.schema_id));
  }
  if (auto it = channels_.find(channel.id); it != channels_.end()) {
    if (it->second == channel) return {};
    return error(ErrorCode::kInvalidArgument, sink_->path + ": channel id " +
                                                  std::to_string(channel.id) +
                                                  " is already used by a different channel");
  }
  const Channel& c = channels_.emplace(channel.id, channel).first->second;
  if (channel_by_id_.size() <= c.id) channel_by_id_.resize(c.id + 1, nullptr);
  channel_by_id_[c.id] = &c;
  ++stats_.channel_count;
  return write_channel_record(c);
}

Status Writer::ensure_in_chunk(const Channel& c) {
  // A chunk must be readable on its own (recovery, partial reads): the channel and its schema
  // are written into every chunk that holds one of its messages.
  if (c.schema_id != 0 &&
      (schema_epoch_.size() <= c.schema_id || schema_epoch_[c.schema_id] != chunk_epoch_)) {
    if (Status st = write_schema_record(schemas_.at(c.schema_id)); !st) return st;
  }
  if (channel_epoch_.size() <= c.id || channel_epoch_[c.id] != chunk_epoch_) {
    if (Status st = write_channel_record(c); !st) return st;
  }
  return {};
}

Status Writer::write_message(uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                             uint64_t publish_time, std::span<const uint8_t> data) {
  if (!failed_.is_ok()) return failed_;
  if (closed_) return error(ErrorCode::kInvalidArgument, sink_->path + ": writer is closed");
  const Channel* c = channel_id < channel_by_id_.size() ? channel_by_id_[channel_id] : nullptr;
  if (!c) {
    return error(ErrorCode::kInvalidArgument,
                 sink_->path + ": message on unknown channel " + std::to_string(channel_id));
  }
  if (stats_.message_count == 0 || log_time < stats_.message_start_time) {
    stats_.message_start_time = log_time;
  }
  if (stats_.message_count == 0 || log_time > stats_.message_end_time) {
    stats_.message_end_time = log_time;
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (!opt_.use_chunks) {
    Out o(&out_);
    detail::put_message(o, channel_id, sequence, log_time, publish_time, data);
    return out_.size() >= kDrainAt ? drain() : Status{};
  }
  open_chunk();
  if (Status st = ensure_in_chunk(*c); !st) return st;
  if (chunk_messages_ == 0 || log_time < chunk_start_time_) chunk_start_time_ = log_time;
  if (chunk_messages_ == 0 || log_time > chunk_end_time_) chunk_end_time_ = log_time;
  ++chunk_messages_;
  if (opt_.message_indexes) slot_for(channel_id).entries.emplace_back(log_time, chunk_.size());
  Out o(&chunk_);
  detail::put_message(o, channel_id, sequence, log_time, publish_time, data);
  if (chunk_.size() >= opt_.chunk_size) return close_chunk();
  if (opt_.flush_interval_ns != 0 && now() - chunk_opened_ >= opt_.flush_interval_ns) {
    return close_chunk();
  }
  return {};
}

Status Writer::write_attachment(uint64_t log_time, uint64_t create_time, std::string name,
                                std::string media_type, std::span<const uint8_t> data) {
  if (Status st = check(); !st) return st;
  if (closed_) return error(ErrorCode::kInvalidArgument, sink_->path + ": writer is closed");
  uint64_t offset = bytes_written();
  Out o(&out_);
  detail::put_attachment(o, log_time, create_time, name, media_type, data, opt_.crc_data,
                         opt_.pad_records);
  uint64_t length = bytes_written() - offset;
  ++stats_.attachment_count;
  if (opt_.attachment_indexes) {
    attachment_indexes_.push_back(AttachmentIndex{offset, length, log_time, create_time,
                                                  data.size(), std::move(name),
                                                  std::move(media_type)});
  }
  return out_.size() >= kDrainAt ? drain() : Status{};
}

Status Writer::write_metadata(std::string name, std::map<std::string, std::string> metadata) {
  if (Status st = check(); !st) return st;
  if (closed_) return error(ErrorCode::kInvalidArgument, sink_->path + ": writer is closed");
  uint64_t offset = bytes_written();
  Out o(&out_);
  Metadata m{std::move(name), std::move(metadata)};
  detail::put_metadata(o, m, opt_.pad_records);
  ++stats_.metadata_count;
  if (opt_.metadata_indexes) {
    metadata_indexes_.push_back(MetadataIndex{offset, bytes_written() - offset, m.name});
  }
  return out_.size() >= kDrainAt ? drain() : Status{};
}

Status Writer::compress(std::span<const uint8_t> in) {
  if (opt_.compression == Compression::kZstd) {
    auto* z = static_cast<ZSTD_CCtx*>(zstd_);
    compressed_.resize(ZSTD_compressBound(in.size()));
    size_t n = ZSTD_compress2(z, compressed_.data(), compressed_.size(), in.data(), in.size());
    if (ZSTD_isError(n)) {
      return failed_ = error(ErrorCode::kInternal,
                             sink_->path + ": zstd compression failed: " + ZSTD_getErrorName(n));
    }
    compressed_.resize(n);
  } else {
    LZ4F_preferences_t prefs;
    std::memset(&prefs, 0, sizeof prefs);
    prefs.frameInfo.blockSizeID = LZ4F_max4MB;
    prefs.frameInfo.blockMode = LZ4F_blockIndependent;
    prefs.frameInfo.contentSize = in.size();
    prefs.compressionLevel = opt_.compression_level > 2 ? opt_.compression_level : 0;
    compressed_.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    auto* cctx = static_cast<LZ4F_cctx*>(lz4_);
    size_t n = LZ4F_compressBegin(cctx, compressed_.data(), compressed_.size(), &prefs);
    if (!LZ4F_isError(n)) {
      size_t m = LZ4F_compressUpdate(cctx, compressed_.data() + n, compressed_.size() - n,
                                     in.data(), in.size(), nullptr);
      n = LZ4F_isError(m) ? m : n + m;
    }
    if (!LZ4F_isError(n)) {
      size_t m = LZ4F_compressEnd(cctx, compressed_.data() + n, compressed_.size() - n, nullptr);
      n = LZ4F_isError(m) ? m : n + m;
    }
    if (LZ4F_isError(n)) {
      return failed_ = error(ErrorCode::kInternal,
                             sink_->path + ": lz4 compression failed: " + LZ4F_getErrorName(n));
    }
    compressed_.resize(n);
  }
  return {};
}

Status Writer::close_chunk() {
  if (!chunk_open_) return {};
  const uint64_t chunk_start = bytes_written();
  const bool compressed = opt_.compression != Compression::kNone;
  if (compressed) {
    if (Status st = compress(chunk_); !st) return st;
  }
  std::span<const uint8_t> records =
      compressed ? std::span<const uint8_t>(compressed_) : std::span<const uint8_t>(chunk_);
  const std::string compression = compression_name(opt_.compression);
  const uint32_t crc = opt_.crc_chunks ? detail::crc32(chunk_) : 0;

  // Chunk header into the staging buffer, then the records straight from their buffer.
  Out o(&out_);
  o.u8(static_cast<uint8_t>(Opcode::kChunk));
  o.u64(8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records.size());
  o.u64(chunk_start_time_);
  o.u64(chunk_end_time_);
  o.u64(chunk_.size());
  o.u32(crc);
  o.str(compression);
  o.u64(records.size());
  if (Status st = drain(); !st) return st;
  if (Status st = emit(records); !st) return st;
  const uint64_t chunk_length = bytes_written() - chunk_start;

  ChunkIndex ci;
  ci.message_start_time = chunk_start_time_;
  ci.message_end_time = chunk_end_time_;
  ci.chunk_start_offset = chunk_start;
  ci.chunk_length = chunk_length;
  ci.compression = compression;
  ci.compressed_size = records.size();
  ci.uncompressed_size = chunk_.size();
  const uint64_t index_start = bytes_written();
  for (size_t i = 0; i < slots_used_; ++i) {
    ci.message_index_offsets.emplace_back(slots_[i].channel_id, bytes_written());
    detail::put_message_index(o, slots_[i].channel_id, slots_[i].entries, opt_.pad_records);
    slot_of_channel_[slots_[i].channel_id] = -1;
  }
  ci.message_index_length = bytes_written() - index_start;
  if (Status st = drain(); !st) return st;
  if (opt_.chunk_indexes) chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;

  chunk_.clear();
  chunk_open_ = false;
  chunk_messages_ = 0;
  chunk_start_time_ = chunk_end_time_ = 0;
  slots_used_ = 0;
  ++chunk_epoch_;
  return {};
}

Status Writer::flush() {
  if (Status st = check(); !st) return st;
  if (closed_) return {};
  if (Status st = close_chunk(); !st) return st;
  if (Status st = drain(); !st) return st;
  return sink_->sync();
}

Status Writer::close() {
  if (closed_) return failed_;
  if (!failed_.is_ok()) {
    closed_ = true;
    return failed_;
  }
  if (Status st = close_chunk(); !st) return st;
  closed_ = true;
  Out o(&out_);
  if (Status st = drain(); !st) return st;
  detail::put_data_end(o, opt_.crc_data ? data_crc_ : 0);
  if (Status st = drain(); !st) return st;

  // Summary: schemas, channels, statistics, metadata/attachment/chunk indexes, each a group.
  const uint64_t summary_start = bytes_written();
  const size_t pad = opt_.pad_records;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, uint64_t from) {
    if (bytes_written() > from) {
      groups.push_back({static_cast<uint8_t>(op), from, bytes_written() - from});
    }
  };
  uint64_t from = bytes_written();
  if (opt_.repeat_schemas) {
    for (const auto& [id, s] : schemas_) detail::put_schema(o, s, pad);
  }
  group(Opcode::kSchema, from);
  from = bytes_written();
  if (opt_.repeat_channels) {
    for (const auto& [id, c] : channels_) detail::put_channel(o, c, pad);
  }
  group(Opcode::kChannel, from);
  from = bytes_written();
  if (opt_.statistics) detail::put_statistics(o, stats_, pad);
  group(Opcode::kStatistics, from);
  from = bytes_written();
  for (const auto& m : metadata_indexes_) detail::put_metadata_index(o, m, pad);
  group(Opcode::kMetadataIndex, from);
  from = bytes_written();
  for (const auto& a : attachment_indexes_) detail::put_attachment_index(o, a, pad);
  group(Opcode::kAttachmentIndex, from);
  from = bytes_written();
  for (const auto& c : chunk_indexes_) detail::put_chunk_index(o, c, pad);
  group(Opcode::kChunkIndex, from);
  const bool has_summary = bytes_written() > summary_start;

  uint64_t summary_offset_start = 0;
  if (opt_.summary_offsets && !groups.empty()) {
    summary_offset_start = bytes_written();
    for (const auto& g : groups) detail::put_summary_offset(o, g, pad);
  }
  Footer f{has_summary ? summary_start : 0, summary_offset_start, 0};
  // The summary CRC covers the summary and summary offset sections and the footer up to (not
  // including) the CRC field itself.
  const size_t summary_at = out_.size() - static_cast<size_t>(bytes_written() - summary_start);
  detail::put_footer(o, f);
  if (opt_.crc_summary) {
    uint32_t crc = detail::crc32(
        std::span<const uint8_t>(out_).subspan(summary_at, out_.size() - summary_at - 4));
    std::memcpy(out_.data() + out_.size() - 4, &crc, 4);
  }
  o.raw(kMagic, sizeof kMagic);
  // The summary is not part of the data section CRC, which is already written.
  const bool crc = opt_.crc_data;
  opt_.crc_data = false;
  Status st = drain();
  opt_.crc_data = crc;
  if (!st) return st;
  if (sink_->fd >= 0) {
    if (::close(sink_->fd) != 0) {
      sink_->fd = -1;
      return failed_ =
                 error(ErrorCode::kIo, sink_->path + ": close failed: " + std::strerror(errno));
    }
    sink_->fd = -1;
  }
  return {};
}

}  // namespace semexp::mcap
