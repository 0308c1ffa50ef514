#pragma once
// What `semexp info` reports about any MCAP file (semexp's or not): profile, format version,
// time span, channels with counts and rates, chunks and compression, CRC state.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "log/mcap/reader.hpp"

namespace semexp::log {

struct ChannelSummary {
  uint16_t id = 0;
  std::string topic, schema, schema_encoding, message_encoding;
  uint64_t message_count = 0;
  double rate_hz = 0;  // message_count over the file's time span (0 for a span of 0)
};

struct FileSummary {
  std::string name, profile, library;
  // For semexp profiles: "1.0" (from the semexp.version metadata, else "<major>.0").
  std::optional<std::string> format_version;
  std::optional<std::string> writer_version, build;
  uint64_t message_count = 0;
  uint64_t start_ns = 0, end_ns = 0;     // 0, 0 without messages
  std::vector<ChannelSummary> channels;  // by channel id
  uint64_t schema_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::map<std::string, uint64_t> chunks_by_compression;  // "" = uncompressed
  uint64_t compressed_bytes = 0, uncompressed_bytes = 0;  // over all chunks
  double compression_ratio = 1.0;                         // uncompressed / compressed
  bool has_summary = false, indexed = false;
  bool counts_from_statistics = false;  // false: counted by reading every message
  // CRC state and other structural problems (check_file), and the reader's warnings.
  bool crc_ok = true;
  std::vector<std::string> problems;
  std::vector<std::string> warnings;
  uint64_t file_size = 0;
};

// Summarises an opened file. With `check` the whole file is verified (check_file); counts come
// from the Statistics record when the file has one, else from reading every message.
Result<FileSummary> summarize(const mcap::Reader& reader, const std::string& path, bool check);

// The one-line error of a CLI verb for bad input: "FILE: byte N: reason" (the status message
// when it already names the file and a byte, else with "byte 0" for errors without a position,
// such as a missing file).
std::string input_error(const std::string& file, const Status& status);

// The one stderr line for a file the reader could only partly read: its most specific warning
// (one with a byte offset past the magic), else the first.
std::string primary_warning(const std::vector<std::string>& warnings);

}  // namespace semexp::log
