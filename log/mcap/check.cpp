#include "log/mcap/check.hpp"

#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <optional>
#include <set>

#include "log/mcap/codec.hpp"
#include "log/mcap/reader.hpp"

namespace semexp::mcap {

using detail::Location;

namespace {

// A top-level record's head, bounds-checked.
struct Head {
  uint8_t opcode = 0;
  uint64_t len = 0;
};
std::optional<Head> head_at(std::span<const uint8_t> b, uint64_t pos) {
  if (pos > b.size() || b.size() - pos < 9) return std::nullopt;
  Head h;
  h.opcode = b[pos];
  std::memcpy(&h.len, b.data() + pos + 1, 8);
  if (h.len > b.size() - pos - 9) return std::nullopt;
  return h;
}

bool is_summary_opcode(uint8_t op) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::kSchema:
    case Opcode::kChannel:
    case Opcode::kChunkIndex:
    case Opcode::kAttachmentIndex:
    case Opcode::kStatistics:
    case Opcode::kMetadataIndex:
    case Opcode::kSummaryOffset:
      return true;
    default:
      return op > 0x0F;  // unknown records may appear anywhere
  }
}

struct ChunkSeen {
  uint64_t offset = 0, length = 0;
  Chunk header;  // records span borrows from the file
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> messages;  // per channel
  std::map<uint16_t, uint64_t> index_offsets;  // MessageIndex records after the chunk
  uint64_t index_length = 0;
};

}  // namespace

std::vector<Problem> check_file(const std::string& path) {
  auto f = FileBytes::map(path);
  if (!f) return {Problem{0, f.status().message()}};
  return check_bytes((*f)->bytes(), (*f)->name());
}

std::vector<Problem> check_bytes(std::span<const uint8_t> b, const std::string& name) {
  std::vector<Problem> problems;
  const Location top{name, 0, -1};
  auto problem = [&](uint64_t at, const std::string& what) {
    problems.push_back(Problem{at, top.at(at) + ": " + what});
  };
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0) {
    problem(0, "not an MCAP file (no MCAP magic)");
    return problems;
  }
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<ChunkSeen> chunks;
  std::map<uint64_t, size_t> chunk_at;                               // offset -> chunks index
  std::map<uint64_t, std::pair<std::string, uint64_t>> attachments;  // offset -> name, length
  std::map<uint64_t, std::pair<std::string, uint64_t>> metadata;
  std::map<uint64_t, uint8_t> summary_records;  // offset -> opcode
  std::vector<std::pair<uint64_t, ChunkIndex>> chunk_indexes;
  std::vector<std::pair<uint64_t, AttachmentIndex>> attachment_indexes;
  std::vector<std::pair<uint64_t, MetadataIndex>> metadata_indexes;
  std::vector<std::pair<uint64_t, SummaryOffset>> summary_offsets;
  std::optional<std::pair<uint64_t, Statistics>> stats;
  Statistics counted;
  std::optional<uint64_t> data_end_at, first_summary_at, first_offset_at;
  std::optional<std::pair<uint64_t, Footer>> footer;
  ByteBuffer buf;
  int last_chunk = -1;  // the chunk MessageIndex records refer to

  auto define_schema = [&](const Schema& s, uint64_t at) {
    auto [it, inserted] = schemas.emplace(s.id, s);
    if (s.id == 0) problem(at, "schema with reserved id 0");
    if (!inserted && !(it->second == s)) {
      problem(at, "schema id " + std::to_string(s.id) + " redefined with different content");
    }
    // A schema or channel only in the summary is one no message used (@mcap/core writes the
    // ones registered without messages so): the data section needs them only before messages.
    if (inserted) ++counted.schema_count;
  };
  auto define_channel = [&](const Channel& c, uint64_t at) {
    if (c.schema_id != 0 && !schemas.count(c.schema_id)) {
      problem(at, "channel " + std::to_string(c.id) + " (" + c.topic + ") names schema " +
                      std::to_string(c.schema_id) + " before it is defined");
    }
    auto [it, inserted] = channels.emplace(c.id, c);
    if (!inserted && !(it->second == c)) {
      problem(at, "channel id " + std::to_string(c.id) + " redefined with different content");
    }
    if (inserted) ++counted.channel_count;
  };
  auto count_message = [&](const Message& m, uint64_t at) {
    if (!channels.count(m.channel_id)) {
      problem(at, "message on channel " + std::to_string(m.channel_id) +
                      " before that channel is defined");
    }
    if (counted.message_count == 0 || m.log_time < counted.message_start_time) {
      counted.message_start_time = m.log_time;
    }
    if (counted.message_count == 0 || m.log_time > counted.message_end_time) {
      counted.message_end_time = m.log_time;
    }
    ++counted.message_count;
    ++counted.channel_message_counts[m.channel_id];
  };

  uint64_t pos = 8;
  bool first = true;
  while (true) {
    if (pos == b.size()) {
      problem(pos, "file ends without a footer (truncated or not closed)");
      break;
    }
    auto h = head_at(b, pos);
    if (!h) {
      uint64_t left = b.size() - pos;
      if (left < 9) {
        problem(pos, "record header needs 9 bytes, " + std::to_string(left) + " left (truncated)");
      } else {
        uint64_t len = 0;
        std::memcpy(&len, b.data() + pos + 1, 8);
        problem(pos, opcode_name(b[pos]) + " record length " + std::to_string(len) +
                         " exceeds the " + std::to_string(left - 9) + " bytes left");
      }
      break;
    }
    const auto body = b.subspan(pos + 9, h->len);
    auto v = detail::parse_record(h->opcode, body, top, pos + 9);
    if (!v) {
      problems.push_back(Problem{pos, v.status().message()});
      pos += 9 + h->len;
      continue;
    }
    const uint8_t op = h->opcode;
    if (first && op != static_cast<uint8_t>(Opcode::kHeader)) {
      problem(pos, "first record is " + opcode_name(op) + ", not Header");
    }
    if (!first && op == static_cast<uint8_t>(Opcode::kHeader)) problem(pos, "second Header");
    first = false;
    if (op != static_cast<uint8_t>(Opcode::kMessageIndex) &&
        op != static_cast<uint8_t>(Opcode::kChunk)) {
      last_chunk = -1;
    }
    if (data_end_at && op != static_cast<uint8_t>(Opcode::kFooter)) {
      if (!is_summary_opcode(op)) {
        problem(pos, opcode_name(op) + " record after DataEnd (only summary records belong there)");
      }
      if (!first_summary_at) first_summary_at = pos;
      summary_records[pos] = op;
      if (op == static_cast<uint8_t>(Opcode::kSummaryOffset) && !first_offset_at) {
        first_offset_at = pos;
      }
      if (op != static_cast<uint8_t>(Opcode::kSummaryOffset) && first_offset_at) {
        problem(pos, opcode_name(op) + " record inside the summary offset section");
      }
    }
    std::visit(
        [&](auto& r) {
          using T = std::decay_t<decltype(r)>;
          if constexpr (std::is_same_v<T, Schema>) {
            define_schema(r, pos);
          } else if constexpr (std::is_same_v<T, Channel>) {
            define_channel(r, pos);
          } else if constexpr (std::is_same_v<T, Message>) {
            count_message(r, pos);
          } else if constexpr (std::is_same_v<T, Chunk>) {
            ChunkSeen cs;
            cs.offset = pos;
            cs.length = 9 + h->len;
            cs.header = r;
            ++counted.chunk_count;
            Status st =
                detail::decompress(r.compression, r.records, r.uncompressed_size, &buf, top, pos);
            if (!st) {
              problems.push_back(Problem{pos, st.message()});
            } else {
              if (r.uncompressed_crc != 0) {
                uint32_t c = detail::crc32(buf);
                if (c != r.uncompressed_crc) {
                  problem(pos, "chunk CRC mismatch: record says " +
                                   std::to_string(r.uncompressed_crc) + ", data has " +
                                   std::to_string(c));
                }
              }
              const Location loc{name, 0, static_cast<int64_t>(pos)};
              size_t p = 0;
              uint64_t n = 0;
              while (p < buf.size()) {
                auto inner = detail::next_in_chunk(buf, &p, loc);
                if (!inner) {
                  problems.push_back(Problem{pos, inner.status().message()});
                  break;
                }
                if (auto* s = std::get_if<Schema>(&inner->value)) {
                  define_schema(*s, pos);
                } else if (auto* c = std::get_if<Channel>(&inner->value)) {
                  define_channel(*c, pos);
                } else if (auto* m = std::get_if<Message>(&inner->value)) {
                  count_message(*m, pos);
                  cs.messages[m->channel_id].emplace_back(m->log_time, inner->offset);
                  ++n;
                  if (m->log_time < r.message_start_time || m->log_time > r.message_end_time) {
                    problem(pos, "message at uncompressed byte " + std::to_string(inner->offset) +
                                     " has log_time " + std::to_string(m->log_time) +
                                     " outside the chunk's [" +
                                     std::to_string(r.message_start_time) + ", " +
                                     std::to_string(r.message_end_time) + "]");
                  }
                } else {
                  problem(pos, opcode_name(inner->opcode) + " record inside a chunk");
                }
              }
            }
            chunk_at[pos] = chunks.size();
            chunks.push_back(std::move(cs));
            last_chunk = static_cast<int>(chunks.size() - 1);
          } else if constexpr (std::is_same_v<T, MessageIndex>) {
            if (last_chunk < 0) {
              problem(pos, "message index not directly after a chunk");
              return;
            }
            ChunkSeen& cs = chunks[last_chunk];
            cs.index_offsets[r.channel_id] = pos;
            cs.index_length += 9 + h->len;
            auto it = cs.messages.find(r.channel_id);
            const auto empty = std::vector<std::pair<uint64_t, uint64_t>>{};
            const auto& have = it == cs.messages.end() ? empty : it->second;
            auto want = r.records;
            auto got = have;
            std::sort(want.begin(), want.end());
            std::sort(got.begin(), got.end());
            if (want != got) {
              problem(pos, "message index for channel " + std::to_string(r.channel_id) + " lists " +
                               std::to_string(r.records.size()) + " messages, the chunk at byte " +
                               std::to_string(cs.offset) + " holds " + std::to_string(have.size()) +
                               (want.size() == got.size() ? " at other offsets or times" : ""));
            }
          } else if constexpr (std::is_same_v<T, Attachment>) {
            ++counted.attachment_count;
            attachments[pos] = {r.name, 9 + h->len};
            if (r.crc != 0) {
              const size_t crc_at =
                  static_cast<size_t>(r.data.data() - body.data()) + r.data.size();
              uint32_t c = detail::crc32(body.subspan(0, crc_at));
              if (c != r.crc) {
                problem(pos, "attachment \"" + r.name + "\" CRC mismatch: record says " +
                                 std::to_string(r.crc) + ", data has " + std::to_string(c));
              }
            }
          } else if constexpr (std::is_same_v<T, Metadata>) {
            ++counted.metadata_count;
            metadata[pos] = {r.name, 9 + h->len};
          } else if constexpr (std::is_same_v<T, ChunkIndex>) {
            chunk_indexes.emplace_back(pos, r);
          } else if constexpr (std::is_same_v<T, AttachmentIndex>) {
            attachment_indexes.emplace_back(pos, r);
          } else if constexpr (std::is_same_v<T, MetadataIndex>) {
            metadata_indexes.emplace_back(pos, r);
          } else if constexpr (std::is_same_v<T, SummaryOffset>) {
            summary_offsets.emplace_back(pos, r);
          } else if constexpr (std::is_same_v<T, Statistics>) {
            if (stats) problem(pos, "second Statistics record");
            stats = {pos, r};
          } else if constexpr (std::is_same_v<T, DataEnd>) {
            if (data_end_at) problem(pos, "second DataEnd");
            data_end_at = pos;
            if (r.data_section_crc != 0) {
              uint32_t c = detail::crc32(b.subspan(0, pos));
              if (c != r.data_section_crc) {
                problem(pos, "data section CRC mismatch: DataEnd says " +
                                 std::to_string(r.data_section_crc) + ", data has " +
                                 std::to_string(c));
              }
            }
          } else if constexpr (std::is_same_v<T, Footer>) {
            footer = {pos, r};
          }
        },
        *v);
    pos += 9 + h->len;
    if (footer) {
      if (b.size() - pos != 8 || std::memcmp(b.data() + pos, kMagic, 8) != 0) {
        problem(pos, "footer is not followed by the closing magic and the end of the file");
      }
      break;
    }
  }

  if (footer) {
    const auto& [fat, f] = *footer;
    if (!data_end_at) problem(fat, "no DataEnd record before the summary and footer");
    const uint64_t want_summary = first_summary_at.value_or(0);
    if (f.summary_start != want_summary) {
      problem(fat, "footer summary_start " + std::to_string(f.summary_start) + " but the " +
                       (want_summary ? "summary starts at byte " + std::to_string(want_summary)
                                     : std::string("file has no summary")));
    }
    const uint64_t want_offsets = first_offset_at.value_or(0);
    if (f.summary_offset_start != want_offsets) {
      problem(fat, "footer summary_offset_start " + std::to_string(f.summary_offset_start) +
                       " but the summary offsets start at byte " + std::to_string(want_offsets));
    }
    if (f.summary_crc != 0) {
      const uint64_t from = f.summary_start != 0 ? f.summary_start : fat;
      if (from <= fat) {
        uint32_t c = detail::crc32(b.subspan(from, fat + 1 + 8 + 16 - from));
        if (c != f.summary_crc) {
          problem(fat, "summary CRC mismatch: footer says " + std::to_string(f.summary_crc) +
                           ", summary has " + std::to_string(c));
        }
      }
    }
  }

  // Indexes against what they point at.
  std::set<uint64_t> indexed_chunks;
  for (const auto& entry : chunk_indexes) {
    const uint64_t at = entry.first;
    const ChunkIndex& ci = entry.second;
    auto it = chunk_at.find(ci.chunk_start_offset);
    if (it == chunk_at.end()) {
      problem(at, "chunk index points at byte " + std::to_string(ci.chunk_start_offset) +
                      ", where no chunk starts");
      continue;
    }
    indexed_chunks.insert(ci.chunk_start_offset);
    const ChunkSeen& cs = chunks[it->second];
    const Chunk& ch = cs.header;
    auto mismatch = [&](const char* field, uint64_t index_says, uint64_t chunk_has) {
      if (index_says != chunk_has) {
        problem(at, std::string("chunk index for the chunk at byte ") + std::to_string(cs.offset) +
                        ": " + field + " " + std::to_string(index_says) + " but the chunk has " +
                        std::to_string(chunk_has));
      }
    };
    mismatch("chunk_length", ci.chunk_length, cs.length);
    mismatch("message_start_time", ci.message_start_time, ch.message_start_time);
    mismatch("message_end_time", ci.message_end_time, ch.message_end_time);
    mismatch("compressed_size", ci.compressed_size, ch.records.size());
    mismatch("uncompressed_size", ci.uncompressed_size, ch.uncompressed_size);
    mismatch("message_index_length", ci.message_index_length, cs.index_length);
    if (ci.compression != ch.compression) {
      problem(at, "chunk index for the chunk at byte " + std::to_string(cs.offset) +
                      ": compression \"" + ci.compression + "\" but the chunk has \"" +
                      ch.compression + "\"");
    }
    std::map<uint16_t, uint64_t> offs(ci.message_index_offsets.begin(),
                                      ci.message_index_offsets.end());
    if (offs != cs.index_offsets) {
      problem(at, "chunk index for the chunk at byte " + std::to_string(cs.offset) +
                      ": message_index_offsets do not match the message indexes after the chunk");
    }
  }
  if (!chunk_indexes.empty()) {
    for (const auto& cs : chunks) {
      if (!indexed_chunks.count(cs.offset)) problem(cs.offset, "chunk has no chunk index");
    }
  }
  for (const auto& [at, ai] : attachment_indexes) {
    auto it = attachments.find(ai.offset);
    if (it == attachments.end() || it->second.first != ai.name || it->second.second != ai.length) {
      problem(at, "attachment index \"" + ai.name + "\" does not match an attachment at byte " +
                      std::to_string(ai.offset));
    }
  }
  for (const auto& [at, mi] : metadata_indexes) {
    auto it = metadata.find(mi.offset);
    if (it == metadata.end() || it->second.first != mi.name || it->second.second != mi.length) {
      problem(at, "metadata index \"" + mi.name + "\" does not match a metadata record at byte " +
                      std::to_string(mi.offset));
    }
  }
  for (const auto& [at, so] : summary_offsets) {
    uint64_t p = so.group_start, end = so.group_start + so.group_length;
    bool ok = so.group_length > 0 && end >= p;
    while (ok && p < end) {
      auto it = summary_records.find(p);
      if (it == summary_records.end() || it->second != so.group_opcode) {
        ok = false;
        break;
      }
      auto hh = head_at(b, p);
      p += 9 + (hh ? hh->len : 0);
    }
    if (!ok || p != end) {
      problem(at, "summary offset for " + opcode_name(so.group_opcode) + " group at byte " +
                      std::to_string(so.group_start) + "+" + std::to_string(so.group_length) +
                      " does not cover exactly such records");
    }
  }
  if (stats) {
    const uint64_t at = stats->first;
    const Statistics& s = stats->second;
    auto mismatch = [&](const char* field, uint64_t says, uint64_t has) {
      if (says != has) {
        problem(at, std::string("statistics ") + field + " " + std::to_string(says) +
                        " but the file has " + std::to_string(has));
      }
    };
    mismatch("message_count", s.message_count, counted.message_count);
    mismatch("schema_count", s.schema_count, counted.schema_count);
    mismatch("channel_count", s.channel_count, counted.channel_count);
    mismatch("attachment_count", s.attachment_count, counted.attachment_count);
    mismatch("metadata_count", s.metadata_count, counted.metadata_count);
    mismatch("chunk_count", s.chunk_count, counted.chunk_count);
    if (counted.message_count > 0) {
      mismatch("message_start_time", s.message_start_time, counted.message_start_time);
      mismatch("message_end_time", s.message_end_time, counted.message_end_time);
    }
    if (!s.channel_message_counts.empty() &&
        s.channel_message_counts != counted.channel_message_counts) {
      problem(at, "statistics channel_message_counts do not match the messages per channel");
    }
  }
  std::stable_sort(problems.begin(), problems.end(),
                   [](const Problem& a, const Problem& b) { return a.offset < b.offset; });
  return problems;
}

// ---- recovery ----

namespace {

struct Recovery {
  std::span<const uint8_t> b;
  std::string name;
  Writer* w = nullptr;
  RecoveryReport rep;
  ByteBuffer buf;
  uint64_t chunk_bytes_kept = 0, chunk_messages_kept = 0;
  std::set<uint16_t> bad_channels;
  std::set<uint16_t> schemas;                // defined in the output
  std::map<uint16_t, Channel> out_channels;  // by output id
  std::map<uint16_t, uint16_t> remap;        // input channel id -> output id
  bool keep_unverified = false;

  Location top() const { return Location{name, 0, -1}; }
  void note(uint64_t at, const std::string& what) {
    rep.notes.push_back(top().at(at) + ": " + what);
  }

  Status add_schema(const Schema& s, uint64_t at) {
    if (s.id == 0) return {};
    Status st = w->add_schema(s);
    if (!st && st.code() == ErrorCode::kInvalidArgument) {
      note(at, "schema " + std::to_string(s.id) + " redefined differently; first kept");
      return {};
    }
    if (st) schemas.insert(s.id);
    return st;
  }
  // Input channel ids map to output ones: an id the input redefines (another topic, encoding
  // or schema) gets a fresh output id from there on, so the messages after the redefinition
  // keep their own channel instead of being filed under the first definition. A channel naming
  // a schema the file never defines is kept without a schema, with its messages.
  Status add_channel(const Channel& c, uint64_t at) {
    Channel cc = c;
    if (cc.schema_id != 0 && !schemas.count(cc.schema_id)) {
      note(at, "channel " + std::to_string(c.id) + " (" + c.topic + ") names undefined schema " +
                   std::to_string(c.schema_id) + "; kept without a schema");
      cc.schema_id = 0;
    }
    auto same_as = [&](uint16_t out_id) {
      Channel probe = cc;
      probe.id = out_id;
      return out_channels.at(out_id) == probe;
    };
    if (auto cur = remap.find(c.id); cur != remap.end() && same_as(cur->second)) return {};
    uint16_t id = c.id;
    if (out_channels.count(id)) {
      std::optional<uint16_t> fresh;
      for (const auto& [out_id, ch] : out_channels) {
        if (same_as(out_id)) fresh = out_id;  // redefined back to an earlier definition
      }
      for (uint32_t k = 0xFFFF + 1; !fresh && k-- > 0;) {  // from the top: clear of real ids
        if (!out_channels.count(uint16_t(k))) fresh = uint16_t(k);
      }
      if (!fresh) {
        note(at, "channel " + std::to_string(c.id) + " (" + c.topic + "): no channel id left");
        remap.erase(c.id);
        return {};
      }
      if (remap.count(c.id)) {
        note(at, "channel " + std::to_string(c.id) + " redefined (" +
                     out_channels.at(remap.at(c.id)).topic + " -> " + c.topic +
                     "); its later messages are kept as channel " + std::to_string(*fresh));
      }
      id = *fresh;
      if (out_channels.count(id)) {
        remap[c.id] = id;
        return {};
      }
    }
    cc.id = id;
    if (Status st = w->add_channel(cc); !st) return st;
    out_channels.emplace(id, cc);
    remap[c.id] = id;
    return {};
  }
  Status add_message(const Message& m, uint64_t at) {
    const auto mapped = remap.find(m.channel_id);
    const uint16_t channel = mapped != remap.end() ? mapped->second : uint16_t(0xFFFF);
    Status st = mapped != remap.end()
                    ? w->write_message(channel, m.sequence, m.log_time, m.publish_time, m.data)
                    : error(ErrorCode::kInvalidArgument, "undefined channel");
    if (!st && st.code() == ErrorCode::kInvalidArgument) {
      if (bad_channels.insert(m.channel_id).second) {
        note(at, "messages on undefined channel " + std::to_string(m.channel_id) + " dropped");
      }
      ++rep.messages_lost_estimate;
      return {};
    }
    if (st) ++rep.messages_kept;
    return st;
  }

  // Parses and keeps a chunk's records; returns false when the chunk is unusable.
  Result<bool> take_chunk(const Chunk& ch, uint64_t at) {
    Status st =
        detail::decompress(ch.compression, ch.records, ch.uncompressed_size, &buf, top(), at);
    bool crc_ok =
        st.is_ok() && (ch.uncompressed_crc == 0 || detail::crc32(buf) == ch.uncompressed_crc);
    if (!st) {
      note(at, st.message() + "; chunk dropped");
      return false;
    }
    // Parse everything first, so a chunk whose records break off is judged before writing.
    const Location loc{name, 0, static_cast<int64_t>(at)};
    std::vector<Record> recs;
    size_t p = 0;
    bool whole = true;
    while (p < buf.size()) {
      auto r = detail::next_in_chunk(buf, &p, loc);
      if (!r) {
        whole = false;
        note(at, r.status().message() + "; records after it dropped");
        break;
      }
      recs.push_back(std::move(*r));
    }
    if (!crc_ok && !keep_unverified) {
      uint64_t n = 0;
      for (const auto& r : recs) n += std::holds_alternative<Message>(r.value);
      if (n == 0) n = estimate_messages(ch.records.size());
      ++rep.chunks_damaged;
      rep.messages_lost_estimate += n;
      rep.bytes_discarded += ch.records.size();
      note(at, "chunk CRC mismatch: its bytes are not what was written; its " + std::to_string(n) +
                   " messages dropped (--keep-unverified keeps them)");
      return true;
    }
    uint64_t n = 0;
    for (const auto& r : recs) {
      if (auto* s = std::get_if<Schema>(&r.value)) {
        if (Status e = add_schema(*s, at); !e) return e;
      } else if (auto* c = std::get_if<Channel>(&r.value)) {
        if (Status e = add_channel(*c, at); !e) return e;
      } else if (auto* m = std::get_if<Message>(&r.value)) {
        if (Status e = add_message(*m, at); !e) return e;
        ++n;
      }
    }
    if (!crc_ok || !whole) {
      ++rep.chunks_damaged;
      if (!crc_ok) {
        note(at, "chunk CRC mismatch; " + std::to_string(n) +
                     " messages kept that could not be verified (they may be altered)");
      }
    } else {
      ++rep.chunks_kept;
      chunk_bytes_kept += ch.records.size();
      chunk_messages_kept += n;
    }
    return true;
  }

  // After damage at `from`: the next offset where an intact, CRC-verified chunk starts.
  std::optional<uint64_t> resync(uint64_t from) {
    for (uint64_t p = from; p + 9 <= b.size(); ++p) {
      if (b[p] != static_cast<uint8_t>(Opcode::kChunk)) continue;
      auto h = head_at(b, p);
      if (!h || h->len < 8 + 8 + 8 + 4 + 4 + 8) continue;
      auto v = detail::parse_record(h->opcode, b.subspan(p + 9, h->len), top(), p + 9);
      if (!v) continue;
      const auto& ch = std::get<Chunk>(*v);
      if (ch.uncompressed_crc == 0 || ch.uncompressed_size > detail::kMaxChunkUncompressed)
        continue;
      if (9 + 8 + 8 + 8 + 4 + 4 + ch.compression.size() + 8 + ch.records.size() != 9 + h->len) {
        continue;
      }
      Status st =
          detail::decompress(ch.compression, ch.records, ch.uncompressed_size, &buf, top(), p);
      if (st && detail::crc32(buf) == ch.uncompressed_crc) return p;
    }
    return std::nullopt;
  }

  uint64_t estimate_messages(uint64_t compressed_bytes) const {
    if (chunk_messages_kept == 0 || chunk_bytes_kept == 0) return 1;
    double per = static_cast<double>(chunk_bytes_kept) / static_cast<double>(chunk_messages_kept);
    return std::max<uint64_t>(
        1, static_cast<uint64_t>(static_cast<double>(compressed_bytes) / per + 0.5));
  }
};

}  // namespace

namespace {

// `make_writer` opens the output once the input's header (profile) is known.
Result<RecoveryReport> recover_impl(
    std::shared_ptr<const FileBytes> file, RecoverOptions ro,
    const std::function<Result<std::unique_ptr<Writer>>(const WriterOptions&)>& make_writer) {
  WriterOptions& options = ro.writer;
  Recovery r;
  r.keep_unverified = ro.keep_unverified;
  r.b = file->bytes();
  r.name = file->name();
  const auto& b = r.b;
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0) {
    return detail::bad(r.top(), 0, "not an MCAP file (no MCAP magic)");
  }
  uint64_t pos = 8;
  Header header;
  if (auto h = head_at(b, 8); h && h->opcode == static_cast<uint8_t>(Opcode::kHeader)) {
    auto v = detail::parse_record(1, b.subspan(17, h->len), r.top(), 17);
    if (v) header = std::get<Header>(*v);
    pos = 17 + h->len;
  } else {
    r.note(8, "no readable header");
  }
  if (options.profile.empty()) options.profile = header.profile;
  auto w = make_writer(options);
  if (!w) return w.status();
  r.w = w->get();

  // The damaged file's own statistics, when its summary survived.
  std::optional<uint64_t> declared_messages;
  auto rd = Reader::open_bytes(file);
  if (rd && rd->statistics() && rd->has_summary()) {
    // A summary without a CRC may itself be damaged: its count is used only when it agrees
    // with the per-channel counts and with what the file could hold (a message record is at
    // least 31 bytes, in the file or in a chunk's uncompressed records).
    const Statistics stats = *rd->statistics();
    uint64_t per_channel = 0, room = b.size();
    for (const auto& [id, n] : stats.channel_message_counts) per_channel += n;
    for (const auto& ci : rd->chunk_indexes()) room += ci.uncompressed_size;
    const bool consistent =
        (stats.channel_message_counts.empty() || per_channel == stats.message_count) &&
        stats.message_count <= room / 31;
    if (consistent) {
      declared_messages = stats.message_count;
    } else {
      r.note(rd->footer() ? rd->footer()->summary_start : 0,
             "the summary's Statistics record is inconsistent (it claims " +
                 std::to_string(stats.message_count) +
                 " messages); not used to count what was lost");
    }
  }

  bool ended = false;
  while (pos < b.size() && !ended) {
    auto h = head_at(b, pos);
    std::optional<RecordValue> value;
    if (h) {
      auto v = detail::parse_record(h->opcode, b.subspan(pos + 9, h->len), r.top(), pos + 9);
      if (v) value = std::move(*v);
    }
    if (!value) {
      // Damage: a partial record at the end, or garbage in the middle.
      uint64_t left = b.size() - pos;
      bool partial_chunk = left >= 1 && b[pos] == static_cast<uint8_t>(Opcode::kChunk);
      auto next = r.resync(pos + 1);
      uint64_t until = next.value_or(b.size());
      r.rep.bytes_discarded += until - pos;
      if (partial_chunk) {
        uint64_t declared = 0;
        if (left >= 9) std::memcpy(&declared, b.data() + pos + 1, 8);
        uint64_t present = std::min<uint64_t>(declared, until - pos);
        ++r.rep.chunks_damaged;
        r.rep.messages_lost_estimate += r.estimate_messages(present);
      }
      r.note(pos,
             std::string(next ? "damaged bytes skipped" : "damaged or truncated tail dropped") +
                 " (" + std::to_string(until - pos) + " bytes" +
                 (partial_chunk ? ", a partial chunk" : "") + ")");
      pos = until;
      continue;
    }
    const uint64_t at = pos;
    pos += 9 + h->len;
    Status st;
    std::visit(
        [&](auto& rec) {
          using T = std::decay_t<decltype(rec)>;
          if constexpr (std::is_same_v<T, Schema>) {
            st = r.add_schema(rec, at);
          } else if constexpr (std::is_same_v<T, Channel>) {
            st = r.add_channel(rec, at);
          } else if constexpr (std::is_same_v<T, Message>) {
            st = r.add_message(rec, at);
          } else if constexpr (std::is_same_v<T, Chunk>) {
            auto ok = r.take_chunk(rec, at);
            if (!ok) {
              st = ok.status();
            } else if (!*ok) {
              ++r.rep.chunks_damaged;
              // Count the messages its message indexes list, if they follow.
              uint64_t lost = 0;
              bool found = false;
              uint64_t p = pos;
              while (auto hh = head_at(b, p)) {
                if (hh->opcode != static_cast<uint8_t>(Opcode::kMessageIndex)) break;
                auto mi =
                    detail::parse_record(hh->opcode, b.subspan(p + 9, hh->len), r.top(), p + 9);
                if (!mi) break;
                lost += std::get<MessageIndex>(*mi).records.size();
                found = true;
                p += 9 + hh->len;
              }
              r.rep.messages_lost_estimate +=
                  found ? lost : r.estimate_messages(rec.records.size());
              r.rep.bytes_discarded += 9 + h->len;
            }
          } else if constexpr (std::is_same_v<T, Attachment>) {
            const auto body = b.subspan(at + 9, h->len);
            const size_t crc_at =
                static_cast<size_t>(rec.data.data() - body.data()) + rec.data.size();
            if (rec.crc != 0 && detail::crc32(body.subspan(0, crc_at)) != rec.crc) {
              r.note(at, "attachment \"" + rec.name + "\" CRC mismatch; dropped");
              r.rep.bytes_discarded += 9 + h->len;
            } else {
              st = r.w->write_attachment(rec.log_time, rec.create_time, rec.name, rec.media_type,
                                         rec.data);
            }
          } else if constexpr (std::is_same_v<T, Metadata>) {
            st = r.w->write_metadata(rec.name, rec.metadata);
          } else if constexpr (std::is_same_v<T, DataEnd> || std::is_same_v<T, Footer>) {
            ended = true;  // the summary is rebuilt by the writer
          }
        },
        *value);
    if (!st) return st;
  }
  // A channel without messages (and a schema no channel with messages uses) may be only in
  // the summary: it was dropped while recover said nothing was lost.
  if (rd && rd->has_summary()) {
    const uint64_t at = rd->footer() ? rd->footer()->summary_start : 0;
    for (const auto& [id, s] : rd->schemas()) {
      if (r.schemas.count(id)) continue;
      if (Status st = r.add_schema(s, at); !st) return st;
    }
    for (const auto& [id, c] : rd->channels()) {
      if (r.remap.count(id)) continue;
      if (Status st = r.add_channel(c, at); !st) return st;
    }
  }
  if (!ended) {
    r.rep.unfinished = true;
    r.note(pos,
           "the file ends here without a DataEnd or footer: its writer did not finish, and "
           "whatever it wrote after this byte is not in the file; summary rebuilt");
  }
  if (declared_messages && *declared_messages > r.rep.messages_kept) {
    r.rep.messages_lost_estimate =
        std::max(r.rep.messages_lost_estimate, *declared_messages - r.rep.messages_kept);
  }
  if (Status st = r.w->close(); !st) return st;
  return r.rep;
}

}  // namespace

Result<RecoveryReport> recover(const std::string& in_path, const std::string& out_path,
                               RecoverOptions options) {
  auto f = FileBytes::map(in_path);
  if (!f) return f.status();
  return recover_impl(std::move(*f), std::move(options),
                      [&](const WriterOptions& o) { return Writer::open(out_path, o); });
}

Result<RecoveryReport> recover_buffer(std::span<const uint8_t> in, const std::string& name,
                                      std::vector<uint8_t>* out, RecoverOptions options) {
  auto f = FileBytes::own(std::vector<uint8_t>(in.begin(), in.end()), name);
  return recover_impl(std::move(f), std::move(options),
                      [&](const WriterOptions& o) -> Result<std::unique_ptr<Writer>> {
                        return Writer::to_buffer(out, o);
                      });
}

}  // namespace semexp::mcap
