#include "log/log_reader.hpp"

#include <set>

#include "log/run_info.hpp"
#include "log/topics.hpp"

namespace semexp::log {

Result<LogReader> LogReader::open(const std::string& path) {
  auto reader = mcap::Reader::open(path);
  if (!reader.is_ok()) return reader.status();
  return from_mcap(std::move(reader.value()));
}

Result<LogReader> LogReader::from_mcap(mcap::Reader reader) {
  auto major = parse_profile(reader.name(), reader.profile());
  if (!major.is_ok()) return major.status();
  LogReader log(std::move(reader));
  log.version_ = {*major, 0};
  auto metadata = log.reader_.read_metadata();
  if (!metadata.is_ok()) return metadata.status();
  // Format 1 has exactly these two records; later minor versions may add others.
  for (const auto& record : *metadata) {
    if (record.name == kMetadataVersion) {
      auto it = record.metadata.find("format_version");
      if (it != record.metadata.end()) {
        auto v = parse_format_version(it->second);
        if (!v.is_ok()) {
          return error(ErrorCode::kBadInput,
                       log.name() + ": metadata semexp.version: " + v.status().message());
        }
        if (v->major != *major) {
          return error(ErrorCode::kBadInput, log.name() + ": metadata semexp.version says format " +
                                                 v->to_string() + " but the profile is " +
                                                 log.profile());
        }
        log.version_ = *v;
      }
    } else if (record.name == kMetadataRun) {
      auto run = parse_run_metadata(record.metadata);
      if (!run.is_ok())
        return error(ErrorCode::kBadInput, log.name() + ": " + run.status().message());
      log.run_ = std::move(run.value());
    }
  }
  for (const auto& record : *metadata) {
    if (record.name != kMetadataVersion) continue;
    // The version record is authoritative for the writer's identity.
    if (auto it = record.metadata.find("writer_version"); it != record.metadata.end()) {
      log.run_.set_writer_version(it->second);
    }
    if (auto it = record.metadata.find("build"); it != record.metadata.end()) {
      log.run_.set_build(it->second);
    }
  }
  log.run_.set_format_version(log.version_.to_string());
  return log;
}

std::vector<std::string> LogReader::topics() const {
  std::set<std::string> topics;
  for (const auto& [id, channel] : reader_.channels()) topics.insert(channel.topic);
  return {topics.begin(), topics.end()};
}

Status LogReader::read(const ReadFilter& filter,
                       const std::function<bool(const mcap::MessageView&)>& on_message) const {
  mcap::Reader::ReadOptions options;
  options.topics = filter.topics;
  options.start = filter.start_ns;
  options.end = filter.end_ns;
  return reader_.read_messages(options, on_message);
}

Status LogReader::check_schema(const mcap::MessageView& view, const std::string& full_name) const {
  const std::string where = name() + ": " + view.channel->topic + ": ";
  if (view.channel->message_encoding != "protobuf" || view.schema == nullptr ||
      view.schema->encoding != "protobuf") {
    return error(ErrorCode::kInvalidArgument, where + "not a protobuf channel (message encoding '" +
                                                  view.channel->message_encoding + "')");
  }
  if (view.schema->name != full_name) {
    return error(ErrorCode::kInvalidArgument,
                 where + "schema " + view.schema->name + " is not " + full_name);
  }
  return Status::ok();
}

Status LogReader::parse_error(const mcap::MessageView& view, const std::string& full_name) const {
  return error(ErrorCode::kBadInput, name() + ": " + view.channel->topic +
                                         ": message at log time " + std::to_string(view.log_time) +
                                         " is not a valid " + full_name);
}

}  // namespace semexp::log
