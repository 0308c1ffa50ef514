// Logs are untrusted: seeded mutations of the fixture's bytes, schemas and messages must give
// errors, never crashes (this test matters most under the sanitizer build).
#include <gtest/gtest.h>

#include <random>

#include "log/log_reader.hpp"
#include "log/message_json.hpp"
#include "log/protobuf_schema.hpp"
#include "tests/log/fixture_log.hpp"
#include "tests/log/test_util.hpp"

namespace semexp::log {
namespace {

struct Sample {
  mcap::Schema schema;
  mcap::Channel channel;
  std::vector<uint8_t> data;
};

std::vector<Sample> fixture_samples() {
  std::vector<Sample> out;
  auto reader = mcap::Reader::open(testing::kFixtureV1Path);
  EXPECT_TRUE(reader.is_ok());
  if (!reader.is_ok()) return out;
  EXPECT_TRUE(reader->read_messages({}, [&](const mcap::MessageView& v) {
    out.push_back({*v.schema, *v.channel, {v.data.begin(), v.data.end()}});
    return true;
  }));
  return out;
}

void mutate(std::vector<uint8_t>& bytes, std::mt19937_64& rng) {
  if (bytes.empty()) return;
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const size_t at = rng() % bytes.size();
    switch (rng() % 3) {
      case 0:
        bytes[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        bytes[at] = static_cast<uint8_t>(rng());
        break;
      default:
        bytes.resize(at);  // truncate
        if (bytes.empty()) return;
    }
  }
}

TEST(LogRobustness, MutatedSchemasAndMessagesDecodeOrFailCleanly) {
  silence_protobuf_logging();  // protobuf reports each invalid UTF-8 string on stderr
  const auto samples = fixture_samples();
  ASSERT_EQ(samples.size(), 31u);
  std::mt19937_64 rng(7);
  int failures = 0, decoded = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Sample s = samples[rng() % samples.size()];
    const bool mutate_schema = rng() % 2 == 0;
    mutate(mutate_schema ? s.schema.data : s.data, rng);
    MessageJsonDecoder decoder;
    EncodedMessage m{
        s.schema.id, s.schema.name, s.schema.encoding, s.schema.data, s.channel.message_encoding,
        s.data};
    auto r = decoder.to_json(m);
    r.is_ok() ? ++decoded : ++failures;
  }
  // Both outcomes occur: the test exercises the error paths and the decode paths.
  EXPECT_GT(failures, 10);
  EXPECT_GT(decoded, 10);
}

TEST(LogRobustness, MutatedFilesOpenReadAndDecodeOrFailCleanly) {
  silence_protobuf_logging();
  const auto original = testing::read_bytes(testing::kFixtureV1Path);
  std::mt19937_64 rng(11);
  int opened = 0;
  for (int trial = 0; trial < 60; ++trial) {
    auto bytes = original;
    mutate(bytes, rng);
    auto reader = mcap::Reader::open_buffer(std::move(bytes), "mutated.mcap");
    if (!reader.is_ok()) continue;
    ++opened;
    auto log = LogReader::from_mcap(std::move(reader.value()));
    if (!log.is_ok()) continue;
    MessageJsonDecoder decoder;
    (void)log->read({}, [&](const mcap::MessageView& v) {
      (void)decoder.to_json(v);
      return true;
    });
  }
  EXPECT_GT(opened, 0);
}

}  // namespace
}  // namespace semexp::log
