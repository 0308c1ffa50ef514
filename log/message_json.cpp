#include "log/message_json.hpp"

#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>

#include <nlohmann/json.hpp>

#include "common/json_parse.hpp"

namespace semexp::log {

std::string base64_encode(std::span<const uint8_t> data) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= data.size(); i += 3) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8) | data[i + 2];
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (i + 1 == data.size()) {
    const uint32_t v = uint32_t{data[i]} << 16;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out += "==";
  } else if (i + 2 == data.size()) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back('=');
  }
  return out;
}

Result<std::string> MessageJsonDecoder::to_json(const mcap::MessageView& view) {
  EncodedMessage m;
  if (view.schema != nullptr) {
    m.schema_id = view.schema->id;
    m.schema_name = view.schema->name;
    m.schema_encoding = view.schema->encoding;
    m.schema_data = view.schema->data;
  }
  m.message_encoding = view.channel->message_encoding;
  m.data = view.data;
  return to_json(m);
}

Result<std::string> MessageJsonDecoder::to_json(const EncodedMessage& m) {
  if (m.message_encoding == "protobuf") {
    if (m.schema_id == 0 || m.schema_encoding != "protobuf") {
      return error(ErrorCode::kBadInput, "protobuf message without a protobuf schema");
    }
    auto it = schemas_.find(m.schema_id);
    if (it == schemas_.end()) {
      it = schemas_.emplace(m.schema_id, DynamicSchema::build(m.schema_name, m.schema_data)).first;
    }
    if (!it->second.is_ok()) return it->second.status();
    auto message = it->second.value()->parse(m.data);
    if (!message.is_ok()) return message.status();
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    options.always_print_primitive_fields = true;
    std::string out;
    const auto status = google::protobuf::util::MessageToJsonString(**message, &out, options);
    if (!status.ok()) {
      return error(ErrorCode::kBadInput,
                   "message does not convert to JSON: " + std::string(status.message()));
    }
    return out;
  }
  if (m.message_encoding == "json") {
    const auto* begin = reinterpret_cast<const char*>(m.data.data());
    auto j = parse_json(std::string_view(begin, m.data.size()), "json message");
    if (!j) return j.status();
    return j->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  nlohmann::json j;
  j["encoding"] = std::string(m.message_encoding);
  j["size"] = m.data.size();
  j["base64"] = base64_encode(m.data);
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace semexp::log
