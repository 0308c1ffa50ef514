#pragma once
// Protobuf schemas as MCAP stores them: a serialized google.protobuf.FileDescriptorSet holding
// the message's file and every file it imports, so that any tool can decode the messages
// without our .proto files (MCAP's "protobuf" schema encoding).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace google::protobuf {
class Descriptor;
class DescriptorPool;
class Message;
}  // namespace google::protobuf

namespace semexp::log {

// The FileDescriptorSet of `descriptor`'s file and its transitive imports, each file once,
// imports before the files that import them (a deterministic order: depth first, in import
// order). Serialized deterministically.
std::string file_descriptor_set(const google::protobuf::Descriptor& descriptor);

// A message type rebuilt from a FileDescriptorSet read from a file (untrusted): owns its own
// descriptor pool. Well-known google/protobuf/*.proto files missing from the set are taken from
// the ones compiled into libprotobuf, as other tools do. Not thread-safe.
class DynamicSchema {
 public:
  // Fails (kBadInput, with protobuf's reason) if the set does not parse, its files conflict or
  // do not build, or it does not define `message_name` (the MCAP schema name, e.g.
  // "foxglove.RawImage").
  static Result<std::unique_ptr<DynamicSchema>> build(std::string_view message_name,
                                                      std::span<const uint8_t> descriptor_set);
  ~DynamicSchema();
  DynamicSchema(const DynamicSchema&) = delete;
  DynamicSchema& operator=(const DynamicSchema&) = delete;

  const google::protobuf::Descriptor& descriptor() const { return *descriptor_; }
  // Parses one message (kBadInput when the bytes are not a valid encoding of the type).
  Result<std::unique_ptr<google::protobuf::Message>> parse(std::span<const uint8_t> data) const;

 private:
  struct Impl;
  explicit DynamicSchema(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  const google::protobuf::Descriptor* descriptor_ = nullptr;
};

// Protobuf reports some parse problems (invalid UTF-8 in a string field, descriptor errors) on
// stderr through its logging; command-line tools that print their own errors call this once to
// discard those messages. Process-wide.
void silence_protobuf_logging();

}  // namespace semexp::log
