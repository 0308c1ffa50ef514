#include "sim/ply.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace semexp::sim {
namespace {

// Byte size of a PLY scalar type (both the old and the sized names), 0 if unknown.
int type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool is_integer_type(const std::string& t) {
  return t != "float" && t != "float32" && t != "double" && t != "float64";
}

template <typename T>
T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

double decode(const std::string& t, const char* p, bool swap) {
  if (t == "char" || t == "int8") return load<int8_t>(p, false);
  if (t == "uchar" || t == "uint8") return load<uint8_t>(p, false);
  if (t == "short" || t == "int16") return load<int16_t>(p, swap);
  if (t == "ushort" || t == "uint16") return load<uint16_t>(p, swap);
  if (t == "int" || t == "int32") return load<int32_t>(p, swap);
  if (t == "uint" || t == "uint32") return load<uint32_t>(p, swap);
  if (t == "float" || t == "float32") return load<float>(p, swap);
  return load<double>(p, swap);
}

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string tok;
  while (in >> tok) out.push_back(tok);
  return out;
}

struct Header {
  PlyFile file;
  size_t data_offset = 0;
};

Result<Header> read_header(const std::string& bytes, const std::string& label) {
  auto fail = [&](const std::string& what) {
    return Status(ErrorCode::kBadInput, label + ": " + what);
  };
  if (bytes.size() < 4 || bytes.compare(0, 3, "ply") != 0 ||
      (bytes[3] != '\n' && bytes[3] != '\r')) {
    return fail("not a PLY file (no 'ply' magic line)");
  }
  Header h;
  size_t pos = 0;
  int line_no = 0;
  bool ended = false;
  while (pos < bytes.size()) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) break;
    std::string line = bytes.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol + 1;
    ++line_no;
    const auto tok = split_ws(line);
    const std::string where = "header line " + std::to_string(line_no);
    if (line_no == 1) continue;  // "ply"
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") {
      h.file.comments.push_back(line.size() > 8 ? line.substr(8) : "");
    } else if (tok[0] == "format") {
      if (tok.size() != 3 || (tok[1] != "ascii" && tok[1] != "binary_little_endian" &&
                              tok[1] != "binary_big_endian")) {
        return fail(where + ": unsupported format '" + line + "'");
      }
      if (tok[2] != "1.0") return fail(where + ": unsupported PLY version '" + tok[2] + "'");
      h.file.format = tok[1];
    } else if (tok[0] == "element") {
      if (tok.size() != 3) return fail(where + ": malformed element line");
      PlyElement e;
      e.name = tok[1];
      for (const auto& other : h.file.elements) {
        if (other.name == e.name) return fail(where + ": element '" + e.name + "' again");
      }
      const auto r = std::from_chars(tok[2].data(), tok[2].data() + tok[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != tok[2].data() + tok[2].size()) {
        return fail(where + ": bad element count '" + tok[2] + "'");
      }
      h.file.elements.push_back(std::move(e));
    } else if (tok[0] == "property") {
      if (h.file.elements.empty()) return fail(where + ": property before any element");
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        p.count_type = tok[2];
        p.type = tok[3];
        p.name = tok[4];
        if (type_size(p.count_type) == 0 || !is_integer_type(p.count_type) ||
            type_size(p.type) == 0) {
          return fail(where + ": bad list types in '" + line + "'");
        }
      } else if (tok.size() == 3) {
        p.type = tok[1];
        p.name = tok[2];
        if (type_size(p.type) == 0) return fail(where + ": unknown type '" + p.type + "'");
      } else {
        return fail(where + ": malformed property line");
      }
      for (const auto& other : h.file.elements.back().properties) {
        if (other.name == p.name) {
          return fail(where + ": property '" + p.name + "' again in element '" +
                      h.file.elements.back().name + "'");
        }
      }
      h.file.elements.back().properties.push_back(std::move(p));
    } else if (tok[0] == "end_header") {
      ended = true;
      break;
    } else {
      return fail(where + ": unknown header keyword '" + tok[0] + "'");
    }
  }
  if (!ended) return fail("truncated header (no end_header)");
  if (h.file.format.empty()) return fail("header has no format line");
  h.data_offset = pos;
  return h;
}

}  // namespace

const PlyProperty* PlyElement::property(const std::string& n) const {
  for (const auto& p : properties) {
    if (p.name == n) return &p;
  }
  return nullptr;
}

const PlyElement* PlyFile::element(const std::string& n) const {
  for (const auto& e : elements) {
    if (e.name == n) return &e;
  }
  return nullptr;
}

Result<PlyFile> parse_ply_header(const std::string& bytes, const std::string& label) {
  auto h = read_header(bytes, label);
  if (!h) return h.status();
  return std::move(h.value().file);
}

Result<PlyFile> parse_ply(const std::string& bytes, const std::string& label) {
  auto hr = read_header(bytes, label);
  if (!hr) return hr.status();
  PlyFile file = std::move(hr.value().file);
  size_t pos = hr.value().data_offset;
  const bool ascii = file.format == "ascii";
  const bool swap =
      (file.format == "binary_big_endian") != (std::endian::native == std::endian::big);
  const size_t remaining_at_start = bytes.size() - pos;

  for (auto& e : file.elements) {
    // A row takes at least one byte per scalar (ASCII) or its size (binary): refuse counts the
    // file cannot hold before reserving anything.
    size_t min_row = 0;
    for (const auto& p : e.properties) {
      min_row += ascii ? 2 : size_t(type_size(p.is_list ? p.count_type : p.type));
    }
    // Rows without properties: nothing to read in binary, one (empty) line each in ASCII.
    if (e.properties.empty() && !ascii) continue;
    if (e.properties.empty()) min_row = 1;
    if (e.count > remaining_at_start / min_row + 1) {
      return Status(ErrorCode::kBadInput, label + ": element '" + e.name + "' declares " +
                                              std::to_string(e.count) +
                                              " rows, more than the file can hold (truncated?)");
    }
    for (auto& p : e.properties) {
      if (p.is_list) {
        p.offsets.reserve(e.count + 1);
        p.offsets.push_back(0);
      } else {
        p.values.reserve(e.count);
      }
    }
    // List items are indices: whole numbers that an int64 holds (a float list type could carry
    // 5.7 or 1e20).
    auto integral = [](double v) { return v == std::floor(v) && std::abs(v) < 9.2e18; };
    auto not_integral = [&](uint64_t row, const PlyProperty& p, double v) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      return Status(ErrorCode::kBadInput,
                    label + ": element '" + e.name + "' row " + std::to_string(row) + ": list '" +
                        p.name + "' item " + buf + " is not a whole number below 2^63");
    };
    for (uint64_t row = 0; row < e.count; ++row) {
      auto truncated = [&]() {
        return Status(ErrorCode::kBadInput, label + ": truncated in element '" + e.name + "' row " +
                                                std::to_string(row) + " of " +
                                                std::to_string(e.count));
      };
      if (ascii) {
        // One row per line.
        const size_t eol = bytes.find('\n', pos);
        if (pos >= bytes.size()) return truncated();
        const std::string line =
            bytes.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
        pos = eol == std::string::npos ? bytes.size() : eol + 1;
        const auto tok = split_ws(line);
        size_t t = 0;
        auto next = [&](double& out) -> bool {
          if (t >= tok.size()) return false;
          const std::string& s = tok[t++];
          const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
          return r.ec == std::errc() && r.ptr == s.data() + s.size();
        };
        for (auto& p : e.properties) {
          double v = 0;
          auto bad = [&]() {
            return Status(ErrorCode::kBadInput,
                          label + ": element '" + e.name + "' row " + std::to_string(row) +
                              ": missing or malformed value for property '" + p.name + "'");
          };
          if (!next(v)) return t > tok.size() || tok.empty() ? truncated() : bad();
          if (p.is_list) {
            if (!(v >= 0 && v <= 1e6) || v != std::floor(v)) return bad();
            for (int64_t i = 0; i < int64_t(v); ++i) {
              double item = 0;
              if (!next(item)) return bad();
              if (!integral(item)) return not_integral(row, p, item);
              p.items.push_back(int64_t(item));
            }
            p.offsets.push_back(p.items.size());
          } else {
            p.values.push_back(v);
          }
        }
        if (t != tok.size()) {
          return Status(ErrorCode::kBadInput,
                        label + ": element '" + e.name + "' row " + std::to_string(row) + ": " +
                            std::to_string(tok.size() - t) + " values more than its properties");
        }
      } else {
        for (auto& p : e.properties) {
          if (p.is_list) {
            const size_t cs = size_t(type_size(p.count_type));
            if (bytes.size() - pos < cs) return truncated();
            const double n = decode(p.count_type, bytes.data() + pos, swap);
            pos += cs;
            if (!(n >= 0) || !integral(n)) {
              return Status(ErrorCode::kBadInput, label + ": element '" + e.name + "' row " +
                                                      std::to_string(row) +
                                                      ": list count is not a whole number >= 0");
            }
            const size_t is = size_t(type_size(p.type));
            if ((bytes.size() - pos) / is < size_t(n)) return truncated();
            for (size_t i = 0; i < size_t(n); ++i) {
              const double item = decode(p.type, bytes.data() + pos, swap);
              if (!integral(item)) return not_integral(row, p, item);
              p.items.push_back(int64_t(item));
              pos += is;
            }
            p.offsets.push_back(p.items.size());
          } else {
            const size_t s = size_t(type_size(p.type));
            if (bytes.size() - pos < s) return truncated();
            p.values.push_back(decode(p.type, bytes.data() + pos, swap));
            pos += s;
          }
        }
      }
    }
  }
  return file;
}

}  // namespace semexp::sim
