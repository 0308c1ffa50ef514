#include "log/inspect.hpp"

#include <algorithm>
#include <filesystem>

#include "log/mcap/check.hpp"
#include "log/topics.hpp"
#include "log/version.hpp"

namespace semexp::log {

std::string input_error(const std::string& file, const Status& status) {
  const std::string name = std::filesystem::path(file).filename().string();
  std::string message = status.message();
  for (const std::string& prefix : {file + ": ", name + ": "}) {
    if (message.rfind(prefix, 0) == 0) {
      message.erase(0, prefix.size());
      break;
    }
  }
  if (message.rfind("byte ", 0) != 0) message = "byte 0: " + message;
  return file + ": " + message;
}

std::string primary_warning(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) {
    const size_t at = w.find(": byte ");
    if (at != std::string::npos && w.compare(at, 9, ": byte 0:") != 0) return w;
  }
  return warnings.empty() ? std::string() : warnings.front();
}

Result<FileSummary> summarize(const mcap::Reader& reader, const std::string& path, bool check) {
  FileSummary s;
  s.name = reader.name();
  s.profile = reader.profile();
  s.library = reader.library();
  s.has_summary = reader.has_summary();
  s.indexed = reader.indexed();
  s.file_size = reader.bytes().size();
  s.warnings = reader.warnings();
  s.schema_count = reader.schemas().size();

  auto metadata = reader.read_metadata();
  if (metadata.is_ok()) {
    s.metadata_count = metadata->size();
    if (s.profile.rfind(kProfilePrefix, 0) == 0) {
      for (const auto& m : *metadata) {
        if (m.name != kMetadataVersion) continue;
        if (auto it = m.metadata.find("format_version"); it != m.metadata.end()) {
          s.format_version = it->second;
        }
        if (auto it = m.metadata.find("writer_version"); it != m.metadata.end()) {
          s.writer_version = it->second;
        }
        if (auto it = m.metadata.find("build"); it != m.metadata.end()) s.build = it->second;
      }
    }
  } else {
    s.warnings.push_back(metadata.status().message());
  }
  if (!s.format_version && s.profile.rfind(kProfilePrefix, 0) == 0) {
    const std::string major = s.profile.substr(kProfilePrefix.size());
    if (!major.empty() &&
        std::all_of(major.begin(), major.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      s.format_version = major + ".0";
    }
  }
  s.attachment_count = reader.attachment_indexes().size();

  std::map<uint16_t, uint64_t> counts;
  const auto stats = reader.statistics();
  if (stats && reader.has_summary()) {
    s.counts_from_statistics = true;
    s.message_count = stats->message_count;
    s.start_ns = stats->message_start_time;
    s.end_ns = stats->message_end_time;
    counts = stats->channel_message_counts;
    s.attachment_count = stats->attachment_count;
    s.metadata_count = stats->metadata_count;
  } else {
    bool first = true;
    Status st = reader.read_messages({}, [&](const mcap::MessageView& m) {
      ++s.message_count;
      ++counts[m.channel->id];
      if (first) {
        s.start_ns = s.end_ns = m.log_time;
        first = false;
      }
      s.start_ns = std::min(s.start_ns, m.log_time);
      s.end_ns = std::max(s.end_ns, m.log_time);
      return true;
    });
    if (!st) s.warnings.push_back(st.message());
  }
  const double span_s = static_cast<double>(s.end_ns - s.start_ns) * 1e-9;
  for (const auto& [id, channel] : reader.channels()) {
    ChannelSummary c;
    c.id = id;
    c.topic = channel.topic;
    c.message_encoding = channel.message_encoding;
    if (auto it = reader.schemas().find(channel.schema_id); it != reader.schemas().end()) {
      c.schema = it->second.name;
      c.schema_encoding = it->second.encoding;
    }
    if (auto it = counts.find(id); it != counts.end()) c.message_count = it->second;
    c.rate_hz = span_s > 0 ? static_cast<double>(c.message_count) / span_s : 0.0;
    s.channels.push_back(std::move(c));
  }
  for (const auto& chunk : reader.chunk_indexes()) {
    ++s.chunk_count;
    ++s.chunks_by_compression[chunk.compression];
    s.compressed_bytes += chunk.compressed_size;
    s.uncompressed_bytes += chunk.uncompressed_size;
  }
  if (s.compressed_bytes > 0) {
    s.compression_ratio =
        static_cast<double>(s.uncompressed_bytes) / static_cast<double>(s.compressed_bytes);
  }
  if (check) {
    for (const auto& p : mcap::check_file(path)) s.problems.push_back(p.message);
  }
  for (const auto& text : s.problems) {
    if (text.find("CRC") != std::string::npos) s.crc_ok = false;
  }
  for (const auto& text : s.warnings) {
    if (text.find("CRC") != std::string::npos) s.crc_ok = false;
  }
  return s;
}

}  // namespace semexp::log
