#include "metrics/ply_io.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace semexp::metrics {
namespace {

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64, kBad };

Type parse_type(const std::string& s) {
  if (s == "char" || s == "int8") return Type::kInt8;
  if (s == "uchar" || s == "uint8") return Type::kUint8;
  if (s == "short" || s == "int16") return Type::kInt16;
  if (s == "ushort" || s == "uint16") return Type::kUint16;
  if (s == "int" || s == "int32") return Type::kInt32;
  if (s == "uint" || s == "uint32") return Type::kUint32;
  if (s == "float" || s == "float32") return Type::kFloat32;
  if (s == "double" || s == "float64") return Type::kFloat64;
  return Type::kBad;
}

size_t type_size(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
    default:
      return 0;
  }
}

struct Property {
  std::string name;
  Type type = Type::kBad;
  bool list = false;
  Type count_type = Type::kBad;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

// Reads values one at a time from the body, ascii or binary little endian.
class Body {
 public:
  Body(std::string_view data, bool ascii) : data_(data), ascii_(ascii) {}

  // Reads one value as double; false with `err` set at the end of the data or on bad text.
  bool read(Type t, double* out, std::string* err) {
    if (ascii_) {
      while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
      size_t end = pos_;
      while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
      if (end == pos_) {
        *err = "unexpected end of data";
        return false;
      }
      const auto r = std::from_chars(data_.data() + pos_, data_.data() + end, *out);
      if (r.ec != std::errc() || r.ptr != data_.data() + end) {
        *err = "bad number '" + std::string(data_.substr(pos_, std::min<size_t>(end - pos_, 32))) +
               "'";
        return false;
      }
      pos_ = end;
      return true;
    }
    const size_t n = type_size(t);
    if (data_.size() - pos_ < n) {
      *err = "unexpected end of data";
      return false;
    }
    const char* p = data_.data() + pos_;
    pos_ += n;
    switch (t) {
      case Type::kInt8:
        *out = double(int8_t(p[0]));
        break;
      case Type::kUint8:
        *out = double(uint8_t(p[0]));
        break;
      case Type::kInt16:
        *out = double(get<int16_t>(p));
        break;
      case Type::kUint16:
        *out = double(get<uint16_t>(p));
        break;
      case Type::kInt32:
        *out = double(get<int32_t>(p));
        break;
      case Type::kUint32:
        *out = double(get<uint32_t>(p));
        break;
      case Type::kFloat32:
        *out = double(get<float>(p));
        break;
      case Type::kFloat64:
        *out = get<double>(p);
        break;
      default:
        *err = "bad type";
        return false;
    }
    return true;
  }
  size_t remaining() const { return data_.size() - pos_; }
  bool ascii() const { return ascii_; }

 private:
  template <typename T>
  static T get(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));  // little-endian hosts only (x86-64, arm64)
    return v;
  }
  std::string_view data_;
  size_t pos_ = 0;
  bool ascii_;
};

}  // namespace

Result<PlyMesh> parse_ply(std::string_view bytes, const std::string& name) {
  auto bad = [&](const std::string& what) {
    return error(ErrorCode::kBadInput, name + ": " + what);
  };
  const size_t header_end = bytes.find("end_header");
  if (bytes.substr(0, 3) != "ply" || header_end == std::string_view::npos) {
    return bad("not a PLY file (no 'ply' magic or no end_header)");
  }
  size_t body_start = bytes.find('\n', header_end);
  if (body_start == std::string_view::npos) return bad("header is not terminated by a newline");
  ++body_start;
  std::istringstream header(std::string(bytes.substr(0, header_end)));
  std::string line;
  std::vector<Element> elements;
  bool ascii = false, format_seen = false;
  int line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      if (fmt == "ascii") {
        ascii = true;
      } else if (fmt != "binary_little_endian") {
        return bad(where + "unsupported format '" + fmt + "'");
      }
      format_seen = true;
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls) return bad(where + "bad element line");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) return bad(where + "property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.list = true;
        p.count_type = parse_type(ct);
        p.type = parse_type(it);
        if (p.count_type == Type::kBad || p.type == Type::kBad) return bad(where + "bad list type");
      } else {
        p.type = parse_type(t);
        ls >> p.name;
        if (p.type == Type::kBad) return bad(where + "bad property type '" + t + "'");
      }
      elements.back().props.push_back(p);
    }
  }
  if (!format_seen) return bad("no format line");

  PlyMesh out;
  Body body(bytes.substr(body_start), ascii);
  std::string err;
  for (const Element& e : elements) {
    // Each item takes at least one byte (binary: the sum of the fixed sizes; ascii: one
    // character and a separator per value), so the count is bounded by what is left.
    size_t min_item = 0;
    for (const auto& p : e.props) min_item += ascii ? 2 : type_size(p.list ? p.count_type : p.type);
    if (min_item > 0 && e.count > body.remaining() / min_item) {
      return bad("element " + e.name + ": count " + std::to_string(e.count) +
                 " exceeds the data left");
    }
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    if (is_vertex) {
      out.mesh.vertices.reserve(e.count);
    } else if (is_face) {
      out.mesh.faces.reserve(e.count);
    }
    bool has_color = false, has_instance = false;
    for (const auto& p : e.props) {
      has_color |= is_vertex && (p.name == "red" || p.name == "green" || p.name == "blue");
      has_instance |= is_face && p.name == "instance_id";
    }
    for (uint64_t i = 0; i < e.count; ++i) {
      Eigen::Vector3f v = Eigen::Vector3f::Zero();
      pipeline::Rgb8 c;
      std::array<uint32_t, 3> f{};
      bool f_seen = false;
      uint32_t instance = 0;
      for (const auto& p : e.props) {
        const std::string where = "element " + e.name + " " + std::to_string(i) + ": ";
        double x = 0;
        if (p.list) {
          double n = 0;
          if (!body.read(p.count_type, &n, &err)) return bad(where + err);
          if (n < 0 || n > 1e6) return bad(where + "bad list length");
          if (is_face && p.name.starts_with("vertex_ind") && n != 3) {
            return bad(where + "only triangles are supported (" + std::to_string(int64_t(n)) +
                       " vertices)");
          }
          for (int k = 0; k < int(n); ++k) {
            if (!body.read(p.type, &x, &err)) return bad(where + err);
            if (is_face && p.name.starts_with("vertex_ind")) {
              if (x < 0 || x >= 4294967295.0 || x != std::floor(x)) {
                return bad(where + "bad vertex index");
              }
              f[size_t(k)] = uint32_t(x);
              f_seen = true;
            }
          }
          continue;
        }
        if (!body.read(p.type, &x, &err)) return bad(where + err);
        if (is_vertex) {
          if (p.name == "x") v.x() = float(x);
          if (p.name == "y") v.y() = float(x);
          if (p.name == "z") v.z() = float(x);
          if (p.name == "red") c.r = uint8_t(std::clamp(x, 0.0, 255.0));
          if (p.name == "green") c.g = uint8_t(std::clamp(x, 0.0, 255.0));
          if (p.name == "blue") c.b = uint8_t(std::clamp(x, 0.0, 255.0));
        } else if (is_face && p.name == "instance_id") {
          if (x < 0 || x > 4294967295.0) return bad(where + "bad instance_id");
          instance = uint32_t(x);
        }
      }
      if (is_vertex) {
        out.mesh.vertices.push_back(v);
        if (has_color) out.mesh.colors.push_back(c);
      } else if (is_face) {
        if (!f_seen) return bad("element face " + std::to_string(i) + ": no vertex_indices");
        out.mesh.faces.push_back(f);
        if (has_instance) out.face_instance.push_back(instance);
      }
    }
  }
  const size_t n = out.mesh.vertices.size();
  for (size_t i = 0; i < out.mesh.faces.size(); ++i) {
    for (uint32_t v : out.mesh.faces[i]) {
      if (v >= n) {
        return bad("face " + std::to_string(i) + ": index " + std::to_string(v) +
                   " out of range (" + std::to_string(n) + " vertices)");
      }
    }
  }
  return out;
}

Result<PlyMesh> read_ply(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_ply(ss.str(), path.string());
}

Status write_ply_ascii(const std::filesystem::path& path, const pipeline::TriangleMesh& mesh) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return error(ErrorCode::kIo, path.string() + ": cannot write");
  const bool colors = mesh.colors.size() == mesh.vertices.size() && !mesh.colors.empty();
  out << "ply\nformat ascii 1.0\nelement vertex " << mesh.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (!mesh.faces.empty()) {
    out << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\n";
  }
  out << "end_header\n";
  char buf[128];
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    int len = std::snprintf(buf, sizeof(buf), "%.9g %.9g %.9g", double(v.x()), double(v.y()),
                            double(v.z()));
    out.write(buf, len);
    if (colors) {
      len = std::snprintf(buf, sizeof(buf), " %u %u %u", unsigned(mesh.colors[i].r),
                          unsigned(mesh.colors[i].g), unsigned(mesh.colors[i].b));
      out.write(buf, len);
    }
    out.put('\n');
  }
  for (const auto& f : mesh.faces) {
    const int len = std::snprintf(buf, sizeof(buf), "3 %u %u %u\n", f[0], f[1], f[2]);
    out.write(buf, len);
  }
  out.close();
  if (!out) return error(ErrorCode::kIo, path.string() + ": write failed");
  return Status::ok();
}

Status write_ply_binary(const std::filesystem::path& path, const pipeline::TriangleMesh& mesh) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return error(ErrorCode::kIo, path.string() + ": cannot write");
  const bool colors = mesh.colors.size() == mesh.vertices.size() && !mesh.colors.empty();
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << mesh.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (!mesh.faces.empty()) {
    out << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\n";
  }
  out << "end_header\n";
  std::string buf;
  buf.reserve(mesh.vertices.size() * 15 + mesh.faces.size() * 13);
  auto put = [&buf](const void* p, size_t n) { buf.append(static_cast<const char*>(p), n); };
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    put(mesh.vertices[i].data(), 12);
    if (colors) put(&mesh.colors[i], 3);
  }
  for (const auto& f : mesh.faces) {
    const uint8_t n = 3;
    put(&n, 1);
    const int32_t idx[3] = {int32_t(f[0]), int32_t(f[1]), int32_t(f[2])};
    put(idx, 12);
  }
  out.write(buf.data(), std::streamsize(buf.size()));
  out.close();
  if (!out) return error(ErrorCode::kIo, path.string() + ": write failed");
  return Status::ok();
}

}  // namespace semexp::metrics
