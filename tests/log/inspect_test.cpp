#include "log/inspect.hpp"

#include <gtest/gtest.h>

#include "tests/log/fixture_log.hpp"

namespace semexp::log {
namespace {

TEST(LogInspect, SummarisesTheFixture) {
  auto reader = mcap::Reader::open(testing::kFixtureV1Path);
  ASSERT_TRUE(reader.is_ok());
  auto s = summarize(*reader, testing::kFixtureV1Path, true);
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ(s->profile, "semexp/1");
  EXPECT_EQ(s->format_version.value_or(""), "1.0");
  EXPECT_EQ(s->writer_version.value_or(""), "0.1.0");
  EXPECT_EQ(s->message_count, 31u);
  EXPECT_TRUE(s->counts_from_statistics);
  EXPECT_EQ(s->start_ns, 1'000'000'000u);
  EXPECT_EQ(s->end_ns, 1'200'000'002u);
  uint64_t sum = 0;
  for (const auto& c : s->channels) {
    sum += c.message_count;
    EXPECT_EQ(c.schema_encoding, "protobuf");
  }
  EXPECT_EQ(sum, 31u);
  EXPECT_EQ(s->chunks_by_compression.at("zstd"), s->chunk_count);
  EXPECT_GT(s->compression_ratio, 1.0);
  EXPECT_EQ(s->metadata_count, 2u);
  EXPECT_TRUE(s->crc_ok);
  EXPECT_TRUE(s->problems.empty());
  EXPECT_TRUE(s->warnings.empty());
}

TEST(LogInspect, ErrorLinesNameFileAndByte) {
  EXPECT_EQ(input_error("dir/run.mcap", Status(ErrorCode::kBadInput, "run.mcap: byte 12: bad")),
            "dir/run.mcap: byte 12: bad");
  EXPECT_EQ(input_error("run.mcap", Status(ErrorCode::kBadInput, "run.mcap: byte 3: x")),
            "run.mcap: byte 3: x");
  EXPECT_EQ(input_error("a/b.mcap", Status(ErrorCode::kNotFound, "cannot open")),
            "a/b.mcap: byte 0: cannot open");
  EXPECT_EQ(input_error("a/b.mcap", Status(ErrorCode::kBadInput, "a/b.mcap: no magic")),
            "a/b.mcap: byte 0: no magic");
  EXPECT_EQ(primary_warning({"f: byte 0: no footer", "f: byte 77: chunk cut"}),
            "f: byte 77: chunk cut");
  EXPECT_EQ(primary_warning({"f: byte 0: no footer"}), "f: byte 0: no footer");
  EXPECT_EQ(primary_warning({}), "");
}

}  // namespace
}  // namespace semexp::log
