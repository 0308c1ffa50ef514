#pragma once
// A small PLY reader (ASCII, binary little- and big-endian) for the scene loaders: every
// element and property of the header, values widened to double (scalars) or int64 (list
// items). Bad input is reported with the file, the element and the row, never a crash: every
// read is checked against the bytes that remain.

#include <cstdint>
#include <string>
#include <vector>

#include "common/result.hpp"

namespace semexp::sim {

struct PlyProperty {
  std::string name;
  bool is_list = false;
  std::string type;        // scalar type, or the list's item type
  std::string count_type;  // list count type (lists only)
  // Scalars: one value per row. Lists: items flattened, with offsets (size rows + 1).
  std::vector<double> values;
  std::vector<int64_t> items;
  std::vector<uint64_t> offsets;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  const PlyProperty* property(const std::string& name) const;
};

struct PlyFile {
  std::string format;  // "ascii", "binary_little_endian", "binary_big_endian"
  std::vector<std::string> comments;
  std::vector<PlyElement> elements;
  const PlyElement* element(const std::string& name) const;
};

// Parses `bytes`; `label` (usually the file name) prefixes every error message.
Result<PlyFile> parse_ply(const std::string& bytes, const std::string& label);
// Parses only the header (elements and properties, no values).
Result<PlyFile> parse_ply_header(const std::string& bytes, const std::string& label);

}  // namespace semexp::sim
