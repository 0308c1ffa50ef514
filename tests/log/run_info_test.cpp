#include "log/run_info.hpp"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

namespace semexp::log {
namespace {
namespace pb = google::protobuf;

TEST(LogRunInfo, MetadataHasOneKeyPerFieldAndRoundTrips) {
  RunHeader h;
  h.writer_version = "9.9.9";
  h.build = "test build";
  h.config_yaml = "a: 1\nb: [2, 3]\n";
  h.seed = 18446744073709551615ull;
  h.method = "classic";
  h.scene_name = "house";
  h.scene_sha256 = "ab";
  h.source = "tum:loop";
  const auto m = run_metadata(h);
  const pb::Descriptor* d = semexp::RunInfo::descriptor();
  ASSERT_EQ(m.size(), static_cast<size_t>(d->field_count()));
  for (int i = 0; i < d->field_count(); ++i) {
    EXPECT_EQ(m.count(d->field(i)->name()), 1u) << d->field(i)->name();
    // The metadata form supports only these field kinds.
    EXPECT_TRUE(d->field(i)->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING ||
                d->field(i)->cpp_type() == pb::FieldDescriptor::CPPTYPE_UINT64);
  }
  EXPECT_EQ(m.at("seed"), "18446744073709551615");
  EXPECT_EQ(m.at("format_version"), kFormatVersion.to_string());
  auto back = parse_run_metadata(m);
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(back->seed(), h.seed);
  EXPECT_EQ(back->config_yaml(), h.config_yaml);
  EXPECT_EQ(back->source(), "tum:loop");
  EXPECT_EQ(back->SerializeAsString(), to_run_info(h).SerializeAsString());
}

TEST(LogRunInfo, IgnoresUnknownKeysRejectsBadNumbers) {
  auto r = parse_run_metadata({{"seed", "7"}, {"added_in_1_1", "x"}});
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->seed(), 7u);
  for (const char* bad : {"", "-1", "12a", "18446744073709551616", " 1"}) {
    auto e = parse_run_metadata({{"seed", bad}});
    ASSERT_FALSE(e.is_ok()) << bad;
    EXPECT_NE(e.status().message().find("seed"), std::string::npos);
  }
}

}  // namespace
}  // namespace semexp::log
