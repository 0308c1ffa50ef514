#include "sim/ply.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace semexp::sim {
namespace {

TEST(Ply, AsciiWithListsAndTypes) {
  const std::string text =
      "ply\nformat ascii 1.0\ncomment hi\nelement vertex 2\nproperty double x\n"
      "property uint8 red\nelement face 1\nproperty list uint16 int32 vertex_indices\n"
      "property short tag\nend_header\n1.5 200\n-2 7\n4 0 1 1 0 -3\n";
  auto p = parse_ply(text, "a.ply");
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  EXPECT_EQ(p->format, "ascii");
  ASSERT_EQ(p->comments.size(), 1u);
  const PlyElement* v = p->element("vertex");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->property("x")->values, (std::vector<double>{1.5, -2}));
  EXPECT_EQ(v->property("red")->values, (std::vector<double>{200, 7}));
  const PlyProperty* vi = p->element("face")->property("vertex_indices");
  EXPECT_EQ(vi->items, (std::vector<int64_t>{0, 1, 1, 0}));
  EXPECT_EQ(vi->offsets, (std::vector<uint64_t>{0, 4}));
  EXPECT_EQ(p->element("face")->property("tag")->values, (std::vector<double>{-3}));
}

std::string binary_ply(bool big_endian) {
  std::string s = std::string("ply\nformat ") +
                  (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 1\nproperty float x\nproperty ushort y\n"
                  "element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  auto put = [&](const void* p, size_t n) {
    std::string b(static_cast<const char*>(p), n);
    if (big_endian) std::reverse(b.begin(), b.end());
    s += b;
  };
  const float x = -0.25f;
  const uint16_t y = 513;
  put(&x, 4);
  put(&y, 2);
  s.push_back(char(3));
  for (uint32_t i : {7u, 8u, 4000000000u}) put(&i, 4);
  return s;
}

TEST(Ply, BinaryBothEndians) {
  for (bool be : {false, true}) {
    auto p = parse_ply(binary_ply(be), "b.ply");
    ASSERT_TRUE(p.is_ok()) << p.status().message();
    EXPECT_EQ(p->element("vertex")->property("x")->values[0], -0.25);
    EXPECT_EQ(p->element("vertex")->property("y")->values[0], 513);
    EXPECT_EQ(p->element("face")->property("vertex_indices")->items,
              (std::vector<int64_t>{7, 8, 4000000000ll}));
  }
}

void expect_error(const std::string& bytes, const std::string& what) {
  auto p = parse_ply(bytes, "bad.ply");
  ASSERT_FALSE(p.is_ok()) << what;
  EXPECT_NE(p.status().message().find("bad.ply"), std::string::npos);
  EXPECT_NE(p.status().message().find(what), std::string::npos) << p.status().message();
}

TEST(Ply, BadInputs) {
  expect_error("", "not a PLY file");
  expect_error("plyx\n", "not a PLY file");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header");
  expect_error("ply\nformat binary_middle_endian 1.0\nend_header\n", "unsupported format");
  expect_error("ply\nformat ascii 1.0\nelement vertex x\nend_header\n", "bad element count");
  expect_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element");
  expect_error("ply\nformat ascii 1.0\nelement v 1\nproperty quad x\nend_header\n", "unknown type");
  expect_error("ply\nelement v 1\nproperty float x\nend_header\n0\n", "no format");
  expect_error("ply\nformat ascii 1.0\nfoo\nend_header\n", "unknown header keyword");
  expect_error("ply\nformat ascii 2.0\nend_header\n", "unsupported PLY version '2.0'");
  expect_error(
      "ply\nformat ascii 1.0\nelement v 1\nproperty float x\nproperty float x\n"
      "end_header\n1 2\n",
      "property 'x' again in element 'v'");
  expect_error("ply\nformat ascii 1.0\nelement v 1\nelement v 1\nend_header\n\n\n",
               "element 'v' again");
  expect_error("ply\nformat ascii 1.0\nelement v 1\nproperty float x\nend_header\n1 2 3\n",
               "element 'v' row 0: 2 values more than its properties");
  expect_error("ply\nformat ascii 1.0\nelement v 2\nproperty float x\nend_header\n1\n",
               "truncated in element 'v' row 1");
  expect_error("ply\nformat ascii 1.0\nelement v 1\nproperty float x\nend_header\nabc\n",
               "malformed value for property 'x'");
  std::string b = binary_ply(false);
  expect_error(b.substr(0, b.size() - 3), "truncated in element 'face' row 0");
  // A count far beyond the file's size is refused before anything is reserved.
  expect_error(
      "ply\nformat binary_little_endian 1.0\nelement v 99999999999\nproperty float x\n"
      "end_header\n",
      "more than the file can hold");
  // Lists declaring more items than remain.
  std::string l =
      "ply\nformat binary_little_endian 1.0\nelement f 1\nproperty list uchar int i\n"
      "end_header\n";
  l.push_back(char(200));
  expect_error(l, "truncated in element 'f' row 0");
  // Indices in a float list must be whole numbers (5.7 was truncated to 5).
  expect_error(
      "ply\nformat ascii 1.0\nelement f 1\nproperty list uchar float i\nend_header\n3 0 1 5.7\n",
      "list 'i' item 5.7");
}

TEST(Ply, ElementWithoutPropertiesIsSkippedAtOnce) {
  // 10^18 rows of nothing: a binary file holds them in no bytes, and reading must not loop.
  const std::string text =
      "ply\nformat binary_little_endian 1.0\nelement junk 1000000000000000000\n"
      "element v 1\nproperty uchar x\nend_header\n\x07";
  auto r = parse_ply(text, "junk.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_NE(r->element("v"), nullptr);
  EXPECT_EQ(r->element("v")->property("x")->values[0], 7.0);
  // In ASCII each row is a line: the count is checked against the file.
  auto a = parse_ply("ply\nformat ascii 1.0\nelement junk 1000000000000000000\nend_header\n",
                     "junk.ply");
  ASSERT_FALSE(a.is_ok());
  EXPECT_NE(a.status().message().find("more than the file can hold"), std::string::npos);
}

TEST(Ply, FuzzedHeadersNeverCrash) {
  // Seeded mutations of a valid file: every result is a value or an error, never a crash.
  const std::string good = binary_ply(false);
  uint64_t state = 12345;
  for (int k = 0; k < 2000; ++k) {
    std::string m = good;
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const size_t pos = size_t(state >> 33) % m.size();
    m[pos] = char(state >> 13);
    if (k % 3 == 0) m.resize(size_t(state >> 40) % m.size());
    auto p = parse_ply(m, "fuzz.ply");
    (void)p;
  }
  SUCCEED();
}

}  // namespace
}  // namespace semexp::sim
