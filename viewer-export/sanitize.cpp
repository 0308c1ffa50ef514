#include "viewer-export/sanitize.hpp"

#include <system_error>

namespace semexp::viewer_export {
namespace {

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

}  // namespace

std::string sanitize_name(std::string_view raw, size_t max_length) {
  if (max_length == 0) max_length = 1;
  std::string out;
  out.reserve(std::min(raw.size(), max_length));
  for (char c : raw) {
    const char mapped = is_name_char(c) ? c : '_';
    if (mapped == '_' && (out.empty() || out.back() == '_')) continue;  // collapse, no leading
    out.push_back(mapped);
    if (out.size() >= max_length) break;
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  if (out.empty()) out = "unnamed";
  if (out.size() > max_length) out.resize(max_length);
  return out;
}

bool is_safe_file_name(std::string_view name) {
  if (name.empty() || name.size() > 255 || name.front() == '.') return false;
  if (name.find("..") != std::string_view::npos) return false;
  for (char c : name) {
    if (!is_name_char(c) && c != '.') return false;
  }
  return true;
}

Result<std::filesystem::path> prepare_output_dir(const std::filesystem::path& dir) {
  if (dir.empty()) return error(ErrorCode::kInvalidArgument, "output folder: empty path");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return error(ErrorCode::kIo,
                 "output folder " + dir.string() + ": cannot create: " + ec.message());
  }
  if (!std::filesystem::is_directory(dir, ec)) {
    return error(ErrorCode::kIo, "output folder " + dir.string() + ": not a directory");
  }
  std::filesystem::path canonical = std::filesystem::canonical(dir, ec);
  if (ec) {
    return error(ErrorCode::kIo, "output folder " + dir.string() + ": " + ec.message());
  }
  return canonical;
}

Result<std::filesystem::path> output_path(const std::filesystem::path& canonical_dir,
                                          std::string_view file_name) {
  if (!is_safe_file_name(file_name)) {
    return error(ErrorCode::kInvalidArgument,
                 "output file name '" + sanitize_name(file_name, 255) + "' is not a plain name");
  }
  const std::filesystem::path path = canonical_dir / std::string(file_name);
  std::error_code ec;
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec))) {
    return error(ErrorCode::kInvalidArgument,
                 path.string() + ": exists as a symbolic link; refusing to write through it");
  }
  const std::filesystem::path resolved = std::filesystem::weakly_canonical(path, ec);
  if (ec || resolved.parent_path() != canonical_dir) {
    return error(ErrorCode::kInvalidArgument,
                 path.string() + ": resolves outside the output folder " + canonical_dir.string());
  }
  return resolved;
}

}  // namespace semexp::viewer_export
