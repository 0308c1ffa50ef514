#pragma once
// The semexp log format version. The MCAP header profile names the major version
// ("semexp/1"); the metadata record "semexp.version" holds the full version ("1.1"), the
// version of the semexp that wrote the log and its build.
//
// Compatibility rule: a minor version only adds (new channels, new fields, new metadata keys),
// so any reader of the same major reads it; a major version changes the meaning of something
// that exists. A reader refuses a newer major version and reads every older one (with
// tests/data/logs/semexp_v<major>.mcap as the fixture of each released major).

#include <cstdint>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace semexp::log {

struct FormatVersion {
  uint32_t major = 0, minor = 0;
  bool operator==(const FormatVersion&) const = default;
  std::string to_string() const;  // "1.0"
};

// What this build writes, and the newest major it reads.
// 1.1: objects deltas may fuse duplicate objects (SXOD format 2).
inline constexpr FormatVersion kFormatVersion{1, 1};
inline constexpr std::string_view kProfilePrefix = "semexp/";

// "semexp/1".
std::string profile_for(const FormatVersion& v);

// The major version a header profile names: "semexp/<digits>". Fails with kBadInput when the
// profile is not a semexp profile, and with kUnsupported, saying so, when the major version is
// newer than kFormatVersion: "<file>: log format semexp/2 is newer than this semexp reads (up
// to semexp/1); upgrade semexp".
Result<uint32_t> parse_profile(std::string_view file, std::string_view profile);

// "1.0" -> {1, 0}; fails on anything else.
Result<FormatVersion> parse_format_version(std::string_view text);

// This library's version and build ("0.1.0", "g++ 12.2.0 Release").
std::string writer_version();
std::string build_description();

}  // namespace semexp::log
