// End-to-end tests of `semexp info`, `doctor`, `recover` and `cat` (cli/*.cpp): run the built
// binary on good and bad files and check exit codes and output.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "log/log_writer.hpp"
#include "log/mcap/mcap.hpp"
#include "log/mcap/writer.hpp"
#include "tests/common/shell.hpp"
#include "tests/log/fixture_log.hpp"
#include "tests/log/test_util.hpp"

namespace semexp::log {
namespace {
using testing::kFixtureV1Path;
using testing::read_bytes;
using testing::temp_path;
using testing::write_bytes;

struct CliRun {
  int code = -1;
  std::string out, err;
  std::vector<std::string> out_lines() const {
    std::vector<std::string> lines;
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }
};

using test::slurp;
constexpr auto quote = test::shell_quote;

CliRun semexp(const std::vector<std::string>& args) {
  const std::string binary = SEMEXP_BINARY_DIR "/semexp";
  if (!std::filesystem::exists(binary)) {
    ADD_FAILURE() << binary << " is missing: build the `semexp` target first";
    return {};
  }
  const std::string out = temp_path("stdout.txt"), err = temp_path("stderr.txt");
  std::string cmd = quote(binary);
  // (Appends one piece at a time: g++ 12 warns falsely on "literal" + std::string here.)
  for (const auto& a : args) {
    cmd += ' ';
    cmd += quote(a);
  }
  cmd += " >";
  cmd += quote(out);
  cmd += " 2>";
  cmd += quote(err);
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// The bad-input contract: exit 2, one stderr line "semexp: FILE: byte N: reason".
void expect_bad_input(const CliRun& r, const std::string& file) {
  EXPECT_EQ(r.code, 2) << r.err;
  const std::string prefix = "semexp: " + file + ": byte ";
  EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(LogCliInfo, JsonDescribesTheFixture) {
  const CliRun r = semexp({"info", "--json", kFixtureV1Path});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["profile"], "semexp/1");
  EXPECT_EQ(j["format_version"], "1.0");
  EXPECT_EQ(j["message_count"], 31);
  EXPECT_EQ(j["start_ns"], 1000000000);
  EXPECT_EQ(j["end_ns"], 1200000002);
  EXPECT_EQ(j["crc_ok"], true);
  EXPECT_GT(j["chunk_count"].get<int>(), 1);
  EXPECT_GT(j["compression_ratio"].get<double>(), 1.0);
  ASSERT_EQ(j["channels"].size(), 15u);
  bool saw_tf = false;
  for (const auto& c : j["channels"]) {
    if (c["topic"] == "/tf") {
      saw_tf = true;
      EXPECT_EQ(c["schema"], "foxglove.FrameTransform");
      EXPECT_EQ(c["message_count"], 4);
      EXPECT_NEAR(c["rate_hz"].get<double>(), 4 / 0.200000002, 1e-6);
    }
  }
  EXPECT_TRUE(saw_tf);

  const CliRun text = semexp({"info", kFixtureV1Path});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("semexp/1, format 1.0"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("/planner/gain_images"), std::string::npos);
  EXPECT_NE(text.out.find("crc:           ok"), std::string::npos);
}

// Names from another tool as a terminal shows them: control characters and bidirectional
// controls escaped, an encoding longer than its column (it once made the padding wrap round).
TEST(LogCliInfo, TheTableEscapesControlCharactersAndFitsLongNames) {
  const std::string path = temp_path("names.mcap");
  {
    auto w = mcap::Writer::open(path, {});
    ASSERT_TRUE(w.is_ok());
    auto a = (*w)->add_channel(0, "/tab\there\x1b[31m", "application/x-long-encoding");
    auto b = (*w)->add_channel(0,
                               "/rtl\xe2\x80\xae"
                               "abc",
                               "json");
    ASSERT_TRUE(a.is_ok() && b.is_ok());
    const uint8_t bytes[] = {'{', '}'};
    ASSERT_TRUE((*w)->write_message(*a, 0, 1, 1, bytes));
    ASSERT_TRUE((*w)->write_message(*b, 0, 2, 2, bytes));
    ASSERT_TRUE((*w)->close());
  }
  const CliRun r = semexp({"info", path});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("/tab\\x09here\\x1B[31m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/rtl\\u202Eabc"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("application/x-long-encoding  1"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\t'), std::string::npos);
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
}

TEST(LogCliInfo, WorksOnOtherProfilesAndUnchunkedFilesWithoutSummary) {
  const std::string path = temp_path("other.mcap");
  {
    mcap::WriterOptions o;
    o.profile = "ros2";
    o.use_chunks = false;
    o.statistics = false;
    o.chunk_indexes = false;
    o.message_indexes = false;
    o.summary_offsets = false;
    auto w = mcap::Writer::open(path, o);
    ASSERT_TRUE(w.is_ok());
    auto schema = (*w)->add_schema("Thing", "jsonschema", {'{', '}'});
    ASSERT_TRUE(schema.is_ok());
    auto ch = (*w)->add_channel(*schema, "/json", "json");
    auto raw = (*w)->add_channel(0, "/raw", "cdr");
    ASSERT_TRUE(ch.is_ok() && raw.is_ok());
    const std::string m = "{\"x\": 1}";
    for (uint64_t t = 10; t < 13; ++t) {
      ASSERT_TRUE((*w)->write_message(*ch, 0, t, t,
                                      {reinterpret_cast<const uint8_t*>(m.data()), m.size()}));
    }
    const uint8_t bytes[] = {1, 2, 3};
    ASSERT_TRUE((*w)->write_message(*raw, 0, 20, 20, bytes));
    ASSERT_TRUE((*w)->close());
  }
  const CliRun r = semexp({"info", "--json", path});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["profile"], "ros2");
  EXPECT_TRUE(j["format_version"].is_null());
  EXPECT_EQ(j["message_count"], 4);
  EXPECT_EQ(j["start_ns"], 10);
  EXPECT_EQ(j["end_ns"], 20);
  EXPECT_EQ(j["chunk_count"], 0);

  const CliRun c = semexp({"cat", path});
  ASSERT_EQ(c.code, 0) << c.err;
  const auto lines = c.out_lines();
  ASSERT_EQ(lines.size(), 4u);
  const auto first = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(first["message"]["x"], 1);
  const auto last = nlohmann::json::parse(lines[3]);
  EXPECT_EQ(last["topic"], "/raw");
  EXPECT_TRUE(last["schema"].is_null());
  EXPECT_EQ(last["message"]["base64"], "AQID");
}

TEST(LogCliCat, OneJsonLinePerMessageWithFilters) {
  const CliRun all = semexp({"cat", kFixtureV1Path});
  ASSERT_EQ(all.code, 0) << all.err;
  const auto lines = all.out_lines();
  ASSERT_EQ(lines.size(), 31u);
  uint64_t previous = 0;
  for (const auto& line : lines) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(j.contains("topic") && j.contains("log_time") && j.contains("publish_time") &&
                j.contains("sequence"));
    EXPECT_TRUE(j["message"].is_object()) << line.substr(0, 200);
    EXPECT_GE(j["log_time"].get<uint64_t>(), previous);
    previous = j["log_time"].get<uint64_t>();
  }

  const CliRun some = semexp({"cat", kFixtureV1Path, "--topic", "/planner/plan", "--topic", "/tf",
                              "--start", "1050000000", "--end", "1200000001"});
  ASSERT_EQ(some.code, 0) << some.err;
  const auto filtered = some.out_lines();
  ASSERT_EQ(filtered.size(), 3u);
  const auto plan = nlohmann::json::parse(filtered[2]);
  EXPECT_EQ(plan["topic"], "/planner/plan");
  EXPECT_EQ(plan["schema"], "semexp.Plan");
  EXPECT_EQ(plan["sequence"], 0);
  EXPECT_EQ(plan["log_time"], 1200000000);
  EXPECT_EQ(plan["message"]["chosen_index"], 1);
  EXPECT_EQ(plan["message"]["status"], "ok");
  EXPECT_EQ(plan["message"]["path"].size(), 4u);
  const auto tf = nlohmann::json::parse(filtered[0]);
  EXPECT_EQ(tf["message"]["parent_frame_id"], "world");
  EXPECT_EQ(tf["sequence"], 2);
  EXPECT_EQ(some.err, "");

  // An empty time range and a misspelt topic once printed nothing and said nothing.
  const CliRun empty = semexp({"cat", kFixtureV1Path, "--start", "10", "--end", "5"});
  EXPECT_EQ(empty.code, 2);
  EXPECT_NE(empty.err.find("--start 10 is not before --end 5"), std::string::npos) << empty.err;
  const CliRun typo = semexp({"cat", kFixtureV1Path, "--topic", "/planer/plan"});
  EXPECT_EQ(typo.code, 0);
  EXPECT_EQ(typo.out, "");
  EXPECT_NE(typo.err.find("no channel with topic '/planer/plan'"), std::string::npos) << typo.err;
}

// Output that cannot be written is an error, not a silently short listing.
TEST(LogCliCat, AFullStandardOutputIsAnError) {
  for (const char* verb : {"cat", "info"}) {
    const std::string cmd = std::string(SEMEXP_BINARY_DIR "/semexp ") + verb + " " +
                            kFixtureV1Path + " > /dev/full 2> /dev/null";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << verb;
    EXPECT_EQ(WEXITSTATUS(status), 2) << verb;
  }
}

// A FIFO that nothing writes (or reads) is refused at once; opening it once blocked for ever.
TEST(LogCliBadInput, AFifoIsRefusedWithoutBlocking) {
  const std::string fifo = temp_path("pipe.mcap");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const CliRun in = semexp({"info", fifo});
  EXPECT_EQ(in.code, 2);
  EXPECT_NE(in.err.find("not a regular file"), std::string::npos) << in.err;
  auto w = mcap::Writer::open(fifo, {});
  ASSERT_FALSE(w.is_ok());
  EXPECT_NE(w.status().message().find("a FIFO that nothing reads"), std::string::npos)
      << w.status().message();
}

TEST(LogCliBadInput, EveryVerbGivesOneLineAndExit2) {
  const std::string missing = temp_path("missing.mcap");
  const std::string text = temp_path("text.mcap");
  write_bytes(text, {'h', 'e', 'l', 'l', 'o', '\n'});
  const auto fixture = read_bytes(kFixtureV1Path);
  const std::string truncated = temp_path("truncated.mcap");
  write_bytes(truncated, {fixture.begin(), fixture.begin() + 5000});
  const std::string garbage = temp_path("garbage.mcap");
  std::vector<uint8_t> g(fixture.begin(), fixture.begin() + 8);
  uint64_t x = 88172645463325252ull;  // xorshift: fixed garbage
  for (int i = 0; i < 4000; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    g.push_back(static_cast<uint8_t>(x));
  }
  write_bytes(garbage, g);
  const std::string huge = temp_path("huge.mcap");
  std::vector<uint8_t> h(fixture.begin(), fixture.begin() + 8);
  h.push_back(0x01);                                              // Header
  for (int i = 0; i < 8; ++i) h.push_back(i == 7 ? 0x10 : 0x00);  // length 2^60
  h.insert(h.end(), {'a', 'b', 'c'});
  write_bytes(huge, h);

  for (const std::string& file : {missing, text, truncated, garbage, huge}) {
    SCOPED_TRACE(file);
    expect_bad_input(semexp({"info", file}), file);
    expect_bad_input(semexp({"info", "--json", file}), file);
    expect_bad_input(semexp({"cat", file}), file);
  }
  // doctor: no file or no MCAP magic is bad input; anything after the magic is a problem.
  expect_bad_input(semexp({"doctor", missing}), missing);
  expect_bad_input(semexp({"doctor", text}), text);
  for (const std::string& file : {truncated, garbage, huge}) {
    const CliRun r = semexp({"doctor", file});
    EXPECT_EQ(r.code, 1) << file << r.out << r.err;
    EXPECT_NE(r.out.find(file + ": byte "), std::string::npos) << r.out;
  }
  const CliRun unknown = semexp({"info"});
  EXPECT_EQ(unknown.code, 2);
}

TEST(LogCliDoctor, CleanFileExit0DamagedFileExit1WithOffsets) {
  const CliRun clean = semexp({"doctor", kFixtureV1Path});
  EXPECT_EQ(clean.code, 0) << clean.out << clean.err;
  EXPECT_NE(clean.out.find(": ok"), std::string::npos);

  auto bytes = read_bytes(kFixtureV1Path);
  bytes[bytes.size() / 3] ^= 0x5A;  // inside a compressed chunk
  const std::string damaged = temp_path("damaged.mcap");
  write_bytes(damaged, bytes);
  const CliRun r = semexp({"doctor", damaged});
  EXPECT_EQ(r.code, 1) << r.out;
  const auto lines = r.out_lines();
  ASSERT_GE(lines.size(), 2u);
  for (size_t i = 0; i + 1 < lines.size(); ++i) {
    EXPECT_EQ(lines[i].rfind(damaged + ": byte ", 0), 0u) << lines[i];
  }
  const CliRun info = semexp({"info", "--json", damaged});
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["crc_ok"], false);
}

TEST(LogCliRecover, TruncatedFileGivesValidFileAndExit3) {
  const auto fixture = read_bytes(kFixtureV1Path);
  const std::string truncated = temp_path("truncated.mcap");
  write_bytes(truncated, {fixture.begin(), fixture.begin() + fixture.size() * 3 / 10});
  const std::string out = temp_path("recovered.mcap");
  const CliRun r = semexp({"recover", truncated, "-o", out});
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("lost"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("kept"), std::string::npos) << r.out;

  const CliRun doctor = semexp({"doctor", out});
  EXPECT_EQ(doctor.code, 0) << doctor.out;
  const CliRun info = semexp({"info", "--json", out});
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["profile"], "semexp/1");
  EXPECT_GT(j["message_count"].get<int>(), 0);
  EXPECT_LT(j["message_count"].get<int>(), 31);
  EXPECT_EQ(j["crc_ok"], true);
  // The kept messages are the fixture's first ones, decodable.
  const CliRun cat = semexp({"cat", out});
  EXPECT_EQ(cat.code, 0) << cat.err;
  EXPECT_EQ(cat.out_lines().size(), j["message_count"].get<size_t>());

  const std::string copy = temp_path("copy.mcap");
  const CliRun whole = semexp({"recover", kFixtureV1Path, "-o", copy});
  EXPECT_EQ(whole.code, 0) << whole.out;
  EXPECT_NE(whole.out.find("nothing lost"), std::string::npos);

  const CliRun missing = semexp({"recover", temp_path("nope.mcap"), "-o", temp_path("o.mcap")});
  EXPECT_EQ(missing.code, 2);
  const CliRun same = semexp({"recover", copy, "-o", copy});
  EXPECT_EQ(same.code, 2);
}

// An output that names an input (also through another path) is refused before anything is
// written: replay -o over its own log once truncated it under its own reader.
TEST(LogCliBadInput, OutputOverAnInputIsRefusedAndTheInputKept) {
  const auto fixture = read_bytes(kFixtureV1Path);
  const std::string log = temp_path("input.mcap");
  write_bytes(log, fixture);
  const std::string same = std::filesystem::path(log).parent_path().string() + "/./input.mcap";
  for (const auto& args :
       std::vector<std::vector<std::string>>{{"replay", log, "-o", same},
                                             {"metrics", log, "-o", log},
                                             {"metrics", log, "--metrics-json", same},
                                             {"recover", log, "-o", same}}) {
    const CliRun r = semexp(args);
    EXPECT_EQ(r.code, 2) << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
    EXPECT_EQ(read_bytes(log), fixture) << args[0];
  }
}

// Numbers CLI11 alone would take: a negative or too large whole number, NaN.
TEST(LogCliBadInput, OutOfRangeNumbersAreUsageErrors) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"cat", kFixtureV1Path, "--start", "-1"},
           {"cat", kFixtureV1Path, "--end", "18446744073709551616"},
           {"replay", kFixtureV1Path, "--until", "nan"},
           {"replay", kFixtureV1Path, "--until", "-1"},
           {"metrics", kFixtureV1Path, "--every", "0"},
           {"record", "--seed", "-1", "-o", temp_path("x.mcap")}}) {
    const CliRun r = semexp(args);
    EXPECT_EQ(r.code, 2) << args[0] << " " << args[args.size() - 1] << ": " << r.err;
  }
}

// A directory is not a configuration (an ifstream opens it and reads nothing).
TEST(LogCliBadInput, ADirectoryAsAConfigurationIsRefused) {
  const std::string dir = temp_path("config.yaml");
  std::filesystem::create_directories(dir);
  const CliRun r =
      semexp({"replay", kFixtureV1Path, "--config", dir, "-o", temp_path("what_if.mcap")});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace semexp::log
