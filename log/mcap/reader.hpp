#pragma once
// MCAP readers (public MCAP specification).
//  - RecordReader: streamed, every record in file order (a chunk's records in place of the
//    chunk), for damaged or unindexed files. Stops at the first damage with an error naming the
//    file and the byte offset.
//  - Reader: indexed. Reads header, footer and summary (schemas, channels, statistics, chunk /
//    attachment / metadata indexes) and delivers messages in log-time order even where chunks
//    overlap, with topic and [start, end) time filters. Without a usable summary (truncated
//    file, no chunk indexes, summary CRC mismatch) it falls back to one linear scan at open.
// Untrusted input: every length is checked against the bytes that remain before anything is
// allocated, decompressed sizes are capped by the chunk's declared size and a 2 GiB limit.
// Files are memory-mapped read-only. A Reader is immutable after open: concurrent const calls
// are safe.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/byte_buffer.hpp"
#include "common/result.hpp"
#include "log/mcap/records.hpp"

namespace semexp::mcap {

// The bytes of one file: a read-only memory map of a path, or an owned buffer.
class FileBytes {
 public:
  static Result<std::shared_ptr<const FileBytes>> map(const std::string& path);
  static std::shared_ptr<const FileBytes> own(std::vector<uint8_t> bytes, std::string name);
  ~FileBytes();
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::span<const uint8_t> bytes() const { return {data_, size_}; }
  // Bytes [offset, offset + length) (inside bytes()), for a record read once and dropped, such as
  // a chunk about to be decompressed: a mapped file copies them into `scratch` with pread, since
  // mapping fresh pages costs more than the copy (on this project's 2-core VM, reading a 100 MB
  // zstd log cold took 150 ms through the map and 100 ms this way). Owned bytes, or a failed
  // read, give the span of bytes() itself.
  std::span<const uint8_t> read(uint64_t offset, uint64_t length, ByteBuffer* scratch) const;
  const std::string& name() const { return name_; }  // the path's file name, for messages

 private:
  FileBytes() = default;
  std::string name_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  void* map_ = nullptr;
  int fd_ = -1;  // kept open with the map, for read()
  std::vector<uint8_t> owned_;
};

// Streamed reading.
class RecordReader {
 public:
  struct Options {
    bool expand_chunks = true;   // report a chunk's records in place of the chunk
    bool report_chunks = false;  // with expand_chunks: also report the Chunk record before them
    bool check_crcs = true;      // chunk, attachment CRCs (and data section CRC at DataEnd)
  };
  // `name` is used in error messages ("run.mcap: byte 1234: ...").
  RecordReader(std::span<const uint8_t> file, std::string name, Options options);
  RecordReader(std::span<const uint8_t> file, std::string name)
      : RecordReader(file, std::move(name), Options{}) {}

  // The next record into *out: true, false after the footer and closing magic, or an error (and
  // every later call returns the same error). Spans in *out are valid until the next call.
  Result<bool> next(Record* out);
  // File offset of the next top-level record (the chunk's end while inside a chunk).
  uint64_t position() const { return pos_; }
  bool inside_chunk() const { return in_chunk_; }

 private:
  Result<bool> step(Record* out, bool* again);
  Status fail(Status st) {
    failed_ = st;
    return st;
  }
  std::span<const uint8_t> file_;
  std::string name_;
  Options opt_;
  Status failed_;
  bool started_ = false, done_ = false;
  bool seen_data_end_ = false;
  uint64_t pos_ = 0;
  uint32_t data_crc_ = 0;
  uint64_t data_crc_upto_ = 0;
  // The chunk being expanded.
  bool in_chunk_ = false;
  uint64_t chunk_offset_ = 0;
  size_t chunk_pos_ = 0;
  ByteBuffer chunk_;
};

struct MessageView {
  const Channel* channel;
  const Schema* schema;  // nullptr for a channel without schema
  uint32_t sequence;
  uint64_t log_time, publish_time;
  std::span<const uint8_t> data;  // valid during the callback only
};

struct AttachmentRecord {
  uint64_t offset = 0, log_time = 0, create_time = 0;
  std::string name, media_type;
  std::vector<uint8_t> data;
};

class Reader {
 public:
  // Reads header, footer and summary; checks lengths; reports CRC problems in warnings().
  static Result<Reader> open(const std::string& path);
  static Result<Reader> open_buffer(std::vector<uint8_t> bytes, std::string name = "(buffer)");
  static Result<Reader> open_bytes(std::shared_ptr<const FileBytes> bytes);

  const std::string& name() const { return file_->name(); }
  std::span<const uint8_t> bytes() const { return file_->bytes(); }
  const Header& header() const { return header_; }
  const std::string& profile() const { return header_.profile; }
  const std::string& library() const { return header_.library; }
  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  // The file's Statistics record (nullopt if it has none).
  std::optional<Statistics> statistics() const { return statistics_; }
  // The file's chunk indexes, or, without them, the chunks found by the linear scan.
  std::vector<ChunkIndex> chunk_indexes() const { return chunks_; }
  const std::vector<AttachmentIndex>& attachment_indexes() const { return attachment_indexes_; }
  const std::vector<MetadataIndex>& metadata_indexes() const { return metadata_indexes_; }
  std::optional<Footer> footer() const { return footer_; }
  bool has_summary() const { return summary_ok_; }
  // True when messages are located from chunk indexes; false after a linear scan.
  bool indexed() const { return indexed_; }
  // Problems found at open that did not prevent reading (CRC mismatch, truncation, ...).
  const std::vector<std::string>& warnings() const { return warnings_; }

  // Metadata and attachment records (from the indexes, or by scanning without them).
  Result<std::vector<Metadata>> read_metadata() const;
  Result<std::vector<AttachmentRecord>> read_attachments() const;

  struct ReadOptions {
    std::vector<std::string> topics;       // empty = all
    uint64_t start = 0, end = UINT64_MAX;  // log_time in [start, end); UINT64_MAX: no end
  };
  // Messages in log-time order (ties in file order). Return false from on_message to stop.
  Status read_messages(const ReadOptions& options,
                       const std::function<bool(const MessageView&)>& on_message) const;

 private:
  struct Loose {
    uint64_t log_time, offset;
  };
  Reader() = default;
  Status load();
  Status read_summary();
  Status scan();
  void find_loose_messages(uint64_t data_start);

  std::shared_ptr<const FileBytes> file_;
  Header header_;
  std::optional<Footer> footer_;
  uint64_t footer_offset_ = 0;
  bool summary_ok_ = false, indexed_ = false;
  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunks_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<Loose> loose_;  // messages outside chunks, sorted by time
  std::vector<std::string> warnings_;
};

}  // namespace semexp::mcap
