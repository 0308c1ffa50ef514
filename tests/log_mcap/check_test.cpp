// check_file (doctor) and recover: clean files, damage found at the right offsets, truncation at
// every byte, and the crash-safety test (SIGKILL of a writing child process at 20 points).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "log/mcap/codec.hpp"
#include "log/mcap/mcap.hpp"
#include "tests/log_mcap/test_util.hpp"

namespace semexp::mcap {
namespace {

using test::Sent;

// Removes before writing: ext4 flushes a truncated-and-rewritten file to disk on close, which
// makes thousands of rewrites slow.
void put_file(const std::string& path, std::span<const uint8_t> bytes) {
  std::filesystem::remove(path);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<uint8_t> small_log(std::vector<Sent>* sent, Compression c = Compression::kZstd,
                               int n = 60) {
  std::vector<uint8_t> file;
  WriterOptions o;
  o.profile = "t";
  o.compression = c;
  o.chunk_size = 600;
  o.flush_interval_ns = 0;
  auto w = Writer::to_buffer(&file, o);
  std::mt19937_64 rng(1234);
  *sent = test::write_log(*w, rng, n, 60);
  EXPECT_TRUE(w->write_attachment(1, 2, "cal.yaml", "text/yaml", (*sent)[0].data));
  EXPECT_TRUE(w->write_metadata("run", {{"a", "b"}}));
  EXPECT_TRUE(w->close());
  return file;
}

bool has_problem(const std::vector<Problem>& ps, uint64_t at, const std::string& text) {
  for (const auto& p : ps) {
    if (p.offset == at && p.message.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string dump(const std::vector<Problem>& ps) {
  std::string s;
  for (const auto& p : ps) s += p.message + "\n";
  return s;
}

TEST(Check, CleanFileHasNoProblems) {
  std::vector<Sent> sent;
  for (auto c : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    auto file = small_log(&sent, c);
    auto ps = check_bytes(file, "ok.mcap");
    EXPECT_TRUE(ps.empty()) << dump(ps);
  }
}

TEST(Check, FindsDamageAtItsOffset) {
  std::vector<Sent> sent;
  auto file = small_log(&sent, Compression::kNone);
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  const auto idx = r->chunk_indexes();
  ASSERT_GE(idx.size(), 3u);
  {
    auto f = file;  // a flipped payload byte inside the second chunk
    f[idx[1].chunk_start_offset + idx[1].chunk_length - 5] ^= 0x40;
    auto ps = check_bytes(f, "d.mcap");
    EXPECT_TRUE(has_problem(ps, idx[1].chunk_start_offset, "chunk CRC mismatch")) << dump(ps);
    EXPECT_TRUE(has_problem(ps, ps.back().offset, "CRC mismatch")) << dump(ps);
  }
  {
    auto f = file;  // a chunk index that lies about the chunk's end time
    auto ps0 = check_bytes(f, "d.mcap");
    ASSERT_TRUE(ps0.empty());
    Writer* none = nullptr;
    (void)none;
    // Re-write with the chunk index's message_end_time changed: find the index record.
    uint64_t s = r->footer()->summary_start;
    uint64_t p = s;
    while (f[p] != static_cast<uint8_t>(Opcode::kChunkIndex)) {
      uint64_t len;
      std::memcpy(&len, f.data() + p + 1, 8);
      p += 9 + len;
    }
    f[p + 9 + 8] ^= 1;
    auto ps = check_bytes(f, "d.mcap");
    EXPECT_TRUE(has_problem(ps, p, "message_end_time")) << dump(ps);
    EXPECT_TRUE(has_problem(ps, f.size() - 8 - 29, "summary CRC mismatch")) << dump(ps);
  }
  {
    auto f = file;  // a message index entry pointing elsewhere
    uint64_t p = idx[0].message_index_offsets.front().second;
    f[p + 9 + 2 + 4 + 8] ^= 1;  // first entry's offset
    auto ps = check_bytes(f, "d.mcap");
    EXPECT_TRUE(has_problem(ps, p, "message index for channel")) << dump(ps);
  }
  {
    auto f = file;  // truncated: no footer
    f.resize(idx[2].chunk_start_offset + 10);
    auto ps = check_bytes(f, "t.mcap");
    EXPECT_TRUE(has_problem(ps, idx[2].chunk_start_offset, "exceeds")) << dump(ps);
  }
}

TEST(Recover, CleanFileIsLosslessAndEqual) {
  std::vector<Sent> sent;
  auto file = small_log(&sent, Compression::kLz4);
  const std::string in = test::temp_path("clean_in.mcap"), out = test::temp_path("clean_out.mcap");
  put_file(in, file);
  auto rep = recover(in, out, RecoverOptions{});
  ASSERT_TRUE(rep) << rep.status().message();
  EXPECT_TRUE(rep->lossless()) << (rep->notes.empty() ? "" : rep->notes[0]);
  EXPECT_EQ(rep->messages_kept, sent.size());
  auto r = Reader::open(out);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->profile(), "t");
  EXPECT_EQ(test::read_all(*r), test::time_ordered(sent));
  EXPECT_EQ(r->channels().size(), 2u);
  EXPECT_EQ(r->read_attachments()->size(), 1u);
  EXPECT_EQ(r->read_metadata()->size(), 1u);
  EXPECT_TRUE(check_file(out).empty()) << dump(check_file(out));
}

// Truncate a small file at every byte: the streamed reader and recover never crash, and recover
// keeps every message of every chunk that is whole before the cut.
TEST(Recover, TruncationAtEveryByteKeepsEveryWholeChunk) {
  std::vector<Sent> sent;
  auto file = small_log(&sent, Compression::kZstd, 40);
  auto full = Reader::open_buffer(file);
  ASSERT_TRUE(full);
  // Messages of each chunk, by the chunk's end offset (message indexes included).
  struct Piece {
    uint64_t end;
    std::vector<uint32_t> seqs;
  };
  std::vector<Piece> pieces;
  {
    RecordReader rr(file, "f", {.expand_chunks = true, .report_chunks = true});
    Record rec;
    while (*rr.next(&rec)) {
      if (rec.opcode == static_cast<uint8_t>(Opcode::kChunk)) {
        pieces.push_back({rec.offset + 9 + rec.length, {}});
      } else if (auto* m = std::get_if<Message>(&rec.value)) {
        pieces.back().seqs.push_back(m->sequence);
      }
    }
  }
  ASSERT_GE(pieces.size(), 3u);
  uint64_t data_end_end = 0;
  {
    RecordReader rr(file, "f", {.expand_chunks = false});
    Record rec;
    while (*rr.next(&rec)) {
      if (rec.opcode == static_cast<uint8_t>(Opcode::kDataEnd))
        data_end_end = rec.offset + 9 + rec.length;
    }
  }
  for (size_t cut = 0; cut <= file.size(); ++cut) {
    std::vector<uint8_t> f(file.begin(), file.begin() + static_cast<ptrdiff_t>(cut));
    RecordReader rr(f, "cut");
    Record rec;
    for (;;) {
      auto more = rr.next(&rec);
      if (!more || !*more) break;
    }
    std::vector<uint8_t> out;
    auto rep = recover_buffer(f, "cut.mcap", &out, RecoverOptions{});
    if (cut < 8) {
      EXPECT_FALSE(rep) << cut;
      continue;
    }
    ASSERT_TRUE(rep) << cut << ": " << rep.status().message();
    std::set<uint32_t> want;
    for (const auto& p : pieces) {
      if (p.end <= cut) want.insert(p.seqs.begin(), p.seqs.end());
    }
    auto r = Reader::open_buffer(out);
    ASSERT_TRUE(r) << cut << ": " << r.status().message();
    std::set<uint32_t> got;
    for (const auto& m : test::read_all(*r)) got.insert(m.seq);
    EXPECT_EQ(got, want) << "cut at " << cut;
    EXPECT_EQ(rep->messages_kept, want.size()) << cut;
    // Lossless exactly when the whole data section is kept: a file cut before its DataEnd was
    // not finished, even when the cut falls between records, and what followed it is lost.
    EXPECT_EQ(rep->lossless(), cut >= data_end_end) << "cut at " << cut;
    EXPECT_EQ(rep->unfinished, cut < data_end_end) << "cut at " << cut;
    EXPECT_TRUE(check_bytes(out, "o").empty()) << cut << ": " << dump(check_bytes(out, "o"));
  }
}

// A chunk whose CRC does not match holds bytes that are not what was written: its messages are
// dropped and counted lost, unless the caller asks to keep them.
TEST(Recover, DropsChunksWhoseCrcFailsUnlessAskedToKeepThem) {
  std::vector<Sent> sent;
  auto file = small_log(&sent, Compression::kNone);
  const auto idx = Reader::open_buffer(file)->chunk_indexes();
  ASSERT_GE(idx.size(), 3u);
  uint64_t in_second = 0;
  {
    RecordReader rr(file, "f", {.expand_chunks = true, .report_chunks = false});
    Record rec;
    while (*rr.next(&rec)) {
      in_second += std::holds_alternative<Message>(rec.value) &&
                   rec.chunk_offset == idx[1].chunk_start_offset;
    }
  }
  ASSERT_GT(in_second, 0u);
  file[idx[1].chunk_start_offset + idx[1].chunk_length - 5] ^= 0x40;  // a payload byte
  for (bool keep : {false, true}) {
    std::vector<uint8_t> out;
    auto rep = recover_buffer(file, "crc.mcap", &out, {.keep_unverified = keep});
    ASSERT_TRUE(rep) << rep.status().message();
    EXPECT_FALSE(rep->lossless());
    EXPECT_EQ(rep->chunks_damaged, 1u);
    EXPECT_EQ(rep->messages_kept, keep ? sent.size() : sent.size() - in_second);
    EXPECT_EQ(rep->messages_lost_estimate, keep ? 0u : in_second);
    ASSERT_FALSE(rep->notes.empty());
    EXPECT_NE(rep->notes[0].find("CRC mismatch"), std::string::npos) << rep->notes[0];
    EXPECT_TRUE(check_bytes(out, "o").empty()) << dump(check_bytes(out, "o"));
  }
}

// A summary without a CRC can be damaged unnoticed: a Statistics record claiming 2^50 messages
// must not turn into "lost about 2^50 messages".
TEST(Recover, IgnoresAnInconsistentStatisticsRecord) {
  std::vector<uint8_t> file;
  WriterOptions o;
  o.profile = "t";
  o.chunk_size = 600;
  o.flush_interval_ns = 0;
  o.crc_summary = false;
  auto w = Writer::to_buffer(&file, o);
  std::mt19937_64 rng(99);
  const auto sent = test::write_log(*w, rng, 40, 60);
  ASSERT_TRUE(w->close());
  auto footer = Reader::open_buffer(file)->footer();
  ASSERT_TRUE(footer && footer->summary_start > 0 && footer->summary_crc == 0);
  uint64_t at = footer->summary_start;
  bool patched = false;
  while (at + 9 <= file.size() && !patched) {
    uint64_t len = 0;
    std::memcpy(&len, &file[at + 1], 8);
    if (file[at] == static_cast<uint8_t>(Opcode::kStatistics)) {
      const uint64_t claimed = uint64_t{1} << 50;
      std::memcpy(&file[at + 9], &claimed, 8);  // message_count is the first field
      patched = true;
    }
    at += 9 + len;
  }
  ASSERT_TRUE(patched);
  std::vector<uint8_t> out;
  auto rep = recover_buffer(file, "stats.mcap", &out, {});
  ASSERT_TRUE(rep) << rep.status().message();
  EXPECT_EQ(rep->messages_kept, sent.size());
  EXPECT_EQ(rep->messages_lost_estimate, 0u);
  bool noted = false;
  for (const auto& n : rep->notes) noted |= n.find("Statistics record is inconsistent") != n.npos;
  EXPECT_TRUE(noted);
}

// A channel id the file redefines keeps its later messages on their own channel, and a channel
// naming a schema the file never defines is kept (without a schema) with its messages.
TEST(Recover, RedefinedChannelsAndUndefinedSchemasKeepTheirMessages) {
  std::vector<uint8_t> file;
  detail::Out o(&file);
  o.raw(kMagic, sizeof kMagic);
  detail::put_header(o, Header{"t", "hand-made"});
  const uint8_t payload[2] = {1, 2};
  detail::put_channel(o, Channel{1, 0, "/a", "raw", {}});
  detail::put_message(o, 1, 0, 10, 10, payload);
  detail::put_channel(o, Channel{1, 0, "/b", "raw", {}});  // the same id, another topic
  detail::put_message(o, 1, 1, 20, 20, payload);
  detail::put_channel(o, Channel{2, 9, "/c", "protobuf", {}});  // schema 9 is never defined
  detail::put_message(o, 2, 2, 30, 30, payload);
  detail::put_data_end(o, 0);
  detail::put_footer(o, Footer{});
  o.raw(kMagic, sizeof kMagic);
  std::vector<uint8_t> out;
  auto rep = recover_buffer(file, "hand.mcap", &out, {});
  ASSERT_TRUE(rep) << rep.status().message();
  EXPECT_EQ(rep->messages_kept, 3u);
  EXPECT_EQ(rep->messages_lost_estimate, 0u);
  std::map<uint64_t, std::string> topic_at;
  auto r = Reader::open_buffer(out);
  ASSERT_TRUE(r) << r.status().message();
  ASSERT_TRUE(r->read_messages({}, [&](const MessageView& m) {
    topic_at[m.log_time] = m.channel->topic;
    return true;
  }));
  EXPECT_EQ(topic_at, (std::map<uint64_t, std::string>{{10, "/a"}, {20, "/b"}, {30, "/c"}}));
}

TEST(Recover, ResynchronisesAfterGarbageInTheMiddle) {
  std::vector<Sent> sent;
  auto file = small_log(&sent, Compression::kZstd);
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  auto idx = r->chunk_indexes();
  ASSERT_GE(idx.size(), 4u);
  // Overwrite the second chunk's header with garbage, length field included.
  for (uint64_t i = 0; i < 20; ++i) file[idx[1].chunk_start_offset + i] = 0xEE;
  const std::string in = test::temp_path("mid_in.mcap"), out = test::temp_path("mid_out.mcap");
  put_file(in, file);
  auto rep = recover(in, out, RecoverOptions{});
  ASSERT_TRUE(rep) << rep.status().message();
  EXPECT_FALSE(rep->lossless());
  EXPECT_GT(rep->bytes_discarded, 0u);
  EXPECT_EQ(rep->chunks_kept, idx.size() - 1);
  // The statistics of the damaged file tell how many were lost.
  uint64_t second = 0;
  {
    std::vector<uint8_t> orig = small_log(&sent, Compression::kZstd);
    RecordReader rr(orig, "o");
    Record rec;
    uint64_t chunk = 0;
    while (*rr.next(&rec)) {
      if (std::holds_alternative<Message>(rec.value) &&
          rec.chunk_offset == idx[1].chunk_start_offset) {
        ++second;
      }
      (void)chunk;
    }
  }
  EXPECT_EQ(rep->messages_kept, sent.size() - second);
  EXPECT_EQ(rep->messages_lost_estimate, second);
}

// The crash-safety test: a child writes a log, flushing every few messages and reporting the
// last flushed sequence number through a pipe; it is killed with SIGKILL at 20 seeded points.
// Every message that was in a flushed chunk must come back from recover.
TEST(Recover, SigkillLosesNothingThatWasFlushed) {
  std::mt19937_64 rng(20260613);
  for (int trial = 0; trial < 20; ++trial) {
    const std::string path = test::temp_path("crash_" + std::to_string(trial) + ".mcap");
    const std::string out = test::temp_path("crash_" + std::to_string(trial) + "_rec.mcap");
    const int kill_after = 1 + static_cast<int>(rng() % 40);  // flush reports before the kill
    const uint64_t seed = rng();
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      WriterOptions o;
      o.profile = "crash";
      o.compression = (seed % 2) ? Compression::kZstd : Compression::kLz4;
      o.chunk_size = 20'000;  // size-closed chunks too, between the flushes
      auto w = Writer::open(path, o);
      if (!w) ::_exit(3);
      std::mt19937_64 crng(seed);
      auto s = (*w)->add_schema("S", "raw", {});
      auto ch = (*w)->add_channel(*s, "/x", "raw");
      for (uint32_t i = 0; i < 200000; ++i) {
        auto d = test::payload(crng, 100 + crng() % 2000);
        if (!(*w)->write_message(*ch, i, i * 1000, i * 1000, d)) ::_exit(4);
        if (i % 7 == 6) {
          if (!(*w)->flush()) ::_exit(5);
          if (::write(fds[1], &i, sizeof i) != sizeof i) ::_exit(6);
        }
      }
      ::_exit(0);
    }
    ::close(fds[1]);
    uint32_t flushed = 0;
    bool any = false;
    int reports = 0;
    uint32_t v;
    while (reports < kill_after && ::read(fds[0], &v, sizeof v) == sizeof v) {
      flushed = v;
      any = true;
      ++reports;
    }
    ::kill(pid, SIGKILL);
    // Reports written before the kill took effect are flushed too.
    while (::read(fds[0], &v, sizeof v) == sizeof v) flushed = v;
    ::close(fds[0]);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(any) << "trial " << trial << ": child reported nothing (status " << status << ")";
    auto rep = recover(path, out, RecoverOptions{});
    ASSERT_TRUE(rep) << rep.status().message();
    auto r = Reader::open(out);
    ASSERT_TRUE(r) << r.status().message();
    std::vector<bool> seen(flushed + 1, false);
    uint64_t n = 0;
    ASSERT_TRUE(r->read_messages({}, [&](const MessageView& m) {
      if (m.sequence <= flushed) seen[m.sequence] = true;
      ++n;
      return true;
    }));
    for (uint32_t i = 0; i <= flushed; ++i) {
      ASSERT_TRUE(seen[i]) << "trial " << trial << ": flushed message " << i << " lost";
    }
    EXPECT_EQ(n, rep->messages_kept);
    std::filesystem::remove(path);
    std::filesystem::remove(out);
  }
}

}  // namespace
}  // namespace semexp::mcap
