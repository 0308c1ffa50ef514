#pragma once
// MCAP writer (public MCAP specification): chunks bounded by size and time, compression none /
// zstd / lz4 (frame format), message, chunk, attachment and metadata indexes, statistics,
// summary and summary offsets, CRC-32 of chunks, data section and summary. Every part can be
// switched off, so the writer can produce each variant of the MCAP conformance corpus byte for
// byte.
//
// Crash safety: a closed chunk is handed to the operating system whole (one write), followed by
// its message indexes, so after a SIGKILL every closed chunk is in the file and `recover` keeps
// it. flush() closes the open chunk and also fsyncs.
//
// Not thread safe: one thread writes.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/byte_buffer.hpp"
#include "common/result.hpp"
#include "log/mcap/records.hpp"

namespace semexp::mcap {

struct WriterOptions {
  std::string profile;  // header profile, e.g. "semexp/1"
  std::string library = "semexp";
  Compression compression = Compression::kZstd;
  int compression_level = 1;  // zstd level; lz4: <= 0 fast (default), > 2 LZ4HC
  bool use_chunks = true;
  uint64_t chunk_size = 4 << 20;               // uncompressed bytes before a chunk is closed
  uint64_t flush_interval_ns = 1'000'000'000;  // a chunk is closed at least this often; 0 = off
  bool message_indexes = true, chunk_indexes = true, statistics = true, summary_offsets = true,
       repeat_schemas = true, repeat_channels = true, attachment_indexes = true,
       metadata_indexes = true, crc_data = true, crc_chunks = true, crc_summary = true;
  // Extra bytes at the end of every record outside chunks that may carry them (all but Message,
  // Chunk, DataEnd, Footer), which readers must skip: only to reproduce the conformance corpus's
  // `pad` variants. semexp never writes padded logs.
  size_t pad_records = 0;
  // The clock flush_interval_ns is measured on, in nanoseconds; empty = std::chrono::steady_clock.
  // (Tests pass a fake clock.)
  std::function<uint64_t()> now_ns;
};

class Writer {
 public:
  // Creates (truncates) `path` and writes the magic and header.
  static Result<std::unique_ptr<Writer>> open(const std::string& path, WriterOptions options);
  // Appends the file's bytes to *out (which must outlive the writer).
  static std::unique_ptr<Writer> to_buffer(std::vector<uint8_t>* out, WriterOptions options);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Registers a schema and returns its id (1, 2, ...).
  Result<uint16_t> add_schema(std::string name, std::string encoding, std::vector<uint8_t> data);
  // Registers a schema with its own id (non-zero). Adding the same id again with the same
  // content is a no-op; with different content an error.
  Status add_schema(const Schema& schema);
  // schema_id 0 = no schema. Returns the channel id (1, 2, ...).
  Result<uint16_t> add_channel(uint16_t schema_id, std::string topic, std::string message_encoding,
                               std::map<std::string, std::string> metadata = {});
  Status add_channel(const Channel& channel);  // with its own id; same rules as add_schema

  Status write_message(uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                       uint64_t publish_time, std::span<const uint8_t> data);
  Status write_attachment(uint64_t log_time, uint64_t create_time, std::string name,
                          std::string media_type, std::span<const uint8_t> data);
  Status write_metadata(std::string name, std::map<std::string, std::string> metadata);

  // Closes the open chunk, writes it whole, and fflush+fsync: everything written so far
  // survives a SIGKILL (and, for files, a power loss).
  Status flush();
  // Data end, summary, summary offsets, footer, magic; idempotent; the destructor calls it.
  Status close();

  // Bytes in the output so far (including those still buffered).
  uint64_t bytes_written() const;
  const Statistics& statistics() const { return stats_; }

 private:
  struct Sink;
  struct ChunkSlot {
    uint16_t channel_id;
    std::vector<std::pair<uint64_t, uint64_t>> entries;
  };
  Writer(std::unique_ptr<Sink> sink, WriterOptions options);
  Status check() const { return failed_; }
  Status emit(std::span<const uint8_t> bytes);
  Status drain();
  Status close_chunk();
  Status write_schema_record(const Schema& s);
  Status write_channel_record(const Channel& c);
  Status ensure_in_chunk(const Channel& c);
  ChunkSlot& slot_for(uint16_t channel_id);
  Status compress(std::span<const uint8_t> in);
  uint64_t now() const;
  void open_chunk();

  std::unique_ptr<Sink> sink_;
  WriterOptions opt_;
  Status failed_;
  bool closed_ = false;
  uint64_t emitted_ = 0;      // bytes handed to the sink
  uint32_t data_crc_ = 0;     // CRC of the data section bytes emitted so far
  std::vector<uint8_t> out_;  // small records not yet handed to the sink

  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::vector<const Channel*> channel_by_id_;  // index = id

  // The open chunk.
  std::vector<uint8_t> chunk_;
  bool chunk_open_ = false;
  uint64_t chunk_messages_ = 0, chunk_start_time_ = 0, chunk_end_time_ = 0;
  uint64_t chunk_opened_ = 0;  // clock reading when the open chunk got its first record
  uint32_t chunk_epoch_ = 1;
  std::vector<uint32_t> schema_epoch_, channel_epoch_;  // index = id: chunk that holds it
  std::vector<int32_t> slot_of_channel_;                // index = id: slot in slots_, or -1
  std::vector<ChunkSlot> slots_;
  size_t slots_used_ = 0;
  ByteBuffer compressed_;
  void* zstd_ = nullptr;
  void* lz4_ = nullptr;

  Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
};

}  // namespace semexp::mcap
