#include "log/version.hpp"

#include <charconv>

#ifndef SEMEXP_LOG_WRITER_VERSION
#define SEMEXP_LOG_WRITER_VERSION "unknown"
#endif
#ifndef SEMEXP_LOG_BUILD_TYPE
#define SEMEXP_LOG_BUILD_TYPE "unknown"
#endif

namespace semexp::log {
namespace {

bool parse_u32(std::string_view s, uint32_t* out) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

}  // namespace

std::string FormatVersion::to_string() const {
  return std::to_string(major) + "." + std::to_string(minor);
}

std::string profile_for(const FormatVersion& v) {
  return std::string(kProfilePrefix) + std::to_string(v.major);
}

Result<uint32_t> parse_profile(std::string_view file, std::string_view profile) {
  uint32_t major = 0;
  if (profile.substr(0, kProfilePrefix.size()) != kProfilePrefix ||
      !parse_u32(profile.substr(kProfilePrefix.size()), &major)) {
    return error(ErrorCode::kBadInput, std::string(file) + ": not a semexp log (profile '" +
                                           std::string(profile) + "', expected " +
                                           profile_for(kFormatVersion) + ")");
  }
  if (major > kFormatVersion.major) {
    return error(ErrorCode::kUnsupported, std::string(file) + ": log format " +
                                              std::string(profile) +
                                              " is newer than this semexp reads (up to " +
                                              profile_for(kFormatVersion) + "); upgrade semexp");
  }
  return major;
}

Result<FormatVersion> parse_format_version(std::string_view text) {
  const size_t dot = text.find('.');
  FormatVersion v;
  if (dot == std::string_view::npos || !parse_u32(text.substr(0, dot), &v.major) ||
      !parse_u32(text.substr(dot + 1), &v.minor)) {
    return error(ErrorCode::kBadInput,
                 "format version '" + std::string(text) + "' is not <major>.<minor>");
  }
  return v;
}

std::string writer_version() { return SEMEXP_LOG_WRITER_VERSION; }

std::string build_description() {
#if defined(__clang__)
  std::string compiler = "clang++ " __clang_version__;
#elif defined(__GNUC__)
  std::string compiler = "g++ " __VERSION__;
#else
  std::string compiler = "unknown compiler";
#endif
  while (!compiler.empty() && compiler.back() == ' ') compiler.pop_back();
  return compiler + " " SEMEXP_LOG_BUILD_TYPE;
}

}  // namespace semexp::log
