#include "log/version.hpp"

#include <gtest/gtest.h>

namespace semexp::log {
namespace {

TEST(LogVersion, ProfileNamesTheMajorVersion) {
  EXPECT_EQ(profile_for(kFormatVersion), "semexp/1");
  EXPECT_EQ(kFormatVersion.to_string(), "1.1");
  auto v1 = parse_profile("run.mcap", "semexp/1");
  ASSERT_TRUE(v1.is_ok());
  EXPECT_EQ(*v1, 1u);
  auto v0 = parse_profile("run.mcap", "semexp/0");
  ASSERT_TRUE(v0.is_ok());
  EXPECT_EQ(*v0, 0u);
}

TEST(LogVersion, RefusesNewerMajorsAndOtherProfiles) {
  auto v2 = parse_profile("run.mcap", "semexp/2");
  ASSERT_FALSE(v2.is_ok());
  EXPECT_EQ(v2.status().code(), ErrorCode::kUnsupported);
  EXPECT_EQ(v2.status().message(),
            "run.mcap: log format semexp/2 is newer than this semexp reads (up to semexp/1); "
            "upgrade semexp");
  EXPECT_EQ(parse_profile("run.mcap", "semexp/12").status().code(), ErrorCode::kUnsupported);
  for (const char* bad : {"", "ros2", "semexp", "semexp/", "semexp/x", "semexp/1.0", "semexp/-1",
                          "SEMEXP/1", "semexp/99999999999"}) {
    auto r = parse_profile("run.mcap", bad);
    ASSERT_FALSE(r.is_ok()) << bad;
    EXPECT_EQ(r.status().code(), ErrorCode::kBadInput) << bad;
    EXPECT_NE(r.status().message().find("not a semexp log"), std::string::npos) << bad;
  }
}

TEST(LogVersion, ParsesFullVersions) {
  auto v = parse_format_version("1.0");
  ASSERT_TRUE(v.is_ok());
  EXPECT_EQ(*v, (FormatVersion{1, 0}));
  auto w = parse_format_version("3.12");
  ASSERT_TRUE(w.is_ok());
  EXPECT_EQ(*w, (FormatVersion{3, 12}));
  for (const char* bad : {"", "1", "1.", ".0", "1.0.0", "a.b", "1.-1", " 1.0"}) {
    EXPECT_FALSE(parse_format_version(bad).is_ok()) << bad;
  }
  EXPECT_FALSE(writer_version().empty());
  EXPECT_NE(build_description().find(' '), std::string::npos);
}

}  // namespace
}  // namespace semexp::log
