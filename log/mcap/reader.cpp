#include "log/mcap/reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <queue>
#include <set>

#include "log/mcap/codec.hpp"

namespace semexp::mcap {

using detail::bad;
using detail::Location;

// ---- FileBytes ----

Result<std::shared_ptr<const FileBytes>> FileBytes::map(const std::string& path) {
  std::string name = path;
  // O_NONBLOCK: opening a FIFO without a writer returns at once (and is refused below as not a
  // regular file) instead of blocking for ever.
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return error(ErrorCode::kNotFound, path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return error(ErrorCode::kIo, path + ": not a regular file");
  }
  std::shared_ptr<FileBytes> f(new FileBytes());
  f->name_ = name;
  f->size_ = static_cast<size_t>(st.st_size);
  if (f->size_ > 0) {
    void* m = ::mmap(nullptr, f->size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) {
      ::close(fd);
      return error(ErrorCode::kIo, path + ": mmap failed: " + std::strerror(errno));
    }
    ::madvise(m, f->size_, MADV_SEQUENTIAL);
    f->map_ = m;
    f->data_ = static_cast<const uint8_t*>(m);
    f->fd_ = fd;
  } else {
    ::close(fd);
  }
  return std::shared_ptr<const FileBytes>(std::move(f));
}

std::shared_ptr<const FileBytes> FileBytes::own(std::vector<uint8_t> bytes, std::string name) {
  std::shared_ptr<FileBytes> f(new FileBytes());
  f->name_ = std::move(name);
  f->owned_ = std::move(bytes);
  f->data_ = f->owned_.data();
  f->size_ = f->owned_.size();
  return f;
}

FileBytes::~FileBytes() {
  if (map_) ::munmap(map_, size_);
  if (fd_ >= 0) ::close(fd_);
}

std::span<const uint8_t> FileBytes::read(uint64_t offset, uint64_t length,
                                         ByteBuffer* scratch) const {
  const std::span<const uint8_t> mapped = bytes().subspan(offset, length);
  if (fd_ < 0) return mapped;
  scratch->resize(mapped.size());
  size_t done = 0;
  while (done < mapped.size()) {
    const ssize_t r = ::pread(fd_, scratch->data() + done, mapped.size() - done,
                              static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return mapped;
    done += static_cast<size_t>(r);
  }
  return {scratch->data(), mapped.size()};
}

// ---- RecordReader ----

RecordReader::RecordReader(std::span<const uint8_t> file, std::string name, Options options)
    : file_(file), name_(std::move(name)), opt_(options) {}

Result<bool> RecordReader::next(Record* out) {
  // A loop, not recursion, past chunks whose records are not reported one by one: a file of
  // many empty chunks must not exhaust the stack.
  for (;;) {
    bool again = false;
    auto r = step(out, &again);
    if (!r || !again) return r;
  }
}

Result<bool> RecordReader::step(Record* out, bool* again) {
  if (!failed_.is_ok()) return failed_;
  if (done_) return false;
  const Location top{name_, 0, -1};
  if (!started_) {
    started_ = true;
    if (file_.size() < 8 || std::memcmp(file_.data(), kMagic, 8) != 0) {
      return fail(bad(top, 0, "not an MCAP file (no MCAP magic)"));
    }
    pos_ = 8;
  }
  if (in_chunk_) {
    if (chunk_pos_ < chunk_.size()) {
      const Location loc{name_, 0, static_cast<int64_t>(chunk_offset_)};
      auto rec = detail::next_in_chunk(chunk_, &chunk_pos_, loc);
      if (!rec) return fail(rec.status());
      *out = std::move(*rec);
      out->chunk_offset = chunk_offset_;
      return true;
    }
    in_chunk_ = false;
  }
  const uint64_t left = file_.size() - pos_;
  if (left == 0) {
    return fail(bad(top, pos_, "file ends without a footer (truncated or not closed)"));
  }
  if (left < 9) {
    return fail(
        bad(top, pos_,
            "record header needs 9 bytes, " + std::to_string(left) + " left (truncated file)"));
  }
  const uint8_t opcode = file_[pos_];
  uint64_t len = 0;
  std::memcpy(&len, file_.data() + pos_ + 1, 8);
  if (len > left - 9) {
    std::string what = opcode_name(opcode);
    what[0] = static_cast<char>(std::tolower(what[0]));
    return fail(bad(top, pos_,
                    what + " record length " + std::to_string(len) + " exceeds the " +
                        std::to_string(left - 9) + " bytes left"));
  }
  const auto body = file_.subspan(pos_ + 9, static_cast<size_t>(len));
  auto value = detail::parse_record(opcode, body, top, pos_ + 9);
  if (!value) return fail(value.status());
  const uint64_t rec_pos = pos_;
  const uint64_t rec_end = pos_ + 9 + len;

  if (opt_.check_crcs && !seen_data_end_) {
    if (opcode == static_cast<uint8_t>(Opcode::kDataEnd)) {
      data_crc_ =
          detail::crc32_update(data_crc_, file_.subspan(data_crc_upto_, rec_pos - data_crc_upto_));
      data_crc_upto_ = rec_pos;
      const uint32_t want = std::get<DataEnd>(*value).data_section_crc;
      if (want != 0 && want != data_crc_) {
        return fail(bad(top, rec_pos,
                        "data section CRC mismatch: DataEnd says " + std::to_string(want) +
                            ", the data section has " + std::to_string(data_crc_),
                        ErrorCode::kCorrupt));
      }
    }
  }
  if (opcode == static_cast<uint8_t>(Opcode::kDataEnd)) seen_data_end_ = true;

  if (opcode == static_cast<uint8_t>(Opcode::kFooter)) {
    const uint64_t after = file_.size() - rec_end;
    if (after != 8 || std::memcmp(file_.data() + rec_end, kMagic, 8) != 0) {
      return fail(bad(top, rec_end,
                      after < 8
                          ? "footer is not followed by the closing magic (truncated file)"
                          : "footer is not followed by the closing magic and the file's end"));
    }
    done_ = true;
  }
  if (opcode == static_cast<uint8_t>(Opcode::kAttachment) && opt_.check_crcs) {
    const auto& a = std::get<Attachment>(*value);
    if (a.crc != 0) {
      const size_t crc_at = static_cast<size_t>(a.data.data() - body.data()) + a.data.size();
      uint32_t c = detail::crc32(body.subspan(0, crc_at));
      if (c != a.crc) {
        return fail(bad(top, rec_pos,
                        "attachment \"" + a.name + "\" CRC mismatch: record says " +
                            std::to_string(a.crc) + ", data has " + std::to_string(c),
                        ErrorCode::kCorrupt));
      }
    }
  }
  pos_ = rec_end;
  out->opcode = opcode;
  out->offset = rec_pos;
  out->length = len;
  out->in_chunk = false;
  out->chunk_offset = 0;
  if (opcode == static_cast<uint8_t>(Opcode::kChunk) && opt_.expand_chunks) {
    const auto& ch = std::get<Chunk>(*value);
    const Location loc{name_, 0, -1};
    if (Status st = detail::decompress(ch.compression, ch.records, ch.uncompressed_size, &chunk_,
                                       loc, rec_pos);
        !st) {
      return fail(st);
    }
    if (opt_.check_crcs && ch.uncompressed_crc != 0) {
      uint32_t c = detail::crc32(chunk_);
      if (c != ch.uncompressed_crc) {
        return fail(bad(top, rec_pos,
                        "chunk CRC mismatch: record says " + std::to_string(ch.uncompressed_crc) +
                            ", uncompressed data has " + std::to_string(c),
                        ErrorCode::kCorrupt));
      }
    }
    in_chunk_ = true;
    chunk_pos_ = 0;
    chunk_offset_ = rec_pos;
    if (opt_.report_chunks) {
      out->value = std::move(*value);
      return true;
    }
    *again = true;
    return true;
  }
  out->value = std::move(*value);
  return true;
}

// ---- Reader ----

Result<Reader> Reader::open(const std::string& path) {
  auto f = FileBytes::map(path);
  if (!f) return f.status();
  return open_bytes(std::move(*f));
}

Result<Reader> Reader::open_buffer(std::vector<uint8_t> bytes, std::string name) {
  return open_bytes(FileBytes::own(std::move(bytes), std::move(name)));
}

Result<Reader> Reader::open_bytes(std::shared_ptr<const FileBytes> bytes) {
  Reader r;
  r.file_ = std::move(bytes);
  if (Status st = r.load(); !st) return st;
  return r;
}

Status Reader::load() {
  const auto b = bytes();
  const Location top{name(), 0, -1};
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0) {
    return bad(top, 0, "not an MCAP file (no MCAP magic)");
  }
  if (b.size() < 17) return bad(top, 8, "file ends before the header record (truncated)");
  if (b[8] != static_cast<uint8_t>(Opcode::kHeader)) {
    return bad(top, 8, "first record is " + opcode_name(b[8]) + ", not Header");
  }
  uint64_t hlen = 0;
  std::memcpy(&hlen, b.data() + 9, 8);
  if (hlen > b.size() - 17) {
    return bad(top, 8,
               "header record length " + std::to_string(hlen) + " exceeds the " +
                   std::to_string(b.size() - 17) + " bytes left");
  }
  auto h = detail::parse_record(1, b.subspan(17, static_cast<size_t>(hlen)), top, 17);
  if (!h) return h.status();
  header_ = std::get<Header>(*h);
  const uint64_t data_start = 17 + hlen;

  // Footer: the last 8 + 29 bytes.
  constexpr uint64_t kFooterRecord = 1 + 8 + 20;
  if (b.size() >= data_start + kFooterRecord + 8 &&
      std::memcmp(b.data() + b.size() - 8, kMagic, 8) == 0 &&
      b[b.size() - 8 - kFooterRecord] == static_cast<uint8_t>(Opcode::kFooter)) {
    footer_offset_ = b.size() - 8 - kFooterRecord;
    uint64_t flen = 0;
    std::memcpy(&flen, b.data() + footer_offset_ + 1, 8);
    if (flen == 20) {
      auto f = detail::parse_record(2, b.subspan(footer_offset_ + 9, 20), top, footer_offset_ + 9);
      if (f) footer_ = std::get<Footer>(*f);
    }
  }
  if (!footer_) {
    warnings_.push_back(name() +
                        ": no footer at the end of the file (truncated or not closed); "
                        "reading by linear scan");
  } else if (Status st = read_summary(); !st) {
    warnings_.push_back(st.message() + "; reading by linear scan");
    summary_ok_ = false;
    schemas_.clear();
    channels_.clear();
    statistics_.reset();
    chunks_.clear();
    attachment_indexes_.clear();
    metadata_indexes_.clear();
  }
  bool channels_complete = !channels_.empty() || (statistics_ && statistics_->channel_count == 0);
  for (const auto& [id, c] : channels_) {
    if (c.schema_id != 0 && !schemas_.count(c.schema_id)) channels_complete = false;
  }
  indexed_ = summary_ok_ && !chunks_.empty() && channels_complete;
  if (!indexed_) return scan();
  find_loose_messages(data_start);
  return {};
}

// A file with chunks may also hold messages outside them, which no index lists. The data
// section's records are walked by their headers (a chunk is stepped over whole, unread) and each
// message record found is kept; a record that runs past the summary ends the walk, with a
// warning.
void Reader::find_loose_messages(uint64_t data_start) {
  const auto b = bytes();
  const Location top{name(), 0, -1};
  const uint64_t end = footer_->summary_start;
  uint64_t pos = data_start;
  while (pos < end) {
    if (end - pos < 9) {
      warnings_.push_back(top.at(pos) + ": data section record header needs 9 bytes");
      break;
    }
    const uint8_t op = b[pos];
    uint64_t len = 0;
    std::memcpy(&len, b.data() + pos + 1, 8);
    if (len > end - pos - 9) {
      warnings_.push_back(top.at(pos) + ": " + opcode_name(op) + " record length " +
                          std::to_string(len) + " runs past the summary at byte " +
                          std::to_string(end));
      break;
    }
    if (op == static_cast<uint8_t>(Opcode::kDataEnd)) break;
    if (op == static_cast<uint8_t>(Opcode::kMessage)) {
      auto v = detail::parse_record(op, b.subspan(pos + 9, static_cast<size_t>(len)), top, pos + 9);
      if (!v) {
        warnings_.push_back(v.status().message() + "; message skipped");
      } else {
        loose_.push_back({std::get<Message>(*v).log_time, pos});
      }
    }
    pos += 9 + len;
  }
  std::stable_sort(loose_.begin(), loose_.end(),
                   [](const Loose& a, const Loose& b) { return a.log_time < b.log_time; });
}

Status Reader::read_summary() {
  const auto b = bytes();
  const Location top{name(), 0, -1};
  const Footer& f = *footer_;
  if (f.summary_start == 0) return {};  // a footer without summary
  if (f.summary_start < 8 || f.summary_start > footer_offset_) {
    return bad(top, footer_offset_,
               "footer summary_start " + std::to_string(f.summary_start) +
                   " is outside the file's data (footer at byte " + std::to_string(footer_offset_) +
                   ")",
               ErrorCode::kCorrupt);
  }
  if (f.summary_crc != 0) {
    uint32_t c =
        detail::crc32(b.subspan(f.summary_start, footer_offset_ + 1 + 8 + 16 - f.summary_start));
    if (c != f.summary_crc) {
      return bad(top, footer_offset_,
                 "summary CRC mismatch: footer says " + std::to_string(f.summary_crc) +
                     ", summary has " + std::to_string(c),
                 ErrorCode::kCorrupt);
    }
  }
  uint64_t pos = f.summary_start;
  while (pos < footer_offset_) {
    const uint64_t left = footer_offset_ - pos;
    if (left < 9) return bad(top, pos, "summary record header needs 9 bytes", ErrorCode::kCorrupt);
    const uint8_t op = b[pos];
    uint64_t len = 0;
    std::memcpy(&len, b.data() + pos + 1, 8);
    if (len > left - 9) {
      return bad(top, pos,
                 "summary " + opcode_name(op) + " record length " + std::to_string(len) +
                     " exceeds the " + std::to_string(left - 9) + " bytes before the footer",
                 ErrorCode::kCorrupt);
    }
    auto v = detail::parse_record(op, b.subspan(pos + 9, static_cast<size_t>(len)), top, pos + 9);
    if (!v) return v.status();
    if (auto* s = std::get_if<Schema>(&*v)) {
      schemas_.emplace(s->id, std::move(*s));
    } else if (auto* c = std::get_if<Channel>(&*v)) {
      channels_.emplace(c->id, std::move(*c));
    } else if (auto* st = std::get_if<Statistics>(&*v)) {
      statistics_ = std::move(*st);
    } else if (auto* ci = std::get_if<ChunkIndex>(&*v)) {
      if (ci->chunk_start_offset < 8 || ci->chunk_length > f.summary_start ||
          ci->chunk_start_offset > f.summary_start - ci->chunk_length) {
        return bad(top, pos,
                   "chunk index points at bytes " + std::to_string(ci->chunk_start_offset) + "+" +
                       std::to_string(ci->chunk_length) + " outside the data section",
                   ErrorCode::kCorrupt);
      }
      chunks_.push_back(std::move(*ci));
    } else if (auto* ai = std::get_if<AttachmentIndex>(&*v)) {
      attachment_indexes_.push_back(std::move(*ai));
    } else if (auto* mi = std::get_if<MetadataIndex>(&*v)) {
      metadata_indexes_.push_back(std::move(*mi));
    }
    pos += 9 + len;
  }
  summary_ok_ = true;
  return {};
}

Status Reader::scan() {
  const Location top{name(), 0, -1};
  RecordReader rr(bytes(), name(),
                  {.expand_chunks = false, .report_chunks = false, .check_crcs = true});
  std::vector<ChunkIndex> found;
  std::vector<AttachmentIndex> attachments;
  std::vector<MetadataIndex> metadata;
  ByteBuffer buf;
  Record rec;
  auto add_schema = [&](Schema s, uint64_t where) {
    auto [it, inserted] = schemas_.emplace(s.id, s);
    if (!inserted && !(it->second == s)) {
      warnings_.push_back(top.at(where) + ": schema id " + std::to_string(s.id) +
                          " redefined with different content");
    }
  };
  auto add_channel = [&](Channel c, uint64_t where) {
    auto [it, inserted] = channels_.emplace(c.id, c);
    if (!inserted && !(it->second == c)) {
      warnings_.push_back(top.at(where) + ": channel id " + std::to_string(c.id) +
                          " redefined with different content");
    }
  };
  for (;;) {
    auto more = rr.next(&rec);
    if (!more) {
      warnings_.push_back(more.status().message() + "; records before it are read");
      break;
    }
    if (!*more) break;
    if (rec.opcode == static_cast<uint8_t>(Opcode::kDataEnd)) break;
    if (auto* ch = std::get_if<Chunk>(&rec.value)) {
      Status st = detail::decompress(ch->compression, ch->records, ch->uncompressed_size, &buf, top,
                                     rec.offset);
      if (st && ch->uncompressed_crc != 0 && detail::crc32(buf) != ch->uncompressed_crc) {
        st = bad(top, rec.offset, "chunk CRC mismatch", ErrorCode::kCorrupt);
      }
      if (!st) {
        warnings_.push_back(st.message() + "; chunk skipped");
        continue;
      }
      const Location loc{name(), 0, static_cast<int64_t>(rec.offset)};
      size_t p = 0;
      while (p < buf.size()) {
        auto inner = detail::next_in_chunk(buf, &p, loc);
        if (!inner) {
          warnings_.push_back(inner.status().message() + "; rest of chunk skipped");
          break;
        }
        if (auto* s = std::get_if<Schema>(&inner->value)) add_schema(std::move(*s), rec.offset);
        if (auto* c = std::get_if<Channel>(&inner->value)) add_channel(std::move(*c), rec.offset);
      }
      ChunkIndex ci;
      ci.message_start_time = ch->message_start_time;
      ci.message_end_time = ch->message_end_time;
      ci.chunk_start_offset = rec.offset;
      ci.chunk_length = 9 + rec.length;
      ci.compression = ch->compression;
      ci.compressed_size = ch->records.size();
      ci.uncompressed_size = ch->uncompressed_size;
      found.push_back(std::move(ci));
    } else if (auto* s = std::get_if<Schema>(&rec.value)) {
      add_schema(std::move(*s), rec.offset);
    } else if (auto* c = std::get_if<Channel>(&rec.value)) {
      add_channel(std::move(*c), rec.offset);
    } else if (auto* m = std::get_if<Message>(&rec.value)) {
      loose_.push_back({m->log_time, rec.offset});
    } else if (auto* a = std::get_if<Attachment>(&rec.value)) {
      attachments.push_back(AttachmentIndex{rec.offset, 9 + rec.length, a->log_time, a->create_time,
                                            a->data.size(), a->name, a->media_type});
    } else if (auto* md = std::get_if<Metadata>(&rec.value)) {
      metadata.push_back(MetadataIndex{rec.offset, 9 + rec.length, md->name});
    }
  }
  chunks_ = std::move(found);
  if (attachment_indexes_.empty()) attachment_indexes_ = std::move(attachments);
  if (metadata_indexes_.empty()) metadata_indexes_ = std::move(metadata);
  std::stable_sort(loose_.begin(), loose_.end(),
                   [](const Loose& a, const Loose& b) { return a.log_time < b.log_time; });
  return {};
}

Result<std::vector<Metadata>> Reader::read_metadata() const {
  std::vector<Metadata> out;
  const auto b = bytes();
  const Location top{name(), 0, -1};
  for (const auto& mi : metadata_indexes_) {
    if (mi.offset > b.size() || mi.length < 9 || mi.length > b.size() - mi.offset ||
        b[mi.offset] != static_cast<uint8_t>(Opcode::kMetadata)) {
      return bad(top, mi.offset, "metadata index \"" + mi.name + "\" does not point at a record",
                 ErrorCode::kCorrupt);
    }
    uint64_t len = 0;
    std::memcpy(&len, b.data() + mi.offset + 1, 8);
    if (len > mi.length - 9) {
      return bad(top, mi.offset, "metadata record longer than its index says", ErrorCode::kCorrupt);
    }
    auto v = detail::parse_record(0x0C, b.subspan(mi.offset + 9, len), top, mi.offset + 9);
    if (!v) return v.status();
    out.push_back(std::get<Metadata>(std::move(*v)));
  }
  return out;
}

Result<std::vector<AttachmentRecord>> Reader::read_attachments() const {
  std::vector<AttachmentRecord> out;
  const auto b = bytes();
  const Location top{name(), 0, -1};
  for (const auto& ai : attachment_indexes_) {
    if (ai.offset > b.size() || ai.length < 9 || ai.length > b.size() - ai.offset ||
        b[ai.offset] != static_cast<uint8_t>(Opcode::kAttachment)) {
      return bad(top, ai.offset, "attachment index \"" + ai.name + "\" does not point at a record",
                 ErrorCode::kCorrupt);
    }
    uint64_t len = 0;
    std::memcpy(&len, b.data() + ai.offset + 1, 8);
    if (len > ai.length - 9) {
      return bad(top, ai.offset, "attachment record longer than its index says",
                 ErrorCode::kCorrupt);
    }
    auto v = detail::parse_record(0x09, b.subspan(ai.offset + 9, len), top, ai.offset + 9);
    if (!v) return v.status();
    const auto& a = std::get<Attachment>(*v);
    out.push_back(AttachmentRecord{ai.offset, a.log_time, a.create_time, a.name, a.media_type,
                                   std::vector<uint8_t>(a.data.begin(), a.data.end())});
  }
  return out;
}

Status Reader::read_messages(const ReadOptions& options,
                             const std::function<bool(const MessageView&)>& on_message) const {
  const auto b = bytes();
  const Location top{name(), 0, -1};
  // Channel filter, by id.
  const size_t n_ids = channels_.empty() ? 1 : size_t{channels_.rbegin()->first} + 1;
  std::vector<const Channel*> by_id(n_ids, nullptr);
  std::vector<char> wanted(n_ids, options.topics.empty() ? 1 : 0);
  auto is_wanted = [&](uint16_t id) { return id < n_ids && wanted[id]; };
  auto channel = [&](uint16_t id) { return id < n_ids ? by_id[id] : nullptr; };
  for (const auto& [id, c] : channels_) {
    by_id[id] = &c;
    if (!options.topics.empty() &&
        std::find(options.topics.begin(), options.topics.end(), c.topic) != options.topics.end()) {
      wanted[id] = 1;
    }
  }
  auto schema_of = [&](const Channel* c) -> const Schema* {
    if (c->schema_id == 0) return nullptr;
    auto it = schemas_.find(c->schema_id);
    return it == schemas_.end() ? nullptr : &it->second;
  };
  const bool no_end = options.end == UINT64_MAX;
  auto in_range = [&](uint64_t t) { return t >= options.start && (no_end || t < options.end); };

  // Chunks that may hold wanted messages, by start time.
  std::vector<const ChunkIndex*> blocks;
  for (const auto& ci : chunks_) {
    if (ci.message_end_time < options.start || (!no_end && ci.message_start_time >= options.end))
      continue;
    if (!options.topics.empty() && !ci.message_index_offsets.empty()) {
      bool any = false;
      for (const auto& [id, off] : ci.message_index_offsets) any = any || is_wanted(id);
      if (!any) continue;
    }
    blocks.push_back(&ci);
  }
  std::stable_sort(blocks.begin(), blocks.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
    if (a->message_start_time != b->message_start_time) {
      return a->message_start_time < b->message_start_time;
    }
    return a->chunk_start_offset < b->chunk_start_offset;
  });

  struct Pending {
    uint64_t log_time, file_order, inner;
    uint32_t buf;
  };
  auto later = [](const Pending& a, const Pending& b) {
    if (a.log_time != b.log_time) return a.log_time > b.log_time;
    if (a.file_order != b.file_order) return a.file_order > b.file_order;
    return a.inner > b.inner;
  };
  std::priority_queue<Pending, std::vector<Pending>, decltype(later)> heap(later);
  struct Loaded {
    ByteBuffer data;
    size_t pending = 0;
  };
  std::vector<Loaded> bufs;
  std::vector<uint32_t> free_bufs;
  ByteBuffer chunk_record;  // the compressed chunk being loaded (FileBytes::read)

  auto load = [&](const ChunkIndex& ci) -> Status {
    const uint64_t at = ci.chunk_start_offset;
    if (at > b.size() || b.size() - at < 9 || b[at] != static_cast<uint8_t>(Opcode::kChunk)) {
      return bad(top, at, "chunk index points at no chunk record", ErrorCode::kCorrupt);
    }
    uint64_t len = 0;
    std::memcpy(&len, b.data() + at + 1, 8);
    if (len > b.size() - at - 9) {
      return bad(top, at,
                 "chunk record length " + std::to_string(len) + " exceeds the " +
                     std::to_string(b.size() - at - 9) + " bytes left");
    }
    auto v = detail::parse_record(0x06, file_->read(at + 9, len, &chunk_record), top, at + 9);
    if (!v) return v.status();
    const auto& ch = std::get<Chunk>(*v);
    uint32_t slot;
    if (!free_bufs.empty()) {
      slot = free_bufs.back();
      free_bufs.pop_back();
    } else {
      slot = static_cast<uint32_t>(bufs.size());
      bufs.emplace_back();
    }
    Loaded& L = bufs[slot];
    if (Status st =
            detail::decompress(ch.compression, ch.records, ch.uncompressed_size, &L.data, top, at);
        !st) {
      return st;
    }
    if (ch.uncompressed_crc != 0) {
      uint32_t c = detail::crc32(L.data);
      if (c != ch.uncompressed_crc) {
        return bad(top, at,
                   "chunk CRC mismatch: record says " + std::to_string(ch.uncompressed_crc) +
                       ", uncompressed data has " + std::to_string(c),
                   ErrorCode::kCorrupt);
      }
    }
    const Location loc{name(), 0, static_cast<int64_t>(at)};
    size_t p = 0;
    while (p < L.data.size()) {
      const size_t rec_at = p;
      auto hdr = detail::next_message_header(L.data, &p, loc);
      if (!hdr) return hdr.status();
      if (!hdr->is_message) continue;
      if (!is_wanted(hdr->channel_id) || !in_range(hdr->log_time)) continue;
      heap.push({hdr->log_time, at, rec_at, slot});
      ++L.pending;
    }
    if (L.pending == 0) free_bufs.push_back(slot);
    return {};
  };

  // Loose messages (files without chunks), already in time order.
  std::vector<Loose> loose;
  for (const auto& l : loose_) {
    if (in_range(l.log_time)) loose.push_back(l);
  }
  size_t next_block = 0, next_loose = 0;
  constexpr uint64_t kNone = UINT64_MAX;
  for (;;) {
    while (next_block < blocks.size()) {
      uint64_t frontier = kNone;
      bool have = false;
      if (!heap.empty()) {
        frontier = heap.top().log_time;
        have = true;
      }
      if (next_loose < loose.size()) {
        frontier = std::min(frontier, loose[next_loose].log_time);
        have = true;
      }
      if (have && blocks[next_block]->message_start_time > frontier) break;
      if (Status st = load(*blocks[next_block]); !st) return st;
      ++next_block;
    }
    const bool heap_first = !heap.empty() && (next_loose >= loose.size() ||
                                              heap.top().log_time < loose[next_loose].log_time ||
                                              (heap.top().log_time == loose[next_loose].log_time &&
                                               heap.top().file_order < loose[next_loose].offset));
    std::span<const uint8_t> body;
    uint64_t body_pos = 0;
    Location loc = top;
    if (heap_first) {
      Pending e = heap.top();
      heap.pop();
      const auto& data = bufs[e.buf].data;
      uint64_t len = 0;
      std::memcpy(&len, data.data() + e.inner + 1, 8);
      body = std::span<const uint8_t>(data).subspan(e.inner + 9, len);
      body_pos = e.inner + 9;
      loc = Location{name(), 0, static_cast<int64_t>(e.file_order)};
      auto v = detail::parse_record(0x05, body, loc, body_pos);
      if (!v) return v.status();
      const auto& m = std::get<Message>(*v);
      const Channel* c = channel(m.channel_id);
      if (!c) {
        return bad(loc, e.inner, "message on unknown channel " + std::to_string(m.channel_id),
                   ErrorCode::kCorrupt);
      }
      bool go =
          on_message(MessageView{c, schema_of(c), m.sequence, m.log_time, m.publish_time, m.data});
      if (--bufs[e.buf].pending == 0) free_bufs.push_back(e.buf);
      if (!go) return {};
    } else if (next_loose < loose.size()) {
      const uint64_t at = loose[next_loose++].offset;
      uint64_t len = 0;
      std::memcpy(&len, b.data() + at + 1, 8);
      auto v = detail::parse_record(0x05, b.subspan(at + 9, len), top, at + 9);
      if (!v) return v.status();
      const auto& m = std::get<Message>(*v);
      const Channel* c = channel(m.channel_id);
      if (!c) {
        return bad(top, at, "message on unknown channel " + std::to_string(m.channel_id),
                   ErrorCode::kCorrupt);
      }
      if (!is_wanted(m.channel_id)) continue;
      if (!on_message(
              MessageView{c, schema_of(c), m.sequence, m.log_time, m.publish_time, m.data})) {
        return {};
      }
    } else if (next_block >= blocks.size()) {
      return {};
    }
  }
}

}  // namespace semexp::mcap
