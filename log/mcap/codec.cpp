#include "log/mcap/codec.hpp"

#include <lz4frame.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <algorithm>
#include <cstdio>
#include <limits>

namespace semexp::mcap {

std::string opcode_name(uint8_t opcode) {
  static const char* const kNames[] = {
      "",         "Header",        "Footer",        "Schema",     "Channel",         "Message",
      "Chunk",    "MessageIndex",  "ChunkIndex",    "Attachment", "AttachmentIndex", "Statistics",
      "Metadata", "MetadataIndex", "SummaryOffset", "DataEnd"};
  if (opcode >= 1 && opcode <= 0x0F) return kNames[opcode];
  char buf[32];
  std::snprintf(buf, sizeof buf, "Unknown(0x%02x)", opcode);
  return buf;
}

const char* compression_name(Compression c) {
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

std::optional<Compression> compression_option(std::string_view name) {
  if (name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  return std::nullopt;
}

}  // namespace semexp::mcap

namespace semexp::mcap::detail {

std::string Location::at(uint64_t pos) const {
  std::string s(file);
  if (chunk_offset >= 0) {
    // The file offset first, as for any other record, then where in the chunk's records.
    s += ": byte " + std::to_string(chunk_offset) + " (a chunk), uncompressed byte " +
         std::to_string(base + pos) + " of its records";
  } else {
    s += ": byte " + std::to_string(base + pos);
  }
  return s;
}

Status bad(const Location& loc, uint64_t pos, const std::string& what, ErrorCode code) {
  return error(code, loc.at(pos) + ": " + what);
}

void Out::string_map(const std::map<std::string, std::string>& m) {
  size_t len_at = b_->size();
  u32(0);
  for (const auto& [k, v] : m) {
    str(k);
    str(v);
  }
  uint32_t len = static_cast<uint32_t>(b_->size() - len_at - 4);
  std::memcpy(b_->data() + len_at, &len, 4);
}

namespace {
// The conformance corpus pads with these bytes (any bytes would do: readers skip them).
void put_pad(Out& o, size_t pad) {
  static const uint8_t kPad[3] = {0x01, 0xFF, 0xFF};
  for (size_t i = 0; i < pad; ++i) o.u8(kPad[i % 3]);
}
}  // namespace

void put_header(Out& o, const Header& h, size_t pad) {
  size_t at = o.begin_record(Opcode::kHeader);
  o.str(h.profile);
  o.str(h.library);
  put_pad(o, pad);
  o.end_record(at);
}

void put_footer(Out& o, const Footer& f) {
  size_t at = o.begin_record(Opcode::kFooter);
  o.u64(f.summary_start);
  o.u64(f.summary_offset_start);
  o.u32(f.summary_crc);
  o.end_record(at);
}

void put_schema(Out& o, const Schema& s, size_t pad) {
  size_t at = o.begin_record(Opcode::kSchema);
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.bytes32(s.data);
  put_pad(o, pad);
  o.end_record(at);
}

void put_channel(Out& o, const Channel& c, size_t pad) {
  size_t at = o.begin_record(Opcode::kChannel);
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.string_map(c.metadata);
  put_pad(o, pad);
  o.end_record(at);
}

void put_message(Out& o, uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                 uint64_t publish_time, std::span<const uint8_t> data) {
  // One resize for the whole record: this is the write path's hot spot.
  uint8_t head[1 + 8 + 2 + 4 + 8 + 8];
  uint64_t len = 2 + 4 + 8 + 8 + data.size();
  head[0] = static_cast<uint8_t>(Opcode::kMessage);
  std::memcpy(head + 1, &len, 8);
  std::memcpy(head + 9, &channel_id, 2);
  std::memcpy(head + 11, &sequence, 4);
  std::memcpy(head + 15, &log_time, 8);
  std::memcpy(head + 23, &publish_time, 8);
  o.raw(head, sizeof head);
  o.raw(data.data(), data.size());
}

void put_message_index(Out& o, uint16_t channel_id,
                       std::span<const std::pair<uint64_t, uint64_t>> entries, size_t pad) {
  size_t at = o.begin_record(Opcode::kMessageIndex);
  o.u16(channel_id);
  o.u32(static_cast<uint32_t>(entries.size() * 16));
  for (const auto& [t, off] : entries) {
    o.u64(t);
    o.u64(off);
  }
  put_pad(o, pad);
  o.end_record(at);
}

void put_chunk_index(Out& o, const ChunkIndex& c, size_t pad) {
  size_t at = o.begin_record(Opcode::kChunkIndex);
  o.u64(c.message_start_time);
  o.u64(c.message_end_time);
  o.u64(c.chunk_start_offset);
  o.u64(c.chunk_length);
  o.u32(static_cast<uint32_t>(c.message_index_offsets.size() * 10));
  for (const auto& [id, off] : c.message_index_offsets) {
    o.u16(id);
    o.u64(off);
  }
  o.u64(c.message_index_length);
  o.str(c.compression);
  o.u64(c.compressed_size);
  o.u64(c.uncompressed_size);
  put_pad(o, pad);
  o.end_record(at);
}

void put_attachment(Out& o, uint64_t log_time, uint64_t create_time, std::string_view name,
                    std::string_view media_type, std::span<const uint8_t> data, bool crc,
                    size_t pad) {
  size_t at = o.begin_record(Opcode::kAttachment);
  size_t crc_from = o.size();
  o.u64(log_time);
  o.u64(create_time);
  o.str(name);
  o.str(media_type);
  o.u64(data.size());
  o.raw(data.data(), data.size());
  uint32_t c = crc ? crc32(o.view(crc_from)) : 0;
  o.u32(c);
  put_pad(o, pad);
  o.end_record(at);
}

void put_attachment_index(Out& o, const AttachmentIndex& a, size_t pad) {
  size_t at = o.begin_record(Opcode::kAttachmentIndex);
  o.u64(a.offset);
  o.u64(a.length);
  o.u64(a.log_time);
  o.u64(a.create_time);
  o.u64(a.data_size);
  o.str(a.name);
  o.str(a.media_type);
  put_pad(o, pad);
  o.end_record(at);
}

void put_statistics(Out& o, const Statistics& s, size_t pad) {
  size_t at = o.begin_record(Opcode::kStatistics);
  o.u64(s.message_count);
  o.u16(s.schema_count);
  o.u32(s.channel_count);
  o.u32(s.attachment_count);
  o.u32(s.metadata_count);
  o.u32(s.chunk_count);
  o.u64(s.message_start_time);
  o.u64(s.message_end_time);
  o.u32(static_cast<uint32_t>(s.channel_message_counts.size() * 10));
  for (const auto& [id, n] : s.channel_message_counts) {
    o.u16(id);
    o.u64(n);
  }
  put_pad(o, pad);
  o.end_record(at);
}

void put_metadata(Out& o, const Metadata& m, size_t pad) {
  size_t at = o.begin_record(Opcode::kMetadata);
  o.str(m.name);
  o.string_map(m.metadata);
  put_pad(o, pad);
  o.end_record(at);
}

void put_metadata_index(Out& o, const MetadataIndex& m, size_t pad) {
  size_t at = o.begin_record(Opcode::kMetadataIndex);
  o.u64(m.offset);
  o.u64(m.length);
  o.str(m.name);
  put_pad(o, pad);
  o.end_record(at);
}

void put_summary_offset(Out& o, const SummaryOffset& s, size_t pad) {
  size_t at = o.begin_record(Opcode::kSummaryOffset);
  o.u8(s.group_opcode);
  o.u64(s.group_start);
  o.u64(s.group_length);
  put_pad(o, pad);
  o.end_record(at);
}

void put_data_end(Out& o, uint32_t crc) {
  size_t at = o.begin_record(Opcode::kDataEnd);
  o.u32(crc);
  o.end_record(at);
}

// ---- decoding ----

Status Cursor::fail(const std::string& why) const {
  return bad(loc_, body_pos_ + p_, std::string(what_) + " record: " + why);
}

Status Cursor::fixed(void* v, size_t n, const char* type) {
  if (left() < n) {
    return fail(std::string("a ") + type + " field needs " + std::to_string(n) + " bytes, " +
                std::to_string(left()) + " left in the record");
  }
  std::memcpy(v, d_.data() + p_, n);
  p_ += n;
  return {};
}

Status Cursor::str(std::string* s, const char* field) {
  std::span<const uint8_t> b;
  if (Status st = bytes32(&b, field); !st) return st;
  s->assign(reinterpret_cast<const char*>(b.data()), b.size());
  return {};
}

Status Cursor::bytes32(std::span<const uint8_t>* s, const char* field) {
  uint32_t n = 0;
  if (left() < 4)
    return fail(std::string(field) + " length needs 4 bytes, " + std::to_string(left()) +
                " left in the record");
  std::memcpy(&n, d_.data() + p_, 4);
  if (n > left() - 4) {
    return fail(std::string(field) + " length " + std::to_string(n) + " exceeds the " +
                std::to_string(left() - 4) + " bytes left in the record");
  }
  p_ += 4;
  *s = d_.subspan(p_, n);
  p_ += n;
  return {};
}

Status Cursor::bytes64(std::span<const uint8_t>* s, const char* field) {
  uint64_t n = 0;
  if (left() < 8)
    return fail(std::string(field) + " length needs 8 bytes, " + std::to_string(left()) +
                " left in the record");
  std::memcpy(&n, d_.data() + p_, 8);
  if (n > left() - 8) {
    return fail(std::string(field) + " length " + std::to_string(n) + " exceeds the " +
                std::to_string(left() - 8) + " bytes left in the record");
  }
  p_ += 8;
  *s = d_.subspan(p_, static_cast<size_t>(n));
  p_ += static_cast<size_t>(n);
  return {};
}

Status Cursor::string_map(std::map<std::string, std::string>* m, const char* field) {
  std::span<const uint8_t> b;
  if (Status st = bytes32(&b, field); !st) return st;
  Cursor inner(b, loc_, body_pos_ + p_ - b.size(), what_);
  while (inner.left() > 0) {
    std::string k, v;
    if (Status st = inner.str(&k, "map key"); !st) return st;
    if (Status st = inner.str(&v, "map value"); !st) return st;
    (*m)[std::move(k)] = std::move(v);
  }
  return {};
}

namespace {

#define SEMEXP_TRY(expr)             \
  do {                               \
    if (Status _st = (expr); !_st) { \
      return _st;                    \
    }                                \
  } while (0)

template <typename V>
Status u16_u64_pairs(Cursor& c, V* out, const char* field) {
  uint32_t n = 0;
  SEMEXP_TRY(c.u32(&n));
  if (n > c.left()) {
    return c.fail(std::string(field) + " length " + std::to_string(n) + " exceeds the " +
                  std::to_string(c.left()) + " bytes left in the record");
  }
  if (n % 10 != 0)
    return c.fail(std::string(field) + " length " + std::to_string(n) + " is not a multiple of 10");
  for (uint32_t i = 0; i < n / 10; ++i) {
    uint16_t k = 0;
    uint64_t v = 0;
    SEMEXP_TRY(c.u16(&k));
    SEMEXP_TRY(c.u64(&v));
    if constexpr (std::is_same_v<V, std::map<uint16_t, uint64_t>>) {
      (*out)[k] = v;
    } else {
      out->emplace_back(k, v);
    }
  }
  return {};
}

}  // namespace

Result<RecordValue> parse_record(uint8_t opcode, std::span<const uint8_t> body, const Location& loc,
                                 uint64_t body_pos) {
  std::string what = opcode_name(opcode);
  Cursor c(body, loc, body_pos, what.c_str());
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: {
      Header h;
      SEMEXP_TRY(c.str(&h.profile, "profile"));
      SEMEXP_TRY(c.str(&h.library, "library"));
      return RecordValue(std::move(h));
    }
    case Opcode::kFooter: {
      Footer f;
      SEMEXP_TRY(c.u64(&f.summary_start));
      SEMEXP_TRY(c.u64(&f.summary_offset_start));
      SEMEXP_TRY(c.u32(&f.summary_crc));
      return RecordValue(f);
    }
    case Opcode::kSchema: {
      Schema s;
      std::span<const uint8_t> d;
      SEMEXP_TRY(c.u16(&s.id));
      SEMEXP_TRY(c.str(&s.name, "name"));
      SEMEXP_TRY(c.str(&s.encoding, "encoding"));
      SEMEXP_TRY(c.bytes32(&d, "data"));
      s.data.assign(d.begin(), d.end());
      return RecordValue(std::move(s));
    }
    case Opcode::kChannel: {
      Channel ch;
      SEMEXP_TRY(c.u16(&ch.id));
      SEMEXP_TRY(c.u16(&ch.schema_id));
      SEMEXP_TRY(c.str(&ch.topic, "topic"));
      SEMEXP_TRY(c.str(&ch.message_encoding, "message_encoding"));
      SEMEXP_TRY(c.string_map(&ch.metadata, "metadata"));
      return RecordValue(std::move(ch));
    }
    case Opcode::kMessage: {
      Message m;
      SEMEXP_TRY(c.u16(&m.channel_id));
      SEMEXP_TRY(c.u32(&m.sequence));
      SEMEXP_TRY(c.u64(&m.log_time));
      SEMEXP_TRY(c.u64(&m.publish_time));
      m.data = body.subspan(c.pos());
      return RecordValue(m);
    }
    case Opcode::kChunk: {
      Chunk ch;
      SEMEXP_TRY(c.u64(&ch.message_start_time));
      SEMEXP_TRY(c.u64(&ch.message_end_time));
      SEMEXP_TRY(c.u64(&ch.uncompressed_size));
      SEMEXP_TRY(c.u32(&ch.uncompressed_crc));
      SEMEXP_TRY(c.str(&ch.compression, "compression"));
      SEMEXP_TRY(c.bytes64(&ch.records, "records"));
      return RecordValue(std::move(ch));
    }
    case Opcode::kMessageIndex: {
      MessageIndex mi;
      uint32_t n = 0;
      SEMEXP_TRY(c.u16(&mi.channel_id));
      SEMEXP_TRY(c.u32(&n));
      if (n > c.left()) {
        return c.fail("records length " + std::to_string(n) + " exceeds the " +
                      std::to_string(c.left()) + " bytes left in the record");
      }
      if (n % 16 != 0)
        return c.fail("records length " + std::to_string(n) + " is not a multiple of 16");
      mi.records.resize(n / 16);
      for (auto& [t, off] : mi.records) {
        SEMEXP_TRY(c.u64(&t));
        SEMEXP_TRY(c.u64(&off));
      }
      return RecordValue(std::move(mi));
    }
    case Opcode::kChunkIndex: {
      ChunkIndex ci;
      SEMEXP_TRY(c.u64(&ci.message_start_time));
      SEMEXP_TRY(c.u64(&ci.message_end_time));
      SEMEXP_TRY(c.u64(&ci.chunk_start_offset));
      SEMEXP_TRY(c.u64(&ci.chunk_length));
      SEMEXP_TRY(u16_u64_pairs(c, &ci.message_index_offsets, "message_index_offsets"));
      SEMEXP_TRY(c.u64(&ci.message_index_length));
      SEMEXP_TRY(c.str(&ci.compression, "compression"));
      SEMEXP_TRY(c.u64(&ci.compressed_size));
      SEMEXP_TRY(c.u64(&ci.uncompressed_size));
      return RecordValue(std::move(ci));
    }
    case Opcode::kAttachment: {
      Attachment a;
      SEMEXP_TRY(c.u64(&a.log_time));
      SEMEXP_TRY(c.u64(&a.create_time));
      SEMEXP_TRY(c.str(&a.name, "name"));
      SEMEXP_TRY(c.str(&a.media_type, "media_type"));
      SEMEXP_TRY(c.bytes64(&a.data, "data"));
      SEMEXP_TRY(c.u32(&a.crc));
      return RecordValue(std::move(a));
    }
    case Opcode::kAttachmentIndex: {
      AttachmentIndex a;
      SEMEXP_TRY(c.u64(&a.offset));
      SEMEXP_TRY(c.u64(&a.length));
      SEMEXP_TRY(c.u64(&a.log_time));
      SEMEXP_TRY(c.u64(&a.create_time));
      SEMEXP_TRY(c.u64(&a.data_size));
      SEMEXP_TRY(c.str(&a.name, "name"));
      SEMEXP_TRY(c.str(&a.media_type, "media_type"));
      return RecordValue(std::move(a));
    }
    case Opcode::kStatistics: {
      Statistics s;
      SEMEXP_TRY(c.u64(&s.message_count));
      SEMEXP_TRY(c.u16(&s.schema_count));
      SEMEXP_TRY(c.u32(&s.channel_count));
      SEMEXP_TRY(c.u32(&s.attachment_count));
      SEMEXP_TRY(c.u32(&s.metadata_count));
      SEMEXP_TRY(c.u32(&s.chunk_count));
      SEMEXP_TRY(c.u64(&s.message_start_time));
      SEMEXP_TRY(c.u64(&s.message_end_time));
      SEMEXP_TRY(u16_u64_pairs(c, &s.channel_message_counts, "channel_message_counts"));
      return RecordValue(std::move(s));
    }
    case Opcode::kMetadata: {
      Metadata m;
      SEMEXP_TRY(c.str(&m.name, "name"));
      SEMEXP_TRY(c.string_map(&m.metadata, "metadata"));
      return RecordValue(std::move(m));
    }
    case Opcode::kMetadataIndex: {
      MetadataIndex m;
      SEMEXP_TRY(c.u64(&m.offset));
      SEMEXP_TRY(c.u64(&m.length));
      SEMEXP_TRY(c.str(&m.name, "name"));
      return RecordValue(std::move(m));
    }
    case Opcode::kSummaryOffset: {
      SummaryOffset s;
      SEMEXP_TRY(c.u8(&s.group_opcode));
      SEMEXP_TRY(c.u64(&s.group_start));
      SEMEXP_TRY(c.u64(&s.group_length));
      return RecordValue(s);
    }
    case Opcode::kDataEnd: {
      DataEnd d;
      SEMEXP_TRY(c.u32(&d.data_section_crc));
      return RecordValue(d);
    }
  }
  return RecordValue(UnknownRecord{opcode, body});
}

Result<Record> next_in_chunk(std::span<const uint8_t> chunk, size_t* pos, const Location& loc) {
  const size_t at = *pos;
  const size_t left = chunk.size() - at;
  if (left < 9) {
    return bad(loc, at,
               "record header needs 9 bytes, " + std::to_string(left) + " left in the chunk");
  }
  const uint8_t opcode = chunk[at];
  uint64_t len = 0;
  std::memcpy(&len, chunk.data() + at + 1, 8);
  if (len > left - 9) {
    return bad(loc, at,
               opcode_name(opcode) + " record length " + std::to_string(len) + " exceeds the " +
                   std::to_string(left - 9) + " bytes left in the chunk");
  }
  auto v = parse_record(opcode, chunk.subspan(at + 9, static_cast<size_t>(len)), loc, at + 9);
  if (!v) return v.status();
  *pos = at + 9 + static_cast<size_t>(len);
  Record r;
  r.opcode = opcode;
  r.offset = at;
  r.length = len;
  r.in_chunk = true;
  r.value = std::move(*v);
  return r;
}

Result<RecordHead> next_message_header(std::span<const uint8_t> chunk, size_t* pos,
                                       const Location& loc) {
  const size_t at = *pos;
  const size_t left = chunk.size() - at;
  if (left < 9) {
    return bad(loc, at,
               "record header needs 9 bytes, " + std::to_string(left) + " left in the chunk");
  }
  const uint8_t opcode = chunk[at];
  uint64_t len = 0;
  std::memcpy(&len, chunk.data() + at + 1, 8);
  if (len > left - 9) {
    return bad(loc, at,
               opcode_name(opcode) + " record length " + std::to_string(len) + " exceeds the " +
                   std::to_string(left - 9) + " bytes left in the chunk");
  }
  RecordHead h;
  if (opcode == static_cast<uint8_t>(Opcode::kMessage)) {
    if (len < 22) {
      return bad(loc, at,
                 "Message record length " + std::to_string(len) +
                     " is shorter than its 22 bytes of fields");
    }
    h.is_message = true;
    std::memcpy(&h.channel_id, chunk.data() + at + 9, 2);
    std::memcpy(&h.log_time, chunk.data() + at + 9 + 6, 8);
  }
  *pos = at + 9 + static_cast<size_t>(len);
  return h;
}

// ---- decompression ----

namespace {

// One call of a streaming decompressor: continues the input where the last call stopped and
// writes up to `cap` bytes at `dst`.
struct Step {
  size_t written = 0;
  bool frame_complete = false;  // the decompressor is at the end of a frame
  bool done = false;            // frame complete and the input used up as far as the codec goes
  bool input_used_up = false;
};

Status size_mismatch(const Location& loc, uint64_t pos, size_t produced, size_t want) {
  return bad(loc, pos,
             "chunk decompresses to " + std::to_string(produced) + " bytes but declares " +
                 std::to_string(want),
             ErrorCode::kCorrupt);
}

// Runs `step` until the chunk is decompressed, growing `out` (never past `want`), and checks
// that the data produces exactly `want` bytes and ends at the end of a frame. The same checks for
// every codec.
template <typename StepFn>
Status drain(StepFn&& step, const char* codec, size_t want, ByteBuffer* out, const Location& loc,
             uint64_t pos) {
  size_t produced = 0;
  for (;;) {
    if (produced == out->size()) {
      if (out->size() == want) {
        // Output full: the frame must end here with nothing more to produce.
        uint8_t probe = 0;
        Result<Step> r = step(&probe, 1);
        if (!r) return r.status();
        if (r->written != 0) {
          return bad(loc, pos,
                     std::string(codec) + " chunk decompresses to more than its declared " +
                         std::to_string(want) + " bytes",
                     ErrorCode::kCorrupt);
        }
        if (!r->frame_complete) {
          return bad(loc, pos, std::string(codec) + " chunk data ends inside a frame",
                     ErrorCode::kCorrupt);
        }
        break;
      }
      // Double the working size, never past the declared size.
      const size_t next = std::max<size_t>(out->size() * 2, 1 << 16);
      out->resize(static_cast<size_t>(std::min<uint64_t>(next, want)));
    }
    Result<Step> r = step(out->data() + produced, out->size() - produced);
    if (!r) return r.status();
    produced += r->written;
    if (r->done) break;
    if (r->written == 0 && r->input_used_up && produced < out->size()) {
      return bad(loc, pos, std::string(codec) + " chunk data ends inside a frame",
                 ErrorCode::kCorrupt);
    }
  }
  if (produced != want) return size_mismatch(loc, pos, produced, want);
  out->resize(produced);
  return {};
}

}  // namespace

Status decompress(std::string_view compression, std::span<const uint8_t> in,
                  uint64_t uncompressed_size, ByteBuffer* out, const Location& loc, uint64_t pos) {
  if (uncompressed_size > kMaxChunkUncompressed) {
    return bad(loc, pos,
               "chunk uncompressed size " + std::to_string(uncompressed_size) +
                   " exceeds the reader's limit of " + std::to_string(kMaxChunkUncompressed));
  }
  const size_t want = static_cast<size_t>(uncompressed_size);
  if (compression.empty()) {
    if (in.size() != want) {
      return bad(loc, pos,
                 "uncompressed chunk holds " + std::to_string(in.size()) + " bytes but declares " +
                     std::to_string(want),
                 ErrorCode::kCorrupt);
    }
    out->assign(in.begin(), in.end());
    return {};
  }
  // Start from a size the input can plausibly produce; grow as output appears.
  out->resize(static_cast<size_t>(
      std::min<uint64_t>(want, std::max<uint64_t>(uint64_t{in.size()} * 8, 1 << 16))));
  if (compression == "zstd") {
    static thread_local ZSTD_DCtx* dctx = ZSTD_createDCtx();
    ZSTD_DCtx_reset(dctx, ZSTD_reset_session_only);
    // One call straight into the output when the frame header agrees with the declared size and
    // the ratio is plausible (at most 64:1, so a lying header cannot make a large allocation);
    // streaming would decode into the context's window and copy from there.
    if (ZSTD_getFrameContentSize(in.data(), in.size()) == uint64_t{want} &&
        want <= std::max<size_t>(in.size() * 64, 1 << 16)) {
      out->resize(want);
      const size_t r = ZSTD_decompressDCtx(dctx, out->data(), want, in.data(), in.size());
      if (ZSTD_isError(r)) {
        return bad(loc, pos,
                   ZSTD_getErrorCode(r) == ZSTD_error_dstSize_tooSmall
                       ? "zstd chunk decompresses to more than its declared " +
                             std::to_string(want) + " bytes"
                       : std::string("zstd: ") + ZSTD_getErrorName(r),
                   ErrorCode::kCorrupt);
      }
      if (r != want) return size_mismatch(loc, pos, r, want);
      return {};
    }
    ZSTD_inBuffer ib{in.data(), in.size(), 0};
    auto step = [&](uint8_t* dst, size_t cap) -> Result<Step> {
      ZSTD_outBuffer ob{dst, cap, 0};
      const size_t r = ZSTD_decompressStream(dctx, &ob, &ib);
      if (ZSTD_isError(r)) {
        return bad(loc, pos, std::string("zstd: ") + ZSTD_getErrorName(r), ErrorCode::kCorrupt);
      }
      const bool used_up = ib.pos == ib.size;
      return Step{ob.pos, r == 0, r == 0 && used_up, used_up};
    };
    return drain(step, "zstd", want, out, loc, pos);
  }
  if (compression == "lz4") {
    static thread_local LZ4F_dctx* dctx = [] {
      LZ4F_dctx* d = nullptr;
      LZ4F_createDecompressionContext(&d, LZ4F_VERSION);
      return d;
    }();
    LZ4F_resetDecompressionContext(dctx);
    size_t in_pos = 0;
    auto step = [&](uint8_t* dst, size_t cap) -> Result<Step> {
      size_t written = cap, src = in.size() - in_pos;
      const size_t r = LZ4F_decompress(dctx, dst, &written, in.data() + in_pos, &src, nullptr);
      if (LZ4F_isError(r)) {
        return bad(loc, pos, std::string("lz4: ") + LZ4F_getErrorName(r), ErrorCode::kCorrupt);
      }
      in_pos += src;
      return Step{written, r == 0, r == 0, in_pos == in.size()};
    };
    return drain(step, "lz4", want, out, loc, pos);
  }
  return bad(loc, pos, "unsupported chunk compression \"" + std::string(compression) + "\"",
             ErrorCode::kUnsupported);
}

}  // namespace semexp::mcap::detail
