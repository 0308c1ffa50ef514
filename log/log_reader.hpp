#pragma once
// semexp::log::LogReader: reads a semexp log (log/log_writer.hpp) of this or any older format
// version and refuses a newer major one. Messages come in log-time order from the MCAP reader;
// decode<M>() checks the channel's schema is M before parsing.
//
// Immutable after open: concurrent const calls are safe (decode allocates per call).

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "log/mcap/reader.hpp"
#include "log/version.hpp"
#include "semexp/run_info.pb.h"

namespace semexp::log {

// Which messages to read: topics (empty = all) and log times in [start_ns, end_ns).
struct ReadFilter {
  std::vector<std::string> topics;
  uint64_t start_ns = 0, end_ns = UINT64_MAX;
};

class LogReader {
 public:
  // Opens and checks the profile (see parse_profile: not semexp -> kBadInput, newer major ->
  // kUnsupported), then reads the version and run metadata.
  static Result<LogReader> open(const std::string& path);
  static Result<LogReader> from_mcap(mcap::Reader reader);

  const mcap::Reader& mcap() const { return reader_; }
  const std::string& name() const { return reader_.name(); }
  const std::string& profile() const { return reader_.profile(); }
  // The full format version ("semexp.version" metadata; the profile's major with minor 0 when
  // the record is missing).
  FormatVersion format_version() const { return version_; }
  const std::string& writer_version() const { return run_.writer_version(); }
  const std::string& build() const { return run_.build(); }
  // The run's identity and configuration ("semexp.run" metadata; empty fields when missing).
  const semexp::RunInfo& run_info() const { return run_; }

  // Topics with at least one channel, sorted.
  std::vector<std::string> topics() const;

  // Messages in log-time order; return false from the callback to stop.
  Status read(const ReadFilter& filter,
              const std::function<bool(const mcap::MessageView&)>& on_message) const;

  // The message as M, after checking the channel is protobuf with schema M's full name
  // (kInvalidArgument otherwise) and that the bytes parse (kBadInput otherwise).
  template <class M>
  Result<M> decode(const mcap::MessageView& view) const {
    if (Status s = check_schema(view, M::descriptor()->full_name()); !s) return s;
    M m;
    if (view.data.size() > static_cast<size_t>(INT32_MAX) ||
        !m.ParseFromArray(view.data.data(), static_cast<int>(view.data.size()))) {
      return parse_error(view, M::descriptor()->full_name());
    }
    return m;
  }

 private:
  explicit LogReader(mcap::Reader reader) : reader_(std::move(reader)) {}
  Status check_schema(const mcap::MessageView& view, const std::string& full_name) const;
  Status parse_error(const mcap::MessageView& view, const std::string& full_name) const;

  mcap::Reader reader_;
  FormatVersion version_;
  semexp::RunInfo run_;
};

}  // namespace semexp::log
