// Reader: time order over overlapping chunks, filters, scan fallback, damaged and hostile input.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "log/mcap/mcap.hpp"
#include "tests/log_mcap/test_util.hpp"

namespace semexp::mcap {
namespace {

using test::Sent;

WriterOptions small_chunks(Compression c = Compression::kZstd) {
  WriterOptions o;
  o.profile = "test";
  o.compression = c;
  o.chunk_size = 2000;
  o.flush_interval_ns = 0;
  return o;
}

TEST(Reader, OverlappingChunksComeOutInLogTimeOrder) {
  std::mt19937_64 rng(7);
  std::vector<uint8_t> file;
  auto w = Writer::to_buffer(&file, small_chunks());
  auto s = w->add_schema("S", "raw", {});
  auto ch = w->add_channel(*s, "/x", "raw");
  // Three interleaved clocks: every chunk spans times that other chunks also span.
  std::vector<Sent> sent;
  for (uint32_t i = 0; i < 600; ++i) {
    uint64_t t = (i % 3) * 1000 + (i / 3) * 7 + rng() % 5;
    auto d = test::payload(rng, 50 + rng() % 200);
    ASSERT_TRUE(w->write_message(*ch, i, t, t, d));
    sent.push_back({*ch, i, t, d});
  }
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r) << r.status().message();
  auto idx = r->chunk_indexes();
  ASSERT_GT(idx.size(), 10u);
  int overlaps = 0;
  for (size_t i = 0; i + 1 < idx.size(); ++i) {
    for (size_t j = i + 1; j < idx.size(); ++j) {
      overlaps += idx[i].message_start_time <= idx[j].message_end_time &&
                  idx[j].message_start_time <= idx[i].message_end_time;
    }
  }
  EXPECT_GT(overlaps, 20);
  EXPECT_EQ(test::read_all(*r), test::time_ordered(sent));
}

TEST(Reader, TopicAndTimeFiltersMatchAReferenceFilter) {
  std::mt19937_64 rng(11);
  std::vector<uint8_t> file;
  auto w = Writer::to_buffer(&file, small_chunks(Compression::kLz4));
  auto sent = test::write_log(*w, rng, 400, 300, 200);
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  for (int trial = 0; trial < 20; ++trial) {
    Reader::ReadOptions o;
    if (trial % 3 == 1) o.topics = {"/a"};
    if (trial % 3 == 2) o.topics = {"/b", "/nope"};
    o.start = 1000 + rng() % 4000;
    o.end = o.start + rng() % 3000;
    std::vector<Sent> want;
    for (const auto& m : test::time_ordered(sent)) {
      const std::string topic = r->channels().at(m.channel).topic;
      bool topic_ok =
          o.topics.empty() || std::find(o.topics.begin(), o.topics.end(), topic) != o.topics.end();
      if (topic_ok && m.t >= o.start && m.t < o.end) want.push_back(m);
    }
    EXPECT_EQ(test::read_all(*r, o), want) << "trial " << trial;
  }
  int n = 0;
  ASSERT_TRUE(r->read_messages({}, [&](const MessageView&) { return ++n < 5; }));
  EXPECT_EQ(n, 5);
}

TEST(Reader, FallsBackToALinearScanWithoutIndexes) {
  for (int variant = 0; variant < 3; ++variant) {
    std::mt19937_64 rng(3);
    std::vector<uint8_t> file;
    WriterOptions o = small_chunks();
    if (variant == 0) o.chunk_indexes = false;
    if (variant == 1) o.use_chunks = false;
    if (variant == 2) {
      o.repeat_channels = o.repeat_schemas = o.chunk_indexes = o.statistics = false;
      o.summary_offsets = o.attachment_indexes = o.metadata_indexes = false;
    }
    auto w = Writer::to_buffer(&file, o);
    auto sent = test::write_log(*w, rng, 200, 100);
    ASSERT_TRUE(w->write_attachment(5, 6, "a.bin", "application/octet-stream", sent[0].data));
    ASSERT_TRUE(w->close());
    auto r = Reader::open_buffer(file);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_FALSE(r->indexed());
    EXPECT_EQ(r->channels().size(), 2u);
    EXPECT_EQ(test::read_all(*r), test::time_ordered(sent)) << "variant " << variant;
    auto att = r->read_attachments();
    ASSERT_TRUE(att);
    ASSERT_EQ(att->size(), 1u);
    EXPECT_EQ((*att)[0].data, sent[0].data);
    EXPECT_TRUE(check_bytes(file, "v").empty()) << check_bytes(file, "v")[0].message;
  }
}

TEST(Reader, HugeLengthGivesACleanErrorWithFileAndOffset) {
  std::vector<uint8_t> file;
  WriterOptions o = small_chunks(Compression::kNone);
  auto w = Writer::to_buffer(&file, o);
  std::mt19937_64 rng(5);
  test::write_log(*w, rng, 80, 100);
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  ASSERT_GE(r->chunk_indexes().size(), 2u);
  const uint64_t at = r->chunk_indexes()[1].chunk_start_offset;
  const uint64_t huge = uint64_t{1} << 60;
  std::memcpy(file.data() + at + 1, &huge, 8);

  RecordReader rr(file, "run.mcap");
  Record rec;
  Status st;
  for (;;) {
    auto more = rr.next(&rec);
    if (!more) {
      st = more.status();
      break;
    }
    ASSERT_TRUE(*more) << "reached the end despite the damage";
  }
  const std::string want = "run.mcap: byte " + std::to_string(at) +
                           ": chunk record length 1152921504606846976 exceeds the " +
                           std::to_string(file.size() - at - 9) + " bytes left";
  EXPECT_EQ(st.message(), want);
  // The indexed reader sees the damage when it reaches that chunk.
  auto r2 = Reader::open_buffer(file, "run.mcap");
  ASSERT_TRUE(r2);
  Status rs = r2->read_messages({}, [](const MessageView&) { return true; });
  EXPECT_FALSE(rs);
  EXPECT_NE(rs.message().find("run.mcap: byte " + std::to_string(at)), std::string::npos)
      << rs.message();
}

TEST(Reader, LyingUncompressedSizeIsRefusedWithoutAllocatingIt) {
  std::vector<uint8_t> file;
  auto w = Writer::to_buffer(&file, small_chunks(Compression::kZstd));
  std::mt19937_64 rng(5);
  test::write_log(*w, rng, 5, 100);
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  ASSERT_GE(r->chunk_indexes().size(), 1u);
  const uint64_t at = r->chunk_indexes()[0].chunk_start_offset;
  for (uint64_t lie : {uint64_t{1} << 40, uint64_t{1} << 30, uint64_t{3}}) {
    auto bad = file;
    std::memcpy(bad.data() + at + 9 + 16, &lie, 8);  // uncompressed_size
    RecordReader rr(bad, "lie.mcap");
    Record rec;
    bool failed = false;
    for (;;) {
      auto more = rr.next(&rec);
      if (!more) {
        failed = true;
        EXPECT_NE(more.status().message().find("lie.mcap: byte " + std::to_string(at)),
                  std::string::npos)
            << more.status().message();
        break;
      }
      if (!*more) break;
    }
    EXPECT_TRUE(failed) << lie;
  }
}

TEST(Reader, GarbageNeverCrashes) {
  std::mt19937_64 rng(99);
  std::vector<uint8_t> good;
  auto w = Writer::to_buffer(&good, small_chunks(Compression::kLz4));
  test::write_log(*w, rng, 40, 200);
  ASSERT_TRUE(w->close());
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> f = good;
    if (trial % 2 == 0) {
      for (int k = 0; k < 1 + trial % 7; ++k)
        f[8 + rng() % (f.size() - 8)] = static_cast<uint8_t>(rng());
    } else {
      f.resize(8 + rng() % 400);
      for (size_t i = 8; i < f.size(); ++i) f[i] = static_cast<uint8_t>(rng() % 16);
    }
    RecordReader rr(f, "g");
    Record rec;
    for (int i = 0; i < 100000; ++i) {
      auto more = rr.next(&rec);
      if (!more || !*more) break;
    }
    auto r = Reader::open_buffer(f, "g");
    if (r) {
      (void)r->read_messages({}, [](const MessageView&) { return true; });
      (void)r->read_metadata();
      (void)r->read_attachments();
    }
    (void)check_bytes(f, "g");
  }
}

TEST(Reader, RejectsNonMcapInputClearly) {
  auto r = Reader::open_buffer({'h', 'e', 'l', 'l', 'o'}, "x.txt");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), "x.txt: byte 0: not an MCAP file (no MCAP magic)");
  auto m = Reader::open("/nonexistent/file.mcap");
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status().code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace semexp::mcap
