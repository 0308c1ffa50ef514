#include "log/protobuf_schema.hpp"

#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "log/foxglove_messages.hpp"
#include "semexp/segmentation.pb.h"

namespace semexp::log {
namespace {
namespace pb = google::protobuf;

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

std::vector<std::string> file_names(const std::string& set_bytes) {
  pb::FileDescriptorSet set;
  EXPECT_TRUE(set.ParseFromString(set_bytes));
  std::vector<std::string> names;
  for (const auto& f : set.file()) names.push_back(f.name());
  return names;
}

TEST(LogFileDescriptorSet, HoldsTheFileAndAllImportsDependenciesFirst) {
  const auto names = file_names(file_descriptor_set(*foxglove::SceneUpdate::descriptor()));
  // SceneUpdate imports SceneEntity (which imports nine primitives, KeyValuePair, Duration,
  // Timestamp), SceneEntityDeletion; primitives import Pose, Color, Vector3, Point3, Quaternion.
  for (const char* expected :
       {"foxglove/SceneUpdate.proto", "foxglove/SceneEntity.proto",
        "foxglove/SceneEntityDeletion.proto", "foxglove/LinePrimitive.proto",
        "foxglove/CubePrimitive.proto", "foxglove/ModelPrimitive.proto", "foxglove/Pose.proto",
        "foxglove/Quaternion.proto", "google/protobuf/timestamp.proto",
        "google/protobuf/duration.proto"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  EXPECT_EQ(names.back(), "foxglove/SceneUpdate.proto");
  // Each file once, every import before the file that imports it.
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(file_descriptor_set(*foxglove::SceneUpdate::descriptor())));
  for (int i = 0; i < set.file_size(); ++i) {
    for (const auto& dep : set.file(i).dependency()) {
      const auto at = std::find(names.begin(), names.end(), dep);
      ASSERT_NE(at, names.end()) << dep;
      EXPECT_LT(at - names.begin(), i) << dep << " after " << set.file(i).name();
    }
    EXPECT_EQ(std::count(names.begin(), names.end(), names[i]), 1) << names[i];
  }
}

TEST(LogFileDescriptorSet, IsDeterministic) {
  EXPECT_EQ(file_descriptor_set(*semexp::Segmentation::descriptor()),
            file_descriptor_set(*semexp::Segmentation::descriptor()));
  const auto names = file_names(file_descriptor_set(*semexp::Segmentation::descriptor()));
  EXPECT_EQ(names,
            (std::vector<std::string>{"google/protobuf/timestamp.proto", "semexp/geometry.proto",
                                      "semexp/segmentation.proto"}));
}

TEST(LogDynamicSchema, DecodesWhatTheGeneratedClassEncodes) {
  const std::vector<uint8_t> pixels = {1, 2, 3, 4, 5, 6};
  const foxglove::RawImage image =
      make_raw_image(1234567890123ull, "camera", 2, 1, "rgb8", 6, pixels);
  const std::string bytes = image.SerializeAsString();
  const std::string set = file_descriptor_set(*foxglove::RawImage::descriptor());
  auto schema = DynamicSchema::build("foxglove.RawImage", as_bytes(set));
  ASSERT_TRUE(schema.is_ok()) << schema.status().message();
  EXPECT_EQ((*schema)->descriptor().full_name(), "foxglove.RawImage");
  EXPECT_EQ((*schema)->descriptor().FindFieldByName("frame_id")->number(), 7);
  auto message = (*schema)->parse(as_bytes(bytes));
  ASSERT_TRUE(message.is_ok()) << message.status().message();
  EXPECT_EQ((*message)->SerializeAsString(), bytes);
  // And back into the generated class.
  foxglove::RawImage back;
  ASSERT_TRUE(back.ParseFromString((*message)->SerializeAsString()));
  EXPECT_TRUE(pb::util::MessageDifferencer::Equals(back, image));
}

TEST(LogDynamicSchema, FillsInMissingWellKnownImports) {
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(file_descriptor_set(*foxglove::RawImage::descriptor())));
  pb::FileDescriptorSet without_timestamp;
  for (const auto& f : set.file()) {
    if (f.name() != "google/protobuf/timestamp.proto") *without_timestamp.add_file() = f;
  }
  ASSERT_EQ(without_timestamp.file_size(), set.file_size() - 1);
  auto schema =
      DynamicSchema::build("foxglove.RawImage", as_bytes(without_timestamp.SerializeAsString()));
  ASSERT_TRUE(schema.is_ok()) << schema.status().message();
}

TEST(LogDynamicSchema, RejectsBadSets) {
  const std::string set = file_descriptor_set(*foxglove::RawImage::descriptor());
  auto wrong_name = DynamicSchema::build("foxglove.NoSuchThing", as_bytes(set));
  ASSERT_FALSE(wrong_name.is_ok());
  EXPECT_NE(wrong_name.status().message().find("foxglove.NoSuchThing"), std::string::npos);

  const std::string garbage = "\xff\xff\xff\xff not a descriptor set";
  EXPECT_FALSE(DynamicSchema::build("foxglove.RawImage", as_bytes(garbage)).is_ok());

  // A missing import that is not a well-known type cannot be filled in.
  pb::FileDescriptorSet full;
  ASSERT_TRUE(full.ParseFromString(file_descriptor_set(*foxglove::SceneUpdate::descriptor())));
  pb::FileDescriptorSet partial;
  for (const auto& f : full.file()) {
    if (f.name() != "foxglove/Pose.proto") *partial.add_file() = f;
  }
  auto missing =
      DynamicSchema::build("foxglove.SceneUpdate", as_bytes(partial.SerializeAsString()));
  ASSERT_FALSE(missing.is_ok());
  EXPECT_EQ(missing.status().code(), ErrorCode::kBadInput);

  // The same file twice with different content.
  pb::FileDescriptorSet twice = full;
  auto* copy = twice.add_file();
  *copy = full.file(0);
  copy->add_message_type()->set_name("Extra");
  EXPECT_FALSE(
      DynamicSchema::build("foxglove.SceneUpdate", as_bytes(twice.SerializeAsString())).is_ok());
}

TEST(LogDynamicSchema, RejectsBytesThatAreNotTheType) {
  const std::string set = file_descriptor_set(*foxglove::RawImage::descriptor());
  auto schema = DynamicSchema::build("foxglove.RawImage", as_bytes(set));
  ASSERT_TRUE(schema.is_ok());
  const std::string truncated = std::string("\x2a\x10", 2) + "short";  // field 5, 16 bytes
  EXPECT_FALSE((*schema)->parse(as_bytes(truncated)).is_ok());
}

}  // namespace
}  // namespace semexp::log
