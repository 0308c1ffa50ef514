#pragma once
// semexp::log::LogWriter: a run's log. An MCAP file with header profile "semexp/1", the
// metadata records "semexp.version" and "semexp.run" (log/topics.hpp), and one protobuf
// channel per topic: the first write to a topic registers the message's schema (its
// FileDescriptorSet, schema name = the message's full name) and the channel.
//
// Deterministic: the same calls give the same message bytes (deterministic protobuf
// serialization, per-channel sequence numbers from 0) and, with flush_interval_ns = 0, the same
// file bytes. Crash safety is the MCAP writer's: after flush() (and after every chunk the size
// or time bound closes) everything written so far survives a SIGKILL.
//
// Not thread-safe: one thread writes.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "common/result.hpp"
#include "log/mcap/writer.hpp"
#include "log/version.hpp"

namespace google::protobuf {
class Descriptor;
class Message;
}  // namespace google::protobuf

namespace semexp::log {

struct LogWriterOptions {
  mcap::Compression compression = mcap::Compression::kZstd;
  int compression_level = 1;
  uint64_t chunk_size = 4 << 20;  // uncompressed bytes per chunk
  // A chunk is closed at least this often (steady clock), bounding what a crash loses; 0 = only
  // by size and flush() (reproducible chunking, for fixtures and tests).
  uint64_t flush_interval_ns = 1'000'000'000;
  Status validate() const;
};

// What the run is; stored in metadata "semexp.run" (the fields of semexp.RunInfo).
struct RunHeader {
  std::string writer_version = log::writer_version();
  std::string build = log::build_description();
  std::string config_yaml;           // the resolved configuration of the run
  std::string pipeline_config_yaml;  // the pipeline's, for replay
  uint64_t seed = 0;
  std::string method;                  // "semantic" or "classic"
  std::string scene_name;              // ground-truth scene (simulated runs)
  std::string scene_sha256;            // hex
  std::string scene_instances_sha256;  // hex, the instance table's file (see RunInfo)
  std::string source;                  // "sim", "tum:<sequence>", a flight id
};

class LogWriter {
 public:
  // Creates (truncates) `path`, writes the header and the two metadata records.
  static Result<std::unique_ptr<LogWriter>> open(const std::string& path,
                                                 const LogWriterOptions& options,
                                                 const RunHeader& header);
  ~LogWriter();  // closes
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // Appends `message` to `topic` (publish time = log time). A topic carries one message type:
  // writing another type to it fails with kInvalidArgument.
  Status write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& msg);
  Status write(std::string_view topic, uint64_t log_time_ns, uint64_t publish_time_ns,
               const google::protobuf::Message& msg);

  Status write_metadata(std::string name, std::map<std::string, std::string> metadata);
  Status write_attachment(std::string name, std::string media_type, uint64_t log_time_ns,
                          std::span<const uint8_t> data);

  // Closes the open chunk and syncs the file.
  Status flush();
  // Writes the summary and footer; idempotent.
  Status close();

  // Messages written per topic so far.
  uint64_t message_count(std::string_view topic) const;

 private:
  struct Topic {
    uint16_t channel_id = 0;
    const google::protobuf::Descriptor* type = nullptr;
    uint32_t next_sequence = 0;
  };
  explicit LogWriter(std::unique_ptr<mcap::Writer> writer);
  Result<Topic*> topic_for(std::string_view topic, const google::protobuf::Descriptor& type);

  std::unique_ptr<mcap::Writer> writer_;
  std::map<std::string, Topic, std::less<>> topics_;
  std::map<std::string, uint16_t> schema_ids_;  // by message full name
  std::string buffer_;
  bool closed_ = false;
};

}  // namespace semexp::log
