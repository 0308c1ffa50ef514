#include "log/log_writer.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/message.h>

#include <climits>

#include "log/protobuf_schema.hpp"
#include "log/run_info.hpp"
#include "log/topics.hpp"

namespace semexp::log {
namespace pb = google::protobuf;

Status LogWriterOptions::validate() const {
  if (chunk_size == 0) {
    return error(ErrorCode::kInvalidArgument, "LogWriterOptions.chunk_size: must be > 0");
  }
  if (compression == mcap::Compression::kZstd &&
      (compression_level < -7 || compression_level > 22)) {
    return error(ErrorCode::kInvalidArgument,
                 "LogWriterOptions.compression_level: zstd levels are -7 to 22, got " +
                     std::to_string(compression_level));
  }
  if (compression == mcap::Compression::kLz4 && (compression_level < 0 || compression_level > 12)) {
    return error(ErrorCode::kInvalidArgument,
                 "LogWriterOptions.compression_level: lz4 levels are 0 (fast) to 12 (LZ4HC), got " +
                     std::to_string(compression_level));
  }
  return Status::ok();
}

LogWriter::LogWriter(std::unique_ptr<mcap::Writer> writer) : writer_(std::move(writer)) {}

LogWriter::~LogWriter() {
  // The destructor cannot report failure; callers that care call close() themselves.
  (void)close();
}

Result<std::unique_ptr<LogWriter>> LogWriter::open(const std::string& path,
                                                   const LogWriterOptions& options,
                                                   const RunHeader& header) {
  if (Status s = options.validate(); !s) return s;
  mcap::WriterOptions mo;
  mo.profile = profile_for(kFormatVersion);
  mo.library = "semexp " + header.writer_version;
  mo.compression = options.compression;
  mo.compression_level = options.compression_level;
  mo.chunk_size = options.chunk_size;
  mo.flush_interval_ns = options.flush_interval_ns;
  auto writer = mcap::Writer::open(path, mo);
  if (!writer.is_ok()) return writer.status();
  std::unique_ptr<LogWriter> log(new LogWriter(std::move(writer.value())));
  if (Status s = log->write_metadata(std::string(kMetadataVersion),
                                     {{"format_version", kFormatVersion.to_string()},
                                      {"writer_version", header.writer_version},
                                      {"build", header.build}});
      !s) {
    return s;
  }
  if (Status s = log->write_metadata(std::string(kMetadataRun), run_metadata(header)); !s) {
    return s;
  }
  return log;
}

Result<LogWriter::Topic*> LogWriter::topic_for(std::string_view topic, const pb::Descriptor& type) {
  auto it = topics_.find(topic);
  if (it != topics_.end()) {
    if (it->second.type != &type) {
      return error(ErrorCode::kInvalidArgument, "topic " + std::string(topic) + " carries " +
                                                    it->second.type->full_name() + ", not " +
                                                    type.full_name());
    }
    return &it->second;
  }
  uint16_t schema_id = 0;
  if (auto s = schema_ids_.find(type.full_name()); s != schema_ids_.end()) {
    schema_id = s->second;
  } else {
    const std::string set = file_descriptor_set(type);
    auto id = writer_->add_schema(type.full_name(), "protobuf",
                                  std::vector<uint8_t>(set.begin(), set.end()));
    if (!id.is_ok()) return id.status();
    schema_id = *id;
    schema_ids_.emplace(type.full_name(), schema_id);
  }
  auto channel = writer_->add_channel(schema_id, std::string(topic), "protobuf");
  if (!channel.is_ok()) return channel.status();
  Topic t;
  t.channel_id = *channel;
  t.type = &type;
  return &topics_.emplace(std::string(topic), t).first->second;
}

Status LogWriter::write(std::string_view topic, uint64_t log_time_ns, const pb::Message& msg) {
  return write(topic, log_time_ns, log_time_ns, msg);
}

Status LogWriter::write(std::string_view topic, uint64_t log_time_ns, uint64_t publish_time_ns,
                        const pb::Message& msg) {
  if (closed_) return error(ErrorCode::kInvalidArgument, "LogWriter: write after close");
  auto t = topic_for(topic, *msg.GetDescriptor());
  if (!t.is_ok()) return t.status();
  const size_t size = msg.ByteSizeLong();
  if (size > static_cast<size_t>(INT_MAX)) {
    return error(ErrorCode::kInvalidArgument, "topic " + std::string(topic) + ": message of " +
                                                  std::to_string(size) +
                                                  " bytes exceeds protobuf's 2 GiB limit");
  }
  buffer_.resize(size);
  {
    pb::io::ArrayOutputStream stream(buffer_.data(), static_cast<int>(size));
    pb::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    msg.SerializeWithCachedSizes(&coded);
    if (coded.HadError()) {
      return error(ErrorCode::kInternal, "topic " + std::string(topic) + ": serialization failed");
    }
  }
  Topic& topic_state = **t;
  const auto* bytes = reinterpret_cast<const uint8_t*>(buffer_.data());
  Status s = writer_->write_message(topic_state.channel_id, topic_state.next_sequence, log_time_ns,
                                    publish_time_ns, {bytes, size});
  if (s) ++topic_state.next_sequence;
  return s;
}

Status LogWriter::write_metadata(std::string name, std::map<std::string, std::string> metadata) {
  if (closed_) return error(ErrorCode::kInvalidArgument, "LogWriter: write after close");
  return writer_->write_metadata(std::move(name), std::move(metadata));
}

Status LogWriter::write_attachment(std::string name, std::string media_type, uint64_t log_time_ns,
                                   std::span<const uint8_t> data) {
  if (closed_) return error(ErrorCode::kInvalidArgument, "LogWriter: write after close");
  return writer_->write_attachment(log_time_ns, log_time_ns, std::move(name), std::move(media_type),
                                   data);
}

Status LogWriter::flush() {
  if (closed_) return error(ErrorCode::kInvalidArgument, "LogWriter: flush after close");
  return writer_->flush();
}

Status LogWriter::close() {
  if (closed_) return Status::ok();
  closed_ = true;
  return writer_->close();
}

uint64_t LogWriter::message_count(std::string_view topic) const {
  auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.next_sequence;
}

}  // namespace semexp::log
