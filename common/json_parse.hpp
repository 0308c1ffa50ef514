#pragma once
// JSON from outside the program (metrics files, scene manifests, glTF, class maps, JSON-encoded
// log messages): nlohmann's serialiser and copies recurse once per level of nesting, so a text
// nested hundreds of thousands of levels deep would overflow the stack. Such a text is refused
// before it is parsed; no real file comes near the limit.
#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

#include "common/result.hpp"

namespace semexp {

inline constexpr size_t kMaxJsonDepth = 512;

// The deepest nesting of arrays and objects in `text` (strings skipped, escapes honoured).
inline size_t json_nesting_depth(std::string_view text) {
  size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

// Parses `text`; errors name `name`. Json is nlohmann::json or nlohmann::ordered_json.
template <class Json = nlohmann::json>
Result<Json> parse_json(std::string_view text, const std::string& name) {
  if (json_nesting_depth(text) > kMaxJsonDepth) {
    return Status(ErrorCode::kBadInput,
                  name + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  Json j = Json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status(ErrorCode::kBadInput, name + ": not valid JSON");
  return j;
}

}  // namespace semexp
