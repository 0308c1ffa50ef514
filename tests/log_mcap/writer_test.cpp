// Writer: chunk bounds by size and time, self-contained chunks, options, errors.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "log/mcap/mcap.hpp"
#include "tests/log_mcap/test_util.hpp"

namespace semexp::mcap {
namespace {

TEST(Writer, ClosesChunksBySize) {
  std::vector<uint8_t> file;
  WriterOptions o;
  o.chunk_size = 10'000;
  o.flush_interval_ns = 0;
  auto w = Writer::to_buffer(&file, o);
  auto ch = w->add_channel(0, "/x", "raw");
  std::vector<uint8_t> d(1000, 7);
  for (uint32_t i = 0; i < 100; ++i) ASSERT_TRUE(w->write_message(*ch, i, i, i, d));
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  // 1031-byte message records: a chunk closes once it holds >= 10000 bytes.
  for (const auto& ci : r->chunk_indexes()) {
    EXPECT_LT(ci.uncompressed_size, 10'000u + 1031u);
  }
  EXPECT_EQ(r->chunk_indexes().size(), 10u);
  EXPECT_EQ(r->statistics()->chunk_count, 10u);
}

TEST(Writer, ClosesChunksByTime) {
  std::vector<uint8_t> file;
  uint64_t fake_now = 0;
  WriterOptions o;
  o.flush_interval_ns = 1'000'000'000;
  o.now_ns = [&] { return fake_now; };
  auto w = Writer::to_buffer(&file, o);
  auto ch = w->add_channel(0, "/x", "raw");
  std::vector<uint8_t> d(10, 1);
  // A message every 0.3 s of (fake) steady clock: a chunk at least every second.
  for (uint32_t i = 0; i < 20; ++i) {
    ASSERT_TRUE(w->write_message(*ch, i, i, i, d));
    fake_now += 300'000'000;
  }
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  // The chunk opened at 0 s closes with the message written at 1.2 s: 5 messages per chunk.
  ASSERT_EQ(r->chunk_indexes().size(), 4u);
  for (const auto& ci : r->chunk_indexes()) {
    EXPECT_EQ(ci.message_end_time - ci.message_start_time, 4u);
  }
}

TEST(Writer, EveryChunkCarriesTheSchemaAndChannelItsMessagesNeed) {
  std::vector<uint8_t> file;
  WriterOptions o;
  o.chunk_size = 3000;
  o.flush_interval_ns = 0;
  auto w = Writer::to_buffer(&file, o);
  std::mt19937_64 rng(1);
  test::write_log(*w, rng, 100, 500);
  ASSERT_TRUE(w->close());
  RecordReader rr(file, "f", {.expand_chunks = true, .report_chunks = true});
  Record rec;
  std::set<uint16_t> schemas, channels;
  int chunks = 0;
  while (*rr.next(&rec)) {
    if (rec.opcode == static_cast<uint8_t>(Opcode::kChunk)) {
      schemas.clear();
      channels.clear();
      ++chunks;
    } else if (rec.in_chunk) {
      if (auto* s = std::get_if<Schema>(&rec.value)) schemas.insert(s->id);
      if (auto* c = std::get_if<Channel>(&rec.value)) {
        if (c->schema_id) {
          EXPECT_TRUE(schemas.count(c->schema_id));
        }
        channels.insert(c->id);
      }
      if (auto* m = std::get_if<Message>(&rec.value)) {
        EXPECT_TRUE(channels.count(m->channel_id));
      }
    }
  }
  EXPECT_GT(chunks, 5);
}

TEST(Writer, WithoutSummaryTheFooterSaysSo) {
  std::vector<uint8_t> file;
  WriterOptions o;
  o.statistics = o.repeat_channels = o.repeat_schemas = o.chunk_indexes = false;
  o.attachment_indexes = o.metadata_indexes = o.summary_offsets = false;
  o.crc_data = o.crc_chunks = o.crc_summary = false;
  auto w = Writer::to_buffer(&file, o);
  std::mt19937_64 rng(1);
  auto sent = test::write_log(*w, rng, 30, 100);
  ASSERT_TRUE(w->close());
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->footer());
  EXPECT_EQ(r->footer()->summary_start, 0u);
  EXPECT_EQ(r->footer()->summary_crc, 0u);
  EXPECT_FALSE(r->statistics());
  EXPECT_EQ(test::read_all(*r), test::time_ordered(sent));
  EXPECT_TRUE(check_bytes(file, "f").empty());
}

TEST(Writer, RejectsBadCallsWithoutDamagingTheFile) {
  std::vector<uint8_t> file;
  auto w = Writer::to_buffer(&file, {});
  std::vector<uint8_t> d{1};
  EXPECT_EQ(w->write_message(9, 0, 0, 0, d).code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(w->add_channel(5, "/x", "raw"));  // unknown schema
  EXPECT_FALSE(w->add_schema(Schema{0, "s", "e", {}}));
  ASSERT_TRUE(w->add_schema(Schema{4, "s", "e", {}}));
  EXPECT_TRUE(w->add_schema(Schema{4, "s", "e", {}}));  // same again: fine
  EXPECT_FALSE(w->add_schema(Schema{4, "s", "other", {}}));
  auto next = w->add_schema("t", "e", {});
  ASSERT_TRUE(next);
  EXPECT_EQ(*next, 5);
  ASSERT_TRUE(w->close());
  ASSERT_TRUE(w->close());  // idempotent
  EXPECT_FALSE(w->write_message(1, 0, 0, 0, d));
  auto r = Reader::open_buffer(file);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->schemas().size(), 2u);
  EXPECT_TRUE(check_bytes(file, "f").empty());
}

TEST(Writer, OpenFailsCleanlyOnAnUnwritablePath) {
  auto w = Writer::open("/nonexistent-dir/x.mcap", {});
  ASSERT_FALSE(w);
  EXPECT_EQ(w.status().code(), ErrorCode::kIo);
  EXPECT_NE(w.status().message().find("/nonexistent-dir/x.mcap"), std::string::npos);
}

TEST(Writer, FlushMakesEverythingReadableBeforeClose) {
  const std::string path = test::temp_path("flush.mcap");
  auto w = Writer::open(path, {});
  ASSERT_TRUE(w);
  std::mt19937_64 rng(2);
  auto sent = test::write_log(**w, rng, 50, 300);
  ASSERT_TRUE((*w)->flush());
  auto r = Reader::open(path);  // no footer yet: linear scan
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_FALSE(r->indexed());
  EXPECT_EQ(test::read_all(*r), test::time_ordered(sent));
  ASSERT_TRUE((*w)->close());
  auto r2 = Reader::open(path);
  ASSERT_TRUE(r2);
  EXPECT_TRUE(r2->indexed());
  EXPECT_TRUE(r2->warnings().empty());
}

}  // namespace
}  // namespace semexp::mcap
