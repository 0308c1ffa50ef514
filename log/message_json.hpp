#pragma once
// Any MCAP message as JSON text, for `semexp cat` and debugging: protobuf through the schema's
// own FileDescriptorSet (works for any protobuf MCAP file, not just semexp's), JSON passed
// through, other encodings as their size and base64 bytes.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "common/result.hpp"
#include "log/mcap/reader.hpp"
#include "log/protobuf_schema.hpp"

namespace semexp::log {

// What the decoder needs of one message and its channel's schema (an MCAP MessageView has it).
struct EncodedMessage {
  uint16_t schema_id = 0;  // 0: the channel has no schema
  std::string_view schema_name;
  std::string_view schema_encoding;  // "protobuf", "jsonschema", ...
  std::span<const uint8_t> schema_data;
  std::string_view message_encoding;  // "protobuf", "json", ...
  std::span<const uint8_t> data;
};

// Decodes messages of one file, building each schema once (cached by schema id, so use one
// decoder per file). Not thread-safe.
class MessageJsonDecoder {
 public:
  // One JSON value, compact (no newlines):
  // - protobuf: the message with proto field names, default values printed, enums by name,
  //   64-bit integers as strings and bytes as base64 (protobuf's JSON mapping);
  // - json: the message itself, re-serialized compactly;
  // - anything else: {"encoding": ..., "size": N, "base64": ...}.
  // Fails (kBadInput) when the schema does not build or the bytes do not decode.
  Result<std::string> to_json(const EncodedMessage& message);
  Result<std::string> to_json(const mcap::MessageView& view);

 private:
  std::map<uint16_t, Result<std::unique_ptr<DynamicSchema>>> schemas_;
};

// Standard base64 (RFC 4648, with padding).
std::string base64_encode(std::span<const uint8_t> data);

}  // namespace semexp::log
