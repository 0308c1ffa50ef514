#include "viewer-export/ply_writer.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

namespace semexp::viewer_export {
namespace {

// PLY has no infinity in ASCII that every reader takes: never observed is written as -1.
float stored_distance(const Drawable& d, size_t i) {
  if (d.min_distance.empty()) return -1.0f;
  const float v = d.min_distance[i];
  return std::isfinite(v) ? v : -1.0f;
}

void put_float_text(std::string& out, float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round trip, no locale
  out.append(buf, r.ptr);
}

template <typename T>
void put_le(std::string& out, T v) {
  static_assert(std::endian::native == std::endian::little, "big-endian hosts unsupported");
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  out.append(buf, sizeof(T));
}

}  // namespace

const char* to_string(PlyEncoding encoding) {
  return encoding == PlyEncoding::kAscii ? "ply_ascii" : "ply_binary";
}

std::string encode_ply(const Drawable& d, PlyEncoding encoding, std::string_view comment) {
  const bool ascii = encoding == PlyEncoding::kAscii;
  std::string out = "ply\nformat ";
  out += ascii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
  out +=
      "comment semexp viewer-export; scalar_min_distance: minimum observed range in metres, -1 = "
      "never observed\n";
  if (!comment.empty()) {
    std::string c(comment);
    for (char& ch : c) {
      if (ch == '\n' || ch == '\r' || ch == '\0') ch = ' ';
    }
    out += "comment " + c + "\n";
  }
  out += "element vertex " + std::to_string(d.positions.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "property float scalar_min_distance\n";
  if (!d.triangles.empty()) {
    out += "element face " + std::to_string(d.triangles.size()) + "\n";
    out += "property list uchar int vertex_indices\n";
  }
  if (!d.segments.empty()) {
    out += "element edge " + std::to_string(d.segments.size()) + "\n";
    out += "property int vertex1\nproperty int vertex2\n";
  }
  out += "end_header\n";

  if (ascii) {
    for (size_t i = 0; i < d.positions.size(); ++i) {
      const auto& p = d.positions[i];
      const auto& c = d.colours[i];
      put_float_text(out, p.x());
      out += ' ';
      put_float_text(out, p.y());
      out += ' ';
      put_float_text(out, p.z());
      out +=
          ' ' + std::to_string(c.r) + ' ' + std::to_string(c.g) + ' ' + std::to_string(c.b) + ' ';
      put_float_text(out, stored_distance(d, i));
      out += '\n';
    }
    for (const auto& t : d.triangles) {
      out += "3 " + std::to_string(t[0]) + ' ' + std::to_string(t[1]) + ' ' + std::to_string(t[2]) +
             '\n';
    }
    for (const auto& s : d.segments) {
      out += std::to_string(s[0]) + ' ' + std::to_string(s[1]) + '\n';
    }
    return out;
  }
  out.reserve(out.size() + d.positions.size() * 19 + d.triangles.size() * 13 +
              d.segments.size() * 8);
  for (size_t i = 0; i < d.positions.size(); ++i) {
    const auto& p = d.positions[i];
    const auto& c = d.colours[i];
    put_le(out, p.x());
    put_le(out, p.y());
    put_le(out, p.z());
    out.push_back(char(c.r));
    out.push_back(char(c.g));
    out.push_back(char(c.b));
    put_le(out, stored_distance(d, i));
  }
  for (const auto& t : d.triangles) {
    out.push_back(char(3));
    for (uint32_t v : t) put_le(out, int32_t(v));
  }
  for (const auto& s : d.segments) {
    put_le(out, int32_t(s[0]));
    put_le(out, int32_t(s[1]));
  }
  return out;
}

}  // namespace semexp::viewer_export
