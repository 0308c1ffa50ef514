#pragma once
// Internal to log/mcap: little-endian encoding and bounds-checked decoding of MCAP records,
// CRC-32 and chunk (de)compression. Every length read from a file is checked against the bytes
// that remain before anything is allocated; errors name the file and the byte offset.

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/byte_buffer.hpp"
#include "common/result.hpp"
#include "log/mcap/records.hpp"

namespace semexp::mcap::detail {

static_assert(std::endian::native == std::endian::little, "MCAP encoding assumes little endian");

// zlib-compatible CRC-32 (IEEE 802.3). crc32_update(0, ...) starts a new checksum. Uses
// PCLMULQDQ where the CPU has it; crc32_portable is the table-driven version.
uint32_t crc32_update(uint32_t crc, std::span<const uint8_t> data);
uint32_t crc32_portable(uint32_t crc, std::span<const uint8_t> data);
inline uint32_t crc32(std::span<const uint8_t> data) { return crc32_update(0, data); }

// Where bytes come from, for error messages: "run.mcap: byte 1234: ..." or, inside a chunk,
// "run.mcap: chunk at byte 1000, uncompressed byte 56: ...".
struct Location {
  std::string_view file;
  uint64_t base = 0;                   // file offset (or uncompressed chunk offset) of byte 0
  int64_t chunk_offset = -1;           // the chunk record's file offset when inside a chunk
  std::string at(uint64_t pos) const;  // "run.mcap: byte N"
};
Status bad(const Location& loc, uint64_t pos, const std::string& what,
           ErrorCode code = ErrorCode::kBadInput);

// Appends little-endian fields to a byte vector.
class Out {
 public:
  explicit Out(std::vector<uint8_t>* buf) : b_(buf) {}
  void u8(uint8_t v) { b_->push_back(v); }
  void u16(uint16_t v) { raw(&v, 2); }
  void u32(uint32_t v) { raw(&v, 4); }
  void u64(uint64_t v) { raw(&v, 8); }
  void str(std::string_view s) {
    u32(static_cast<uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void bytes32(std::span<const uint8_t> d) {
    u32(static_cast<uint32_t>(d.size()));
    raw(d.data(), d.size());
  }
  void raw(const void* p, size_t n) {
    // insert copies without first zero-filling (resize + memcpy would touch the bytes twice).
    const auto* q = static_cast<const uint8_t*>(p);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-overflow"  // GCC 12 false positive on insert
#endif
    b_->insert(b_->end(), q, q + n);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  }
  void string_map(const std::map<std::string, std::string>& m);
  size_t size() const { return b_->size(); }
  std::span<const uint8_t> view(size_t from) const {
    return std::span<const uint8_t>(*b_).subspan(from);
  }
  // Starts a record: opcode and a length placeholder; end_record patches the length.
  size_t begin_record(Opcode op) {
    u8(static_cast<uint8_t>(op));
    size_t at = b_->size();
    u64(0);
    return at;
  }
  void end_record(size_t len_at) {
    uint64_t len = b_->size() - len_at - 8;
    std::memcpy(b_->data() + len_at, &len, 8);
  }

 private:
  std::vector<uint8_t>* b_;
};

// Serialises each record type (opcode, length, fields). `pad` appends extra bytes at the end of
// the record content, which readers must skip (only the conformance corpus's `pad` variants).
void put_header(Out& o, const Header& h, size_t pad = 0);
void put_footer(Out& o, const Footer& f);
void put_schema(Out& o, const Schema& s, size_t pad = 0);
void put_channel(Out& o, const Channel& c, size_t pad = 0);
void put_message(Out& o, uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                 uint64_t publish_time, std::span<const uint8_t> data);
void put_message_index(Out& o, uint16_t channel_id,
                       std::span<const std::pair<uint64_t, uint64_t>> entries, size_t pad = 0);
void put_chunk_index(Out& o, const ChunkIndex& c, size_t pad = 0);
// Attachment: the CRC covers log_time .. data; returns the record's total length.
void put_attachment(Out& o, uint64_t log_time, uint64_t create_time, std::string_view name,
                    std::string_view media_type, std::span<const uint8_t> data, bool crc,
                    size_t pad = 0);
void put_attachment_index(Out& o, const AttachmentIndex& a, size_t pad = 0);
void put_statistics(Out& o, const Statistics& s, size_t pad = 0);
void put_metadata(Out& o, const Metadata& m, size_t pad = 0);
void put_metadata_index(Out& o, const MetadataIndex& m, size_t pad = 0);
void put_summary_offset(Out& o, const SummaryOffset& s, size_t pad = 0);
void put_data_end(Out& o, uint32_t crc);

// Bounds-checked reader over one record body.
class Cursor {
 public:
  Cursor(std::span<const uint8_t> d, const Location& loc, uint64_t body_pos, const char* what)
      : d_(d), loc_(loc), body_pos_(body_pos), what_(what) {}
  Status u8(uint8_t* v) { return fixed(v, 1, "uint8"); }
  Status u16(uint16_t* v) { return fixed(v, 2, "uint16"); }
  Status u32(uint32_t* v) { return fixed(v, 4, "uint32"); }
  Status u64(uint64_t* v) { return fixed(v, 8, "uint64"); }
  Status str(std::string* s, const char* field);
  Status bytes32(std::span<const uint8_t>* s, const char* field);
  Status bytes64(std::span<const uint8_t>* s, const char* field);
  Status string_map(std::map<std::string, std::string>* m, const char* field);
  size_t pos() const { return p_; }
  size_t left() const { return d_.size() - p_; }
  Status fail(const std::string& why) const;

 private:
  Status fixed(void* v, size_t n, const char* type);
  std::span<const uint8_t> d_;
  const Location& loc_;
  uint64_t body_pos_;
  const char* what_;
  size_t p_ = 0;
};

// Parses a record body (the bytes after opcode and length). `body_pos` is the body's position
// in loc's coordinates. Unknown opcodes give UnknownRecord.
Result<RecordValue> parse_record(uint8_t opcode, std::span<const uint8_t> body, const Location& loc,
                                 uint64_t body_pos);

// The record at *pos of an uncompressed chunk; advances *pos past it.
Result<Record> next_in_chunk(std::span<const uint8_t> chunk, size_t* pos, const Location& loc);
// Fast path for readers: the bounds-checked record header at *pos, and for a Message its
// channel and log time; advances *pos past the record.
struct RecordHead {
  bool is_message = false;
  uint16_t channel_id = 0;
  uint64_t log_time = 0;
};
Result<RecordHead> next_message_header(std::span<const uint8_t> chunk, size_t* pos,
                                       const Location& loc);

// The uncompressed size of the largest chunk a reader accepts (larger chunks are refused rather
// than allocated): 2 GiB.
inline constexpr uint64_t kMaxChunkUncompressed = uint64_t{2} << 30;

// Decompresses `in` into `out` (resized to exactly `uncompressed_size`, reusing its capacity).
// The output grows only as the decompressor produces bytes, so a lying size cannot make it
// allocate much more than the real content.
Status decompress(std::string_view compression, std::span<const uint8_t> in,
                  uint64_t uncompressed_size, semexp::ByteBuffer* out, const Location& loc,
                  uint64_t pos);

}  // namespace semexp::mcap::detail
