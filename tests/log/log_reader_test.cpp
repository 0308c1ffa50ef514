#include "log/log_reader.hpp"

#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>

#include "foxglove/RawImage.pb.h"
#include "log/mask_rle.hpp"
#include "log/mcap/writer.hpp"
#include "log/protobuf_schema.hpp"
#include "log/topics.hpp"
#include "semexp/map_delta.pb.h"
#include "semexp/planner.pb.h"
#include "semexp/segmentation.pb.h"
#include "tests/log/fixture_log.hpp"
#include "tests/log/test_util.hpp"

namespace semexp::log {
namespace {
namespace pb = google::protobuf;
using testing::temp_path;

// A log in the future (or past) format written with the MCAP writer directly.
void write_with_profile(const std::string& path, const std::string& profile,
                        std::map<std::string, std::string> version_metadata = {}) {
  mcap::WriterOptions o;
  o.profile = profile;
  auto w = mcap::Writer::open(path, o);
  ASSERT_TRUE(w.is_ok()) << w.status().message();
  if (!version_metadata.empty()) {
    ASSERT_TRUE((*w)->write_metadata("semexp.version", version_metadata));
  }
  const std::string set = file_descriptor_set(*foxglove::RawImage::descriptor());
  auto schema = (*w)->add_schema("foxglove.RawImage", "protobuf",
                                 std::vector<uint8_t>(set.begin(), set.end()));
  ASSERT_TRUE(schema.is_ok());
  auto channel = (*w)->add_channel(*schema, "/camera/rgb", "protobuf");
  ASSERT_TRUE(channel.is_ok());
  foxglove::RawImage image;
  image.set_width(1);
  const std::string bytes = image.SerializeAsString();
  ASSERT_TRUE((*w)->write_message(*channel, 0, 5, 5,
                                  {reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()}));
  ASSERT_TRUE((*w)->close());
}

TEST(LogReader, RefusesANewerMajorVersionSayingSo) {
  const std::string path = temp_path("run.mcap");
  write_with_profile(path, "semexp/2", {{"format_version", "2.0"}});
  auto r = LogReader::open(path);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  // The reader names the file as it was given.
  EXPECT_EQ(r.status().message(),
            path +
                ": log format semexp/2 is newer than this semexp reads (up to semexp/1); "
                "upgrade semexp");
}

TEST(LogReader, ReadsOlderVersionsAndRefusesOtherProfiles) {
  const std::string old_path = temp_path("old.mcap");
  write_with_profile(old_path, "semexp/0");
  auto old = LogReader::open(old_path);
  ASSERT_TRUE(old.is_ok()) << old.status().message();
  EXPECT_EQ(old->format_version(), (FormatVersion{0, 0}));

  const std::string other = temp_path("other.mcap");
  write_with_profile(other, "ros2");
  auto r = LogReader::open(other);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(r.status().message().find("not a semexp log"), std::string::npos);

  const std::string mismatch = temp_path("mismatch.mcap");
  write_with_profile(mismatch, "semexp/1", {{"format_version", "3.1"}});
  EXPECT_FALSE(LogReader::open(mismatch).is_ok());

  EXPECT_EQ(LogReader::open(temp_path("missing.mcap")).status().code() == ErrorCode::kOk, false);
}

TEST(LogReader, DecodeChecksTheSchema) {
  auto reader = LogReader::open(testing::kFixtureV1Path);
  ASSERT_TRUE(reader.is_ok()) << reader.status().message();
  int checked = 0;
  ASSERT_TRUE(reader->read({{std::string(kTopicCameraRgb)}}, [&](const mcap::MessageView& v) {
    EXPECT_TRUE(reader->decode<foxglove::RawImage>(v).is_ok());
    auto wrong = reader->decode<semexp::Segmentation>(v);
    EXPECT_FALSE(wrong.is_ok());
    EXPECT_EQ(wrong.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(wrong.status().message().find("schema foxglove.RawImage is not semexp.Segmentation"),
              std::string::npos)
        << wrong.status().message();
    ++checked;
    return true;
  }));
  EXPECT_EQ(checked, 2);
}

TEST(LogReader, FiltersByTopicAndTime) {
  auto reader = LogReader::open(testing::kFixtureV1Path);
  ASSERT_TRUE(reader.is_ok());
  std::vector<uint64_t> times;
  ReadFilter filter;
  filter.topics = {std::string(kTopicTf), std::string(kTopicPlan)};
  filter.start_ns = 1'050'000'000;
  filter.end_ns = 1'200'000'001;
  ASSERT_TRUE(reader->read(filter, [&](const mcap::MessageView& v) {
    times.push_back(v.log_time);
    EXPECT_TRUE(v.channel->topic == kTopicTf || v.channel->topic == kTopicPlan);
    return true;
  }));
  EXPECT_EQ(times, (std::vector<uint64_t>{1'100'000'000, 1'100'000'000, 1'200'000'000}));
}

// --- The committed v1 fixture -------------------------------------------------------------

std::unique_ptr<pb::Message> decode_generated(const mcap::MessageView& v) {
  const pb::Descriptor* d =
      pb::DescriptorPool::generated_pool()->FindMessageTypeByName(v.schema->name);
  if (d == nullptr) return nullptr;
  std::unique_ptr<pb::Message> m(pb::MessageFactory::generated_factory()->GetPrototype(d)->New());
  if (!m->ParseFromArray(v.data.data(), static_cast<int>(v.data.size()))) return nullptr;
  return m;
}

TEST(LogFixtureV1, CommittedFileDecodesToTheExpectedValues) {
  auto reader = LogReader::open(testing::kFixtureV1Path);
  ASSERT_TRUE(reader.is_ok()) << reader.status().message();
  EXPECT_EQ(reader->profile(), "semexp/1");
  EXPECT_EQ(reader->format_version(), (FormatVersion{1, 0}));
  EXPECT_EQ(reader->writer_version(), "0.1.0");
  EXPECT_EQ(reader->run_info().seed(), 42u);
  EXPECT_EQ(reader->run_info().method(), "semantic");
  EXPECT_EQ(reader->run_info().scene_name(), "aws_small_house");
  EXPECT_EQ(reader->run_info().source(), "sim");
  EXPECT_GT(reader->mcap().chunk_indexes().size(), 1u);

  // Hand-written expectations of the frozen content.
  std::map<std::string, int> counts;
  bool saw_segmentation = false, saw_plan = false, saw_delta = false;
  ASSERT_TRUE(reader->read({}, [&](const mcap::MessageView& v) {
    ++counts[v.channel->topic];
    if (v.channel->topic == kTopicSegmentation && !saw_segmentation) {
      saw_segmentation = true;
      auto seg = reader->decode<semexp::Segmentation>(v);
      EXPECT_TRUE(seg.is_ok());
      EXPECT_EQ(seg->frame_index(), 0u);
      EXPECT_EQ(seg->width(), 8u);
      EXPECT_EQ(seg->height(), 6u);
      EXPECT_EQ(seg->instances_size(), 2);
      EXPECT_EQ(seg->instances(0).class_name(), "chair");
      EXPECT_FLOAT_EQ(seg->instances(0).confidence(), 0.9f);
      auto mask = decode_mask_rle(seg->instances(0).mask_rle(), 8, 6);
      EXPECT_TRUE(mask.is_ok());
      std::vector<uint8_t> expected(48, 0);
      for (int y = 1; y < 4; ++y) expected[y * 8 + 1] = expected[y * 8 + 2] = 1;
      EXPECT_EQ(*mask, expected);
      EXPECT_EQ(seg->instances(0).area(), 6u);
      EXPECT_EQ(seg->instances(0).box().x1(), 3u);
    }
    if (v.channel->topic == kTopicPlan) {
      saw_plan = true;
      auto plan = reader->decode<semexp::Plan>(v);
      EXPECT_TRUE(plan.is_ok());
      EXPECT_EQ(plan->chosen_index(), 1);
      EXPECT_EQ(plan->path_size(), 4);
      EXPECT_DOUBLE_EQ(plan->path(3).x(), 2.0);
      EXPECT_EQ(plan->stats().ompl_iterations(), 500u);
      EXPECT_EQ(plan->status(), "ok");
    }
    if (v.channel->topic == kTopicBackgroundDelta && !saw_delta) {
      saw_delta = true;
      auto d = reader->decode<semexp::MapDelta>(v);
      EXPECT_TRUE(d.is_ok());
      EXPECT_EQ(d->digest(), 0x9e3779b97f4a7c15ull);
      EXPECT_EQ(d->kind(), semexp::MapDelta::KIND_BACKGROUND);
      EXPECT_EQ(d->payload(), std::string("\x01\x02\x03\x04", 4));
    }
    return true;
  }));
  EXPECT_TRUE(saw_segmentation && saw_plan && saw_delta);
  const std::map<std::string, int> expected_counts = {
      {"/camera/calibration", 1},   {"/camera/depth", 2},      {"/camera/rgb", 2},
      {"/map/background/delta", 2}, {"/map/objects/delta", 4}, {"/mav/pose", 2},
      {"/objects/boxes", 2},        {"/pipeline/events", 3},   {"/planner/candidates", 1},
      {"/planner/gain_images", 1},  {"/planner/path", 1},      {"/planner/plan", 1},
      {"/run/events", 3},           {"/segmentation", 2},      {"/tf", 4}};
  EXPECT_EQ(counts, expected_counts);
}

TEST(LogFixtureV1, CommittedMessagesEqualTheGeneratorsAndRegenerateOnlyWhenAsked) {
  const auto expected = testing::fixture_v1_messages();
  const auto compare = [&](const std::string& path) {
    auto reader = LogReader::open(path);
    ASSERT_TRUE(reader.is_ok()) << reader.status().message();
    size_t i = 0;
    ASSERT_TRUE(reader->read({}, [&](const mcap::MessageView& v) {
      EXPECT_LT(i, expected.size());
      if (i >= expected.size()) return false;
      const auto& e = expected[i++];
      EXPECT_EQ(v.channel->topic, e.topic);
      EXPECT_EQ(v.log_time, e.log_time_ns);
      const std::string bytes(reinterpret_cast<const char*>(v.data.data()), v.data.size());
      auto decoded = decode_generated(v);
      EXPECT_TRUE(decoded && pb::util::MessageDifferencer::Equals(*decoded, *e.message))
          << path << ": " << e.topic << " at " << e.log_time_ns;
      return true;
    }));
    EXPECT_EQ(i, expected.size()) << path;
  };
  if (std::getenv("SEMEXP_REGENERATE_FIXTURES") != nullptr) {
    std::filesystem::create_directories(
        std::filesystem::path(testing::kFixtureV1Path).parent_path());
    ASSERT_TRUE(testing::write_fixture_v1(testing::kFixtureV1Path));
  }
  compare(testing::kFixtureV1Path);
  // Today's writer still writes format 1 this way.
  const std::string fresh = temp_path("fresh.mcap");
  ASSERT_TRUE(testing::write_fixture_v1(fresh));
  compare(fresh);
}

// Every field of every schema stored in the v1 fixture still exists in today's schema with the
// same number, type and label (today's may add fields): old logs keep their meaning.
TEST(LogFixtureV1, TodaysSchemasAreCompatibleWithTheFixtureSchemas) {
  auto reader = mcap::Reader::open(testing::kFixtureV1Path);
  ASSERT_TRUE(reader.is_ok());
  ASSERT_GE(reader->schemas().size(), 12u);
  int fields = 0;
  // Top-level and nested message types alike.
  std::function<void(const pb::DescriptorProto&, const std::string&)> check =
      [&](const pb::DescriptorProto& message, const std::string& name) {
        const pb::Descriptor* today =
            pb::DescriptorPool::generated_pool()->FindMessageTypeByName(name);
        ASSERT_NE(today, nullptr) << name;
        for (const auto& f : message.field()) {
          const pb::FieldDescriptor* t = today->FindFieldByName(f.name());
          ASSERT_NE(t, nullptr) << name << "." << f.name();
          EXPECT_EQ(t->number(), f.number()) << name << "." << f.name();
          EXPECT_EQ(static_cast<int>(t->type()), static_cast<int>(f.type()))
              << name << "." << f.name();
          EXPECT_EQ(t->is_repeated(), f.label() == pb::FieldDescriptorProto::LABEL_REPEATED)
              << name << "." << f.name();
          ++fields;
        }
        for (const auto& nested : message.nested_type()) check(nested, name + "." + nested.name());
      };
  for (const auto& [id, schema] : reader->schemas()) {
    pb::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromArray(schema.data.data(), static_cast<int>(schema.data.size())));
    for (const auto& file : set.file()) {
      for (const auto& message : file.message_type()) {
        check(message, file.package() + "." + message.name());
      }
    }
  }
  EXPECT_GT(fields, 100);
}

}  // namespace
}  // namespace semexp::log
