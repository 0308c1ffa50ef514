#include "log/log_writer.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <set>

#include "foxglove/PoseInFrame.pb.h"
#include "log/foxglove_messages.hpp"
#include "log/log_reader.hpp"
#include "log/topics.hpp"
#include "semexp/planner.pb.h"
#include "tests/log/fixture_log.hpp"
#include "tests/log/test_util.hpp"

namespace semexp::log {
namespace {
namespace pb = google::protobuf;
using testing::fixture_v1_messages;
using testing::temp_path;

// Decodes a view into a fresh message of the type its schema names (generated classes).
std::unique_ptr<pb::Message> decode_generated(const mcap::MessageView& v) {
  const pb::Descriptor* d =
      pb::DescriptorPool::generated_pool()->FindMessageTypeByName(v.schema->name);
  if (d == nullptr) return nullptr;
  std::unique_ptr<pb::Message> m(pb::MessageFactory::generated_factory()->GetPrototype(d)->New());
  if (!m->ParseFromArray(v.data.data(), static_cast<int>(v.data.size()))) return nullptr;
  return m;
}

class LogRoundTrip : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(LogRoundTrip, EveryMessageTypeComesBackEqual) {
  const std::string path = temp_path("run.mcap");
  LogWriterOptions options;
  options.compression = GetParam();
  options.chunk_size = 1024;
  options.flush_interval_ns = 0;
  RunHeader header = testing::fixture_v1_header();
  const auto messages = fixture_v1_messages();
  {
    auto writer = LogWriter::open(path, options, header);
    ASSERT_TRUE(writer.is_ok()) << writer.status().message();
    for (const auto& m : messages) {
      ASSERT_TRUE((*writer)->write(m.topic, m.log_time_ns, *m.message)) << m.topic;
    }
    EXPECT_EQ((*writer)->message_count(kTopicTf), 4u);
    EXPECT_EQ((*writer)->message_count("/nothing"), 0u);
    ASSERT_TRUE((*writer)->close());
    EXPECT_TRUE((*writer)->close());  // idempotent
    EXPECT_FALSE((*writer)->write(kTopicTf, 1, *messages[0].message));
  }
  auto reader = LogReader::open(path);
  ASSERT_TRUE(reader.is_ok()) << reader.status().message();
  EXPECT_EQ(reader->profile(), "semexp/1");
  EXPECT_EQ(reader->format_version(), kFormatVersion);
  EXPECT_EQ(reader->run_info().seed(), 42u);
  EXPECT_EQ(reader->run_info().config_yaml(), header.config_yaml);
  EXPECT_EQ(reader->run_info().scene_sha256(), header.scene_sha256);
  EXPECT_EQ(reader->writer_version(), "0.1.0");
  EXPECT_EQ(reader->build(), "fixture generator");

  std::set<std::string> topics;
  for (const auto& m : messages) topics.insert(m.topic);
  EXPECT_EQ(reader->topics(), std::vector<std::string>(topics.begin(), topics.end()));

  size_t i = 0;
  std::map<std::string, uint32_t> next_sequence;
  Status st = reader->read({}, [&](const mcap::MessageView& v) {
    EXPECT_LT(i, messages.size());
    if (i >= messages.size()) return false;
    const auto& expected = messages[i++];
    EXPECT_EQ(v.channel->topic, expected.topic);
    EXPECT_EQ(v.log_time, expected.log_time_ns);
    EXPECT_EQ(v.publish_time, expected.log_time_ns);
    EXPECT_EQ(v.sequence, next_sequence[expected.topic]++) << expected.topic;
    EXPECT_EQ(v.schema->name, expected.message->GetDescriptor()->full_name());
    EXPECT_EQ(v.schema->encoding, "protobuf");
    EXPECT_EQ(v.channel->message_encoding, "protobuf");
    auto decoded = decode_generated(v);
    EXPECT_TRUE(decoded != nullptr);
    if (decoded) {
      EXPECT_TRUE(pb::util::MessageDifferencer::Equals(*decoded, *expected.message))
          << expected.topic << "\n"
          << decoded->DebugString() << "\nvs\n"
          << expected.message->DebugString();
    }
    return true;
  });
  ASSERT_TRUE(st) << st.message();
  EXPECT_EQ(i, messages.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, LogRoundTrip,
                         ::testing::Values(mcap::Compression::kNone, mcap::Compression::kZstd,
                                           mcap::Compression::kLz4));

TEST(LogWriter, SchemaIsAFileDescriptorSetSharedByTopicsOfOneType) {
  const std::string path = temp_path("run.mcap");
  {
    auto writer = LogWriter::open(path, {}, {});
    ASSERT_TRUE(writer.is_ok());
    const auto pose = make_pose_in_frame(1, "world", {1, 2, 3}, {});
    ASSERT_TRUE((*writer)->write("/a", 1, pose));
    ASSERT_TRUE((*writer)->write("/b", 2, pose));
    semexp::Plan plan;
    auto wrong = (*writer)->write("/a", 3, plan);
    ASSERT_FALSE(wrong);
    EXPECT_EQ(wrong.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(wrong.message().find("foxglove.PoseInFrame"), std::string::npos);
  }
  auto reader = mcap::Reader::open(path);
  ASSERT_TRUE(reader.is_ok());
  ASSERT_EQ(reader->schemas().size(), 1u);
  const auto& schema = reader->schemas().begin()->second;
  EXPECT_EQ(schema.name, "foxglove.PoseInFrame");
  EXPECT_EQ(schema.encoding, "protobuf");
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromArray(schema.data.data(), static_cast<int>(schema.data.size())));
  EXPECT_EQ(set.file(set.file_size() - 1).name(), "foxglove/PoseInFrame.proto");
  EXPECT_EQ(reader->channels().size(), 2u);
  EXPECT_EQ(reader->profile(), "semexp/1");
}

TEST(LogWriter, SameCallsGiveTheSameBytes) {
  const auto write = [](const std::string& path) {
    auto writer =
        LogWriter::open(path, testing::fixture_v1_options(), testing::fixture_v1_header());
    ASSERT_TRUE(writer.is_ok());
    for (const auto& m : fixture_v1_messages())
      ASSERT_TRUE((*writer)->write(m.topic, m.log_time_ns, *m.message));
    ASSERT_TRUE((*writer)->close());
  };
  const std::string a = temp_path("a.mcap"), b = temp_path("b.mcap");
  write(a);
  write(b);
  EXPECT_EQ(testing::read_bytes(a), testing::read_bytes(b));
  EXPECT_GT(testing::read_bytes(a).size(), 1000u);
}

TEST(LogWriter, MetadataAndAttachments) {
  const std::string path = temp_path("run.mcap");
  {
    auto writer = LogWriter::open(path, {}, {});
    ASSERT_TRUE(writer.is_ok());
    ASSERT_TRUE((*writer)->write_metadata("extra", {{"k", "v"}}));
    const std::vector<uint8_t> bytes = {1, 2, 3};
    ASSERT_TRUE((*writer)->write_attachment("scene.ply", "application/octet-stream", 7, bytes));
    ASSERT_TRUE((*writer)->flush());
  }
  auto reader = mcap::Reader::open(path);
  ASSERT_TRUE(reader.is_ok());
  auto metadata = reader->read_metadata();
  ASSERT_TRUE(metadata.is_ok());
  std::vector<std::string> names;
  for (const auto& m : *metadata) names.push_back(m.name);
  EXPECT_EQ(names, (std::vector<std::string>{"semexp.version", "semexp.run", "extra"}));
  EXPECT_EQ((*metadata)[0].metadata.at("format_version"), kFormatVersion.to_string());
  auto attachments = reader->read_attachments();
  ASSERT_TRUE(attachments.is_ok());
  ASSERT_EQ(attachments->size(), 1u);
  EXPECT_EQ((*attachments)[0].name, "scene.ply");
  EXPECT_EQ((*attachments)[0].data, (std::vector<uint8_t>{1, 2, 3}));
}

TEST(LogWriter, RejectsBadOptionsAndPaths) {
  LogWriterOptions bad;
  bad.chunk_size = 0;
  auto r = LogWriter::open(temp_path("x.mcap"), bad, {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("chunk_size"), std::string::npos);
  EXPECT_FALSE(LogWriter::open("/nonexistent-dir/x/run.mcap", {}, {}).is_ok());
}

}  // namespace
}  // namespace semexp::log
