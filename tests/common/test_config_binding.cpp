#include "common/config_binding.hpp"

#include <gtest/gtest.h>

namespace semexp::config {
namespace {

struct Inner {
  float resolution = 0.04f;
  std::vector<std::string> classes = {"chair"};
};
template <class V>
void describe(V& v, Inner& c) {
  v.field("resolution", c.resolution);
  v.field("classes", c.classes);
}

struct Outer {
  int n = 20;
  uint64_t seed = 1;
  bool noise = true;
  double p_fr = 0.5;
  Eigen::Vector3f start{1, 2, 3};
  std::map<std::string, float> per_class = {{"chair", 0.02f}};
  Eigen::AlignedBox3f box;  // empty: unset
  Inner inner;
};
template <class V>
void describe(V& v, Outer& c) {
  v.field("n", c.n);
  v.field("seed", c.seed);
  v.field("noise", c.noise);
  v.field("p_fr", c.p_fr);
  v.field("start", c.start);
  v.field("per_class", c.per_class);
  v.field("box", c.box);
  v.section("inner", c.inner);
}

TEST(ConfigBinding, AppliesKeysAndKeepsDefaults) {
  Outer c;
  Status s = load_yaml("n: 5\ninner:\n  resolution: 0.02\n", "run.yaml", c);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(c.n, 5);
  EXPECT_FLOAT_EQ(c.inner.resolution, 0.02f);
  EXPECT_EQ(c.inner.classes, std::vector<std::string>{"chair"});
  EXPECT_DOUBLE_EQ(c.p_fr, 0.5);
}

TEST(ConfigBinding, RoundTripsEveryField) {
  Outer c;
  c.n = 7;
  c.seed = 18446744073709551615ull;
  c.noise = false;
  c.p_fr = 0.1 + 0.2;  // not representable exactly in short decimal
  c.start = {0.1f, -2.5f, 1e-7f};
  c.per_class["table"] = 0.03f;
  c.inner.classes = {"chair", "sofa"};
  const std::string text = to_yaml(c);
  Outer d;
  d.n = 0;
  d.inner.classes.clear();
  Status s = load_yaml(text, "resolved", d);
  ASSERT_TRUE(s.is_ok()) << s.message() << "\n" << text;
  EXPECT_EQ(d.n, 7);
  EXPECT_EQ(d.seed, c.seed);
  EXPECT_FALSE(d.noise);
  EXPECT_EQ(d.p_fr, c.p_fr);  // bit for bit
  EXPECT_EQ(d.start, c.start);
  EXPECT_EQ(d.per_class, c.per_class);
  EXPECT_EQ(d.inner.classes, c.inner.classes);
  EXPECT_TRUE(d.box.isEmpty());  // the unset box reads back as unset
  EXPECT_EQ(to_yaml(d), text);
  c.box = Eigen::AlignedBox3f(Eigen::Vector3f(-1, -2, 0), Eigen::Vector3f(1, 2, 3));
  ASSERT_TRUE(load_yaml(to_yaml(c), "resolved", d).is_ok());
  EXPECT_TRUE(d.box.isApprox(c.box));
}

TEST(ConfigBinding, RejectsUnknownKeysWithPathAndLine) {
  Outer c;
  Status s = load_yaml("n: 5\ninner:\n  resolutoin: 0.02\n", "run.yaml", c);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("run.yaml:3"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("inner.resolutoin"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("unknown key"), std::string::npos) << s.message();
}

TEST(ConfigBinding, RejectsWrongTypes) {
  Outer c;
  for (const char* bad :
       {"n: five", "n: 2.5", "n: 99999999999", "seed: -1", "noise: maybe", "p_fr: nan", "p_fr: [1]",
        "start: [1, 2]", "inner: 3", "per_class: [1]", "- 1",
        // An inverted box would read as the unset one; a float past 3.4e38 as infinity; YAML
        // forbids a key given twice, and the parser would keep the first silently.
        "box: {min: [0, 0, 0], max: [1, -1, 1]}", "inner:\n  resolution: 1e300", "n: 1\nn: 2"}) {
    Status s = load_yaml(bad, "run.yaml", c);
    EXPECT_FALSE(s.is_ok()) << bad;
    EXPECT_NE(s.message().find("run.yaml"), std::string::npos) << s.message();
  }
  Status s = load_yaml("n: [unclosed", "run.yaml", c);
  EXPECT_FALSE(s.is_ok());
}

// A binary file given as a configuration (a PNG, a UTF-16 text) and a file of several YAML
// documents were once read as an empty configuration or as their first document.
TEST(ConfigBinding, RejectsNonTextAndSeveralDocuments) {
  const struct {
    std::string text, expected;
  } bad[] = {
      {"\xff\xfen\x00:\x00 \x005\x00", "run.yaml:1: not a YAML text file (byte 0 "},
      {std::string("n: 5\n\x89PNG\r\n\x1a\n", 14), "run.yaml:2: not a YAML text file (byte 5 "},
      {std::string("n: 5\nseed: 1\x00", 13), "run.yaml:2: not a YAML text file (byte 12 "},
      {"n: 5 # \xe2\x82\n", "run.yaml:1: not a YAML text file (byte 7 "},      // cut sequence
      {"n: 5 # \xed\xa0\x80\n", "run.yaml:1: not a YAML text file (byte 7 "},  // surrogate
      {"n: 5\n---\nn: 6\n", "run.yaml: holds 2 YAML documents; a configuration is one"},
  };
  for (const auto& b : bad) {
    Outer c;
    Status s = load_yaml(b.text, "run.yaml", c);
    ASSERT_FALSE(s.is_ok()) << b.expected;
    EXPECT_NE(s.message().find(b.expected), std::string::npos) << s.message();
    EXPECT_EQ(c.n, 20);
  }
  // UTF-8 (with or without its byte order mark) and a trailing empty document are fine.
  for (const std::string good : {"\xef\xbb\xbfn: 5\n", "n: 5 # caf\xc3\xa9 \xf0\x9f\x98\x80\n",
                                 "n: 5\n---\n", "---\nn: 5\n...\n"}) {
    Outer c;
    Status s = load_yaml(good, "run.yaml", c);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(c.n, 5);
  }
}

}  // namespace
}  // namespace semexp::config

namespace semexp::config {
namespace {

enum class Mode { kA, kB };
struct WithEnum {
  Mode mode = Mode::kA;
};
template <class V>
void describe(V& v, WithEnum& c) {
  v.choice("mode", c.mode,
           std::vector<std::pair<std::string, Mode>>{{"a", Mode::kA}, {"b", Mode::kB}});
}

TEST(ConfigBinding, ReadsAndWritesEnumerationsByName) {
  WithEnum c;
  ASSERT_TRUE(load_yaml("mode: b", "x.yaml", c).is_ok());
  EXPECT_EQ(c.mode, Mode::kB);
  EXPECT_NE(to_yaml(c).find("mode: b"), std::string::npos);
  Status s = load_yaml("mode: c", "x.yaml", c);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("'c' is not one of a, b"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace semexp::config
