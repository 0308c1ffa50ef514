#include "viewer-export/viewer_page.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace semexp::viewer_export {
namespace {

using nlohmann::json;

std::vector<uint8_t> decode_base64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = val(c);
    if (v < 0) continue;
    acc = acc << 6 | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t(acc >> bits));
    }
  }
  return out;
}

std::string between(const std::string& s, const std::string& a, const std::string& b) {
  const size_t i = s.find(a);
  EXPECT_NE(i, std::string::npos) << a;
  if (i == std::string::npos) return "";
  const size_t j = s.find(b, i + a.size());
  return s.substr(i + a.size(), j - i - a.size());
}

TEST(ViewerTemplate, IsBundledAndOffline) {
  const std::string t = viewer_page_template();
  EXPECT_NE(t.find("<script type=\"importmap\">"), std::string::npos);
  EXPECT_NE(t.find("\"three\":\"data:text/javascript;base64,"), std::string::npos);
  EXPECT_NE(t.find("three/addons/loaders/GLTFLoader.js"), std::string::npos);
  EXPECT_NE(t.find("connect-src 'none'"), std::string::npos);
  EXPECT_EQ(t.find("/*SEMEXP_APP*/"), std::string::npos);
  EXPECT_EQ(t.find("<!--SEMEXP_IMPORTMAP-->"), std::string::npos);
  EXPECT_NE(t.find("/*SEMEXP_DATA*/"), std::string::npos);
  // Nothing that would load from elsewhere: no http(s) URL in src/href attributes.
  EXPECT_EQ(t.find("src=\"http"), std::string::npos);
  EXPECT_EQ(t.find("href=\"http"), std::string::npos);
}

TEST(ViewerPage, EmbedsLayersAndEscapesHostileStrings) {
  ViewerPage page;
  page.title = "</script><script>alert(1)</script>";
  page.times_s = {1.0, 2.0};
  std::vector<uint8_t> bytes;
  for (int i = 0; i < 1000; ++i) bytes.push_back(uint8_t(i * 37));
  for (size_t n : {size_t{0}, size_t{1}, size_t{2}, size_t{3}, size_t{1000}}) {
    ViewerLayer l;
    l.kind = "objects";
    l.label = "x";
    l.time_index = n % 2;
    l.instance_id = uint32_t(n);
    l.class_name = "<!-- & \xff\xfe </SCRIPT >";
    l.glb.assign(bytes.begin(), bytes.begin() + long(n));
    page.layers.push_back(l);
  }
  page.legend = DistanceLegend{};
  const std::string html = render_viewer_page(page);
  // The only closing script tags are the page's own.
  const std::string data =
      between(html, "<script type=\"application/json\" id=\"semexp-data\">", "</script>");
  EXPECT_EQ(data.find('<'), std::string::npos);
  const json j = json::parse(data);
  EXPECT_EQ(j["title"], page.title);
  ASSERT_EQ(j["layers"].size(), 5u);
  EXPECT_EQ(j["layers"][0]["class"], "<!-- & \xef\xbf\xbd\xef\xbf\xbd </SCRIPT >");  // U+FFFD
  EXPECT_EQ(j["times_s"].size(), 2u);
  EXPECT_TRUE(j.contains("legend"));
  for (size_t i = 0; i < 5; ++i) {
    const std::string id = j["layers"][i]["blob"];
    const std::string b64 =
        between(html, "<script type=\"application/octet-stream\" id=\"" + id + "\">", "</script>");
    EXPECT_EQ(decode_base64(b64), page.layers[i].glb) << i;
    EXPECT_EQ(b64.size() % 4, 0u);
  }
}

}  // namespace
}  // namespace semexp::viewer_export
