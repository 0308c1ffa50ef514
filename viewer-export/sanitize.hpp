#pragma once
// File names from untrusted strings (class names come from logs) and paths that never leave
// the output folder.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace semexp::viewer_export {

constexpr size_t kMaxNameComponent = 48;

// Maps `raw` to a non-empty file name component of at most `max_length` (>= 1) bytes drawn from
// [A-Za-z0-9_-]: every other byte (path separators, '.', control characters, NUL, non-ASCII)
// becomes '_', runs of '_' collapse, leading and trailing '_' are dropped. The empty result
// becomes "unnamed". So no result is ".", "..", contains a separator or is a hidden file.
std::string sanitize_name(std::string_view raw, size_t max_length = kMaxNameComponent);

// Whether `name` is a plain file name that output_path() accepts: non-empty, at most 255 bytes,
// only [A-Za-z0-9_.-], not starting with '.', no "..".
bool is_safe_file_name(std::string_view name);

// The folder export writes into: created if missing, returned canonical (symlinks resolved).
Result<std::filesystem::path> prepare_output_dir(const std::filesystem::path& dir);

// `canonical_dir / file_name`, after checking that file_name is safe, that the result's
// canonical form is directly inside canonical_dir and that it is not an existing symlink.
Result<std::filesystem::path> output_path(const std::filesystem::path& canonical_dir,
                                          std::string_view file_name);

}  // namespace semexp::viewer_export
