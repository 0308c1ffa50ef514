// The MCAP conformance corpus (tests/data/mcap-conformance, see its README.md), every file:
//  (1) the writer, given the .json's input records and the variant's features, writes the .mcap
//      byte for byte. The corpus stores each .mcap as a Git LFS pointer (oid sha256 + size), so
//      the written bytes are compared by SHA-256 and size; a real .mcap is compared directly.
//      This holds for the `pad` variants too (the writer's pad_records option).
//  (2) the streamed reader reports exactly the .json's records (the .json, like the reference
//      runners, leaves out MessageIndex records and shows a chunk's records in its place);
//  (3) the indexed reader reports the schemas and channels (each id once, by id), the messages
//      in log-time order, and the statistics.
// Reading (2, 3) runs on the verified bytes, which are the corpus file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "log/mcap/mcap.hpp"
#include "tests/log_mcap/sha256.hpp"

namespace semexp::mcap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path corpus_dir() { return fs::path(SEMEXP_SOURCE_DIR) / "tests/data/mcap-conformance/data"; }

std::vector<std::string> corpus_files() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(corpus_dir(), ec)) {
    if (e.path().extension() == ".json") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

fs::path path_of(const std::string& stem, const char* ext) {
  return corpus_dir() / stem.substr(0, stem.find('-')) / (stem + ext);
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

uint64_t num(const json& v) { return std::stoull(v.get<std::string>()); }
std::vector<uint8_t> bytes_of(const json& v) {
  std::vector<uint8_t> out;
  for (const auto& x : v) out.push_back(static_cast<uint8_t>(num(x)));
  return out;
}
std::map<std::string, std::string> smap(const json& v) {
  std::map<std::string, std::string> out;
  for (const auto& [k, x] : v.items()) out[k] = x.get<std::string>();
  return out;
}
json fields_of(const json& rec) {
  json f = json::object();
  for (const auto& p : rec["fields"]) f[p[0].get<std::string>()] = p[1];
  return f;
}

// ---- the conformance JSON form of a record ----
json str(uint64_t v) { return std::to_string(v); }
json arr(std::span<const uint8_t> d) {
  json a = json::array();
  for (uint8_t b : d) a.push_back(std::to_string(b));
  return a;
}
json obj(const std::map<std::string, std::string>& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[k] = v;
  return o;
}
json rec(const char* type, std::vector<std::pair<std::string, json>> fields) {
  std::sort(fields.begin(), fields.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  json f = json::array();
  for (auto& [k, v] : fields) f.push_back(json::array({k, v}));
  return json{{"type", type}, {"fields", f}};
}

json to_json(const RecordValue& v) {
  return std::visit(
      [](const auto& r) -> json {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, Header>) {
          return rec("Header", {{"library", r.library}, {"profile", r.profile}});
        } else if constexpr (std::is_same_v<T, Footer>) {
          return rec("Footer", {{"summary_crc", str(r.summary_crc)},
                                {"summary_offset_start", str(r.summary_offset_start)},
                                {"summary_start", str(r.summary_start)}});
        } else if constexpr (std::is_same_v<T, Schema>) {
          return rec("Schema", {{"data", arr(r.data)},
                                {"encoding", r.encoding},
                                {"id", str(r.id)},
                                {"name", r.name}});
        } else if constexpr (std::is_same_v<T, Channel>) {
          return rec("Channel", {{"id", str(r.id)},
                                 {"message_encoding", r.message_encoding},
                                 {"metadata", obj(r.metadata)},
                                 {"schema_id", str(r.schema_id)},
                                 {"topic", r.topic}});
        } else if constexpr (std::is_same_v<T, Message>) {
          return rec("Message", {{"channel_id", str(r.channel_id)},
                                 {"data", arr(r.data)},
                                 {"log_time", str(r.log_time)},
                                 {"publish_time", str(r.publish_time)},
                                 {"sequence", str(r.sequence)}});
        } else if constexpr (std::is_same_v<T, ChunkIndex>) {
          json offs = json::object();
          for (const auto& [id, o] : r.message_index_offsets) offs[std::to_string(id)] = str(o);
          return rec("ChunkIndex", {{"chunk_length", str(r.chunk_length)},
                                    {"chunk_start_offset", str(r.chunk_start_offset)},
                                    {"compressed_size", str(r.compressed_size)},
                                    {"compression", r.compression},
                                    {"message_end_time", str(r.message_end_time)},
                                    {"message_index_length", str(r.message_index_length)},
                                    {"message_index_offsets", offs},
                                    {"message_start_time", str(r.message_start_time)},
                                    {"uncompressed_size", str(r.uncompressed_size)}});
        } else if constexpr (std::is_same_v<T, Attachment>) {
          return rec("Attachment", {{"create_time", str(r.create_time)},
                                    {"data", arr(r.data)},
                                    {"log_time", str(r.log_time)},
                                    {"media_type", r.media_type},
                                    {"name", r.name}});
        } else if constexpr (std::is_same_v<T, AttachmentIndex>) {
          return rec("AttachmentIndex", {{"create_time", str(r.create_time)},
                                         {"data_size", str(r.data_size)},
                                         {"length", str(r.length)},
                                         {"log_time", str(r.log_time)},
                                         {"media_type", r.media_type},
                                         {"name", r.name},
                                         {"offset", str(r.offset)}});
        } else if constexpr (std::is_same_v<T, Statistics>) {
          json counts = json::object();
          for (const auto& [id, n] : r.channel_message_counts) counts[std::to_string(id)] = str(n);
          return rec("Statistics", {{"attachment_count", str(r.attachment_count)},
                                    {"channel_count", str(r.channel_count)},
                                    {"channel_message_counts", counts},
                                    {"chunk_count", str(r.chunk_count)},
                                    {"message_count", str(r.message_count)},
                                    {"message_end_time", str(r.message_end_time)},
                                    {"message_start_time", str(r.message_start_time)},
                                    {"metadata_count", str(r.metadata_count)},
                                    {"schema_count", str(r.schema_count)}});
        } else if constexpr (std::is_same_v<T, Metadata>) {
          return rec("Metadata", {{"metadata", obj(r.metadata)}, {"name", r.name}});
        } else if constexpr (std::is_same_v<T, MetadataIndex>) {
          return rec("MetadataIndex",
                     {{"length", str(r.length)}, {"name", r.name}, {"offset", str(r.offset)}});
        } else if constexpr (std::is_same_v<T, SummaryOffset>) {
          return rec("SummaryOffset", {{"group_length", str(r.group_length)},
                                       {"group_opcode", str(r.group_opcode)},
                                       {"group_start", str(r.group_start)}});
        } else if constexpr (std::is_same_v<T, DataEnd>) {
          return rec("DataEnd", {{"data_section_crc", str(r.data_section_crc)}});
        } else if constexpr (std::is_same_v<T, Chunk>) {
          return rec("Chunk", {});
        } else if constexpr (std::is_same_v<T, MessageIndex>) {
          return rec("MessageIndex", {});
        } else {
          return rec("Unknown", {});
        }
      },
      v);
}

// The writer options a variant's feature codes stand for (README table).
WriterOptions options_for(const json& features) {
  std::set<std::string> f;
  for (const auto& x : features) f.insert(x.get<std::string>());
  WriterOptions o;
  o.profile = "";
  o.library = "";
  o.compression = Compression::kNone;
  o.use_chunks = f.count("ch") > 0;
  o.chunk_size = UINT64_MAX;
  o.flush_interval_ns = 0;
  o.message_indexes = f.count("mx") > 0;
  o.statistics = f.count("st") > 0;
  o.repeat_schemas = f.count("rsh") > 0;
  o.repeat_channels = f.count("rch") > 0;
  o.attachment_indexes = f.count("ax") > 0;
  o.metadata_indexes = f.count("mdx") > 0;
  o.chunk_indexes = f.count("chx") > 0;
  o.summary_offsets = f.count("sum") > 0;
  o.pad_records = f.count("pad") > 0 ? 3 : 0;
  return o;
}

// Feeds the data section's input records to a writer.
std::vector<uint8_t> write_variant(const json& doc) {
  std::vector<uint8_t> out;
  auto w = Writer::to_buffer(&out, options_for(doc["meta"]["variant"]["features"]));
  for (const auto& r : doc["records"]) {
    const std::string type = r["type"];
    json f = fields_of(r);
    if (type == "DataEnd") break;
    if (type == "Schema") {
      Schema s{static_cast<uint16_t>(num(f["id"])), f["name"], f["encoding"], bytes_of(f["data"])};
      EXPECT_TRUE(w->add_schema(s));
    } else if (type == "Channel") {
      Channel c{static_cast<uint16_t>(num(f["id"])), static_cast<uint16_t>(num(f["schema_id"])),
                f["topic"], f["message_encoding"], smap(f["metadata"])};
      EXPECT_TRUE(w->add_channel(c));
    } else if (type == "Message") {
      auto d = bytes_of(f["data"]);
      EXPECT_TRUE(w->write_message(static_cast<uint16_t>(num(f["channel_id"])),
                                   static_cast<uint32_t>(num(f["sequence"])), num(f["log_time"]),
                                   num(f["publish_time"]), d));
    } else if (type == "Attachment") {
      auto d = bytes_of(f["data"]);
      EXPECT_TRUE(w->write_attachment(num(f["log_time"]), num(f["create_time"]), f["name"],
                                      f["media_type"], d));
    } else if (type == "Metadata") {
      EXPECT_TRUE(w->write_metadata(f["name"], smap(f["metadata"])));
    }
  }
  EXPECT_TRUE(w->close());
  return out;
}

class Conformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    doc_ = json::parse(slurp(path_of(GetParam(), ".json")));
    written_ = write_variant(doc_);
    const std::string stored = slurp(path_of(GetParam(), ".mcap"));
    const std::string lfs = "version https://git-lfs.github.com/spec/v1";
    if (stored.rfind(lfs, 0) == 0) {
      auto oid_at = stored.find("oid sha256:");
      auto size_at = stored.find("size ");
      ASSERT_NE(oid_at, std::string::npos);
      ASSERT_NE(size_at, std::string::npos);
      expected_sha_ = stored.substr(oid_at + 11, 64);
      expected_size_ = std::stoull(stored.substr(size_at + 5));
    } else {
      expected_bytes_.assign(stored.begin(), stored.end());
      expected_sha_ = test::sha256_hex(expected_bytes_);
      expected_size_ = expected_bytes_.size();
    }
  }
  // The corpus file's bytes: the real file, or the written bytes once they hash the same.
  std::vector<uint8_t> corpus_bytes() const {
    if (!expected_bytes_.empty()) return expected_bytes_;
    return written_;
  }
  void writer_writes_the_file_byte_for_byte();
  void streamed_reader_reports_the_records();
  void indexed_reader_reports_schemas_channels_messages_statistics();
  json doc_;
  std::vector<uint8_t> written_, expected_bytes_;
  std::string expected_sha_;
  uint64_t expected_size_ = 0;
};

void Conformance::writer_writes_the_file_byte_for_byte() {
  EXPECT_EQ(written_.size(), expected_size_);
  EXPECT_EQ(test::sha256_hex(written_), expected_sha_);
  if (!expected_bytes_.empty()) {
    EXPECT_EQ(written_, expected_bytes_);
  }
}

void Conformance::streamed_reader_reports_the_records() {
  ASSERT_EQ(test::sha256_hex(written_), expected_sha_) << "no verified bytes to read";
  const auto bytes = corpus_bytes();
  RecordReader rr(bytes, GetParam() + ".mcap");
  json got = json::array();
  Record r;
  for (;;) {
    auto more = rr.next(&r);
    ASSERT_TRUE(more) << more.status().message();
    if (!*more) break;
    if (r.opcode == static_cast<uint8_t>(Opcode::kMessageIndex)) continue;
    got.push_back(to_json(r.value));
  }
  const json& want = doc_["records"];
  ASSERT_EQ(got.size(), want.size()) << got.dump();
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], want[i]) << "record " << i;
}

void Conformance::indexed_reader_reports_schemas_channels_messages_statistics() {
  ASSERT_EQ(test::sha256_hex(written_), expected_sha_) << "no verified bytes to read";
  auto reader = Reader::open_buffer(corpus_bytes(), GetParam() + ".mcap");
  ASSERT_TRUE(reader) << reader.status().message();
  EXPECT_TRUE(reader->warnings().empty()) << reader->warnings().front();

  json want_schemas = json::array(), want_channels = json::array(), want_messages = json::array(),
       want_stats = json::array();
  std::set<uint64_t> schema_ids, channel_ids;
  std::map<uint64_t, json> schemas_by_id, channels_by_id;
  for (const auto& r : doc_["records"]) {
    const std::string type = r["type"];
    json f = fields_of(r);
    if (type == "Schema") schemas_by_id.emplace(num(f["id"]), r);
    if (type == "Channel") channels_by_id.emplace(num(f["id"]), r);
    if (type == "Message") want_messages.push_back(r);
    if (type == "Statistics") want_stats.push_back(r);
  }
  for (auto& [id, r] : schemas_by_id) want_schemas.push_back(r);
  for (auto& [id, r] : channels_by_id) want_channels.push_back(r);
  std::stable_sort(want_messages.begin(), want_messages.end(), [](const json& a, const json& b) {
    return num(fields_of(a)["log_time"]) < num(fields_of(b)["log_time"]);
  });

  json got_schemas = json::array(), got_channels = json::array(), got_messages = json::array(),
       got_stats = json::array();
  for (const auto& [id, s] : reader->schemas()) got_schemas.push_back(to_json(s));
  for (const auto& [id, c] : reader->channels()) got_channels.push_back(to_json(c));
  ASSERT_TRUE(reader->read_messages({}, [&](const MessageView& m) {
    got_messages.push_back(
        to_json(Message{m.channel->id, m.sequence, m.log_time, m.publish_time, m.data}));
    return true;
  }));
  if (reader->statistics()) got_stats.push_back(to_json(*reader->statistics()));
  EXPECT_EQ(got_schemas, want_schemas);
  EXPECT_EQ(got_channels, want_channels);
  EXPECT_EQ(got_messages, want_messages);
  EXPECT_EQ(got_stats, want_stats);
  EXPECT_TRUE(check_bytes(corpus_bytes(), GetParam()).empty())
      << check_bytes(corpus_bytes(), GetParam()).front().message;
}

// One test per corpus file (each a ctest entry: three per file would triple the process starts).
TEST_P(Conformance, File) {
  {
    SCOPED_TRACE("writer");
    writer_writes_the_file_byte_for_byte();
  }
  {
    SCOPED_TRACE("streamed reader");
    streamed_reader_reports_the_records();
  }
  {
    SCOPED_TRACE("indexed reader");
    indexed_reader_reports_schemas_channels_messages_statistics();
  }
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

INSTANTIATE_TEST_SUITE_P(Corpus, Conformance, ::testing::ValuesIn(corpus_files()), test_name);

TEST(ConformanceCorpus, IsPresent) {
  // 416 variants per the corpus README; fail loudly rather than pass on an empty corpus.
  EXPECT_EQ(corpus_files().size(), 416u) << "expected 416 .json/.mcap pairs in " << corpus_dir();
}

}  // namespace
}  // namespace semexp::mcap

namespace semexp::mcap {
namespace {

TEST(Sha256, KnownAnswers) {
  // FIPS 180-4 examples: the byte-for-byte check above is only as good as this hash.
  const std::string abc = "abc";
  EXPECT_EQ(test::sha256_hex({reinterpret_cast<const uint8_t*>(abc.data()), abc.size()}),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(test::sha256_hex({}),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const std::string two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(test::sha256_hex({reinterpret_cast<const uint8_t*>(two.data()), two.size()}),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

}  // namespace
}  // namespace semexp::mcap
