#include "log/message_json.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "log/foxglove_messages.hpp"
#include "log/protobuf_schema.hpp"
#include "semexp/planner.pb.h"

namespace semexp::log {
namespace {

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

TEST(LogBase64, MatchesRfc4648Vectors) {
  auto b = [](std::string s) {
    return base64_encode({reinterpret_cast<const uint8_t*>(s.data()), s.size()});
  };
  EXPECT_EQ(b(""), "");
  EXPECT_EQ(b("f"), "Zg==");
  EXPECT_EQ(b("fo"), "Zm8=");
  EXPECT_EQ(b("foo"), "Zm9v");
  EXPECT_EQ(b("foob"), "Zm9vYg==");
  EXPECT_EQ(b("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b("foobar"), "Zm9vYmFy");
}

TEST(LogMessageJson, DecodesProtobufWithTheStoredSchema) {
  semexp::Plan plan;
  plan.set_planning_iteration(7);
  plan.set_map_version(12345678901234ull);
  plan.set_chosen_index(0);
  plan.set_status("ok");
  auto* w = plan.add_path();
  w->set_x(1.5);
  w->set_yaw(-0.25);
  const std::string set = file_descriptor_set(*semexp::Plan::descriptor());
  const std::string data = plan.SerializeAsString();
  MessageJsonDecoder decoder;
  EncodedMessage m{3, "semexp.Plan", "protobuf", as_bytes(set), "protobuf", as_bytes(data)};
  auto text = decoder.to_json(m);
  ASSERT_TRUE(text.is_ok()) << text.status().message();
  EXPECT_EQ(text->find('\n'), std::string::npos);
  const auto j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["planning_iteration"], "7");  // 64-bit integers are strings in protobuf JSON
  EXPECT_EQ(j["map_version"], "12345678901234");
  EXPECT_EQ(j["chosen_index"], 0);  // defaults are printed
  EXPECT_EQ(j["terminate"], false);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_DOUBLE_EQ(j["path"][0]["x"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["path"][0]["yaw"].get<double>(), -0.25);
  // The cached schema serves the next message.
  plan.set_status("no_path");
  const std::string data2 = plan.SerializeAsString();
  m.data = as_bytes(data2);
  EXPECT_EQ(nlohmann::json::parse(*decoder.to_json(m))["status"], "no_path");
}

TEST(LogMessageJson, BytesAreBase64AndEnumsNames) {
  const std::vector<uint8_t> px = {'f', 'o', 'o'};
  const auto image = make_raw_image(5, "camera", 1, 1, "rgb8", 3, px);
  const std::string set = file_descriptor_set(*foxglove::RawImage::descriptor());
  const std::string data = image.SerializeAsString();
  MessageJsonDecoder decoder;
  auto text = decoder.to_json(EncodedMessage{1, "foxglove.RawImage", "protobuf", as_bytes(set),
                                             "protobuf", as_bytes(data)});
  ASSERT_TRUE(text.is_ok());
  const auto j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["data"], "Zm9v");
  EXPECT_EQ(j["frame_id"], "camera");
  EXPECT_EQ(j["timestamp"], "1970-01-01T00:00:00.000000005Z");

  semexp::Candidate c;
  c.set_source(semexp::Candidate::SOURCE_FRONTIER);
  const std::string cset = file_descriptor_set(*semexp::Candidate::descriptor());
  const std::string cdata = c.SerializeAsString();
  auto ctext = decoder.to_json(EncodedMessage{2, "semexp.Candidate", "protobuf", as_bytes(cset),
                                              "protobuf", as_bytes(cdata)});
  ASSERT_TRUE(ctext.is_ok());
  EXPECT_EQ(nlohmann::json::parse(*ctext)["source"], "SOURCE_FRONTIER");
}

TEST(LogMessageJson, PassesJsonThroughAndShowsOtherEncodingsAsBytes) {
  MessageJsonDecoder decoder;
  const std::string json = "{ \"a\" : [1, 2, {\"b\": null}] }";
  auto text = decoder.to_json(EncodedMessage{0, "", "", {}, "json", as_bytes(json)});
  ASSERT_TRUE(text.is_ok());
  EXPECT_EQ(*text, "{\"a\":[1,2,{\"b\":null}]}");
  EXPECT_FALSE(decoder.to_json(EncodedMessage{0, "", "", {}, "json", as_bytes("{oops")}).is_ok());

  const std::string raw = "\x01\x02\x03";
  auto r = decoder.to_json(EncodedMessage{0, "", "", {}, "cdr", as_bytes(raw)});
  ASSERT_TRUE(r.is_ok());
  const auto j = nlohmann::json::parse(*r);
  EXPECT_EQ(j["encoding"], "cdr");
  EXPECT_EQ(j["size"], 3);
  EXPECT_EQ(j["base64"], "AQID");
}

TEST(LogMessageJson, ReportsUndecodableProtobuf) {
  MessageJsonDecoder decoder;
  const std::string data = "\x0a\x05hi";  // truncated length-delimited field
  EXPECT_FALSE(decoder.to_json(EncodedMessage{0, "", "", {}, "protobuf", as_bytes(data)}).is_ok());
  const std::string bad_set = "garbage";
  auto r = decoder.to_json(
      EncodedMessage{4, "semexp.Plan", "protobuf", as_bytes(bad_set), "protobuf", as_bytes(data)});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("semexp.Plan"), std::string::npos);
  const std::string set = file_descriptor_set(*semexp::Plan::descriptor());
  auto bad_data = decoder.to_json(
      EncodedMessage{5, "semexp.Plan", "protobuf", as_bytes(set), "protobuf", as_bytes(data)});
  EXPECT_FALSE(bad_data.is_ok());
}

}  // namespace
}  // namespace semexp::log
