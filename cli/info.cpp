// semexp info FILE [--json]: what an MCAP file holds (any MCAP file, semexp's or not).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/verb.hpp"
#include "log/inspect.hpp"
#include "log/mcap/reader.hpp"

namespace semexp::cli {
namespace {

std::string seconds(uint64_t ns) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%llu.%09llu", static_cast<unsigned long long>(ns / 1000000000u),
                static_cast<unsigned long long>(ns % 1000000000u));
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

nlohmann::json to_json(const log::FileSummary& s) {
  using nlohmann::json;
  json j;
  j["file"] = s.name;
  j["file_size"] = s.file_size;
  j["profile"] = s.profile;
  j["library"] = s.library;
  j["format_version"] = s.format_version ? json(*s.format_version) : json(nullptr);
  if (s.writer_version) j["writer_version"] = *s.writer_version;
  if (s.build) j["build"] = *s.build;
  j["message_count"] = s.message_count;
  j["start_ns"] = s.start_ns;
  j["end_ns"] = s.end_ns;
  j["duration_ns"] = s.end_ns - s.start_ns;
  j["channels"] = json::array();
  for (const auto& c : s.channels) {
    j["channels"].push_back({{"id", c.id},
                             {"topic", c.topic},
                             {"schema", c.schema},
                             {"schema_encoding", c.schema_encoding},
                             {"message_encoding", c.message_encoding},
                             {"message_count", c.message_count},
                             {"rate_hz", c.rate_hz}});
  }
  j["schema_count"] = s.schema_count;
  j["chunk_count"] = s.chunk_count;
  j["chunks_by_compression"] = json::object();
  for (const auto& [codec, n] : s.chunks_by_compression) {
    j["chunks_by_compression"][codec.empty() ? "none" : codec] = n;
  }
  j["compressed_bytes"] = s.compressed_bytes;
  j["uncompressed_bytes"] = s.uncompressed_bytes;
  j["compression_ratio"] = s.compression_ratio;
  j["attachment_count"] = s.attachment_count;
  j["metadata_count"] = s.metadata_count;
  j["has_summary"] = s.has_summary;
  j["indexed"] = s.indexed;
  j["crc_ok"] = s.crc_ok;
  j["problems"] = s.problems;
  j["warnings"] = s.warnings;
  return j;
}

void print_text(const log::FileSummary& s) {
  std::cout << "file:          " << s.name << " (" << s.file_size << " bytes)\n";
  std::cout << "profile:       " << (s.profile.empty() ? "(none)" : s.profile);
  if (s.format_version) std::cout << ", format " << *s.format_version;
  std::cout << "\n";
  if (s.writer_version || s.build) {
    std::cout << "written by:    semexp " << s.writer_version.value_or("?") << " ("
              << s.build.value_or("?") << ")\n";
  }
  std::cout << "library:       " << s.library << "\n";
  std::cout << "messages:      " << s.message_count
            << (s.counts_from_statistics ? "" : " (counted; no statistics record)") << "\n";
  if (s.message_count > 0) {
    std::cout << "start:         " << seconds(s.start_ns) << " s\n";
    std::cout << "end:           " << seconds(s.end_ns) << " s\n";
    std::cout << "duration:      " << seconds(s.end_ns - s.start_ns) << " s\n";
  }
  std::cout << "chunks:        " << s.chunk_count;
  if (s.chunk_count > 0) {
    std::cout << " (";
    bool first = true;
    for (const auto& [codec, n] : s.chunks_by_compression) {
      std::cout << (first ? "" : ", ") << n << " " << (codec.empty() ? "none" : codec);
      first = false;
    }
    std::cout << "), compression ratio " << fixed(s.compression_ratio, 2) << " ("
              << s.uncompressed_bytes << " -> " << s.compressed_bytes << " bytes)";
  }
  std::cout << "\n";
  std::cout << "attachments:   " << s.attachment_count << "\n";
  std::cout << "metadata:      " << s.metadata_count << "\n";
  std::cout << "index:         " << (s.has_summary ? "summary" : "no summary")
            << (s.indexed ? ", indexed" : ", linear scan") << "\n";
  std::cout << "crc:           " << (s.crc_ok ? "ok" : "MISMATCH") << "\n";
  if (!s.problems.empty()) {
    std::cout << "problems:      " << s.problems.size() << " (semexp doctor lists them)\n";
  }
  std::cout << "channels:      " << s.channels.size() << "\n";
  // Names as a terminal shows them: control characters (a tab, an escape sequence in a topic
  // another tool wrote) as \xNN, so they cannot break the table or the terminal.
  // So are the bidirectional controls (U+202A..U+202E, U+2066..U+2069), which reorder the
  // text around them. Columns are aligned by code points.
  auto shown = [](const std::string& t) {
    std::string out;
    for (size_t i = 0; i < t.size(); ++i) {
      const auto u = static_cast<unsigned char>(t[i]);
      const auto next = [&](size_t k) {
        return i + k < t.size() ? static_cast<unsigned char>(t[i + k]) : 0;
      };
      char buf[12];
      if (u < 0x20 || u == 0x7F) {
        std::snprintf(buf, sizeof buf, "\\x%02X", u);
        out += buf;
      } else if (u == 0xE2 && ((next(1) == 0x80 && next(2) >= 0xAA && next(2) <= 0xAE) ||
                               (next(1) == 0x81 && next(2) >= 0xA6 && next(2) <= 0xA9))) {
        std::snprintf(buf, sizeof buf, "\\u%04X",
                      unsigned(0x2000 + ((next(1) & 0x3F) << 6) + (next(2) & 0x3F)));
        out += buf;
        i += 2;
      } else {
        out += t[i];
      }
    }
    return out;
  };
  auto width = [](const std::string& t) {
    return size_t(std::count_if(t.begin(), t.end(), [](char ch) {
      return (static_cast<unsigned char>(ch) & 0xC0) != 0x80;
    }));
  };
  size_t topic_w = 5, schema_w = 6, encoding_w = 8;
  for (const auto& c : s.channels) {
    topic_w = std::max(topic_w, width(shown(c.topic)));
    schema_w = std::max(schema_w, width(shown(c.schema)));
    encoding_w = std::max(encoding_w, width(shown(c.message_encoding)));
  }
  auto pad = [&](const std::string& t, size_t w) {
    const size_t n = width(t);
    return t + std::string(w > n ? w - n : 1, ' ');
  };
  std::cout << "  " << pad("id", 5) << pad("topic", topic_w + 2) << pad("schema", schema_w + 2)
            << pad("encoding", encoding_w + 2) << pad("messages", 10) << "rate (Hz)\n";
  for (const auto& c : s.channels) {
    std::cout << "  " << pad(std::to_string(c.id), 5) << pad(shown(c.topic), topic_w + 2)
              << pad(c.schema.empty() ? "-" : shown(c.schema), schema_w + 2)
              << pad(shown(c.message_encoding), encoding_w + 2)
              << pad(std::to_string(c.message_count), 10) << fixed(c.rate_hz, 2) << "\n";
  }
}

const VerbRegistrar kInfo{
    Verb{"info", "Show what an MCAP log holds: profile, version, time span, channels, chunks, CRCs",
         [](CLI::App& sub) -> std::function<int()> {
           auto file = std::make_shared<std::string>();
           auto json = std::make_shared<bool>(false);
           sub.add_option("FILE", *file, "MCAP file")->required();
           sub.add_flag("--json", *json, "Print one JSON object");
           return [file, json]() -> int {
             auto reader = mcap::Reader::open(*file);
             if (!reader.is_ok()) {
               std::cerr << "semexp: " << log::input_error(*file, reader.status()) << "\n";
               return kExitBadInput;
             }
             auto summary = log::summarize(*reader, *file, /*check=*/true);
             if (!summary.is_ok()) {
               std::cerr << "semexp: " << log::input_error(*file, summary.status()) << "\n";
               return kExitBadInput;
             }
             if (*json) {
               std::cout << to_json(*summary).dump(-1, ' ', false,
                                                   nlohmann::json::error_handler_t::replace)
                         << "\n";
             } else {
               print_text(*summary);
             }
             // A damaged file is still described as far as it can be read, and said so.
             if (summary->warnings.empty()) return kExitOk;
             std::cerr << "semexp: "
                       << log::input_error(*file, Status(ErrorCode::kBadInput,
                                                         log::primary_warning(summary->warnings)))
                       << "\n";
             return kExitBadInput;
           };
         }}};

}  // namespace
}  // namespace semexp::cli
