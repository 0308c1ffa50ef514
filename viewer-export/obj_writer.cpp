#include "viewer-export/obj_writer.hpp"

#include <charconv>
#include <cstdio>

namespace semexp::viewer_export {
namespace {

void put_float(std::string& out, float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

void put_unit(std::string& out, uint8_t c) {
  char buf[16];
  auto r = std::to_chars(buf, buf + sizeof(buf), c / 255.0f, std::chars_format::fixed, 4);
  out.append(buf, r.ptr);
}

}  // namespace

std::string encode_obj(const Drawable& d, std::string_view object_name) {
  std::string out = "# semexp viewer-export: vertex colours as v x y z r g b\n";
  out += "o ";
  out += object_name;
  out += '\n';
  out.reserve(out.size() + d.positions.size() * 48 + d.triangles.size() * 24);
  for (size_t i = 0; i < d.positions.size(); ++i) {
    const auto& p = d.positions[i];
    const auto& c = d.colours[i];
    out += "v ";
    put_float(out, p.x());
    out += ' ';
    put_float(out, p.y());
    out += ' ';
    put_float(out, p.z());
    out += ' ';
    put_unit(out, c.r);
    out += ' ';
    put_unit(out, c.g);
    out += ' ';
    put_unit(out, c.b);
    out += '\n';
  }
  for (const auto& t : d.triangles) {
    out += "f " + std::to_string(t[0] + 1) + ' ' + std::to_string(t[1] + 1) + ' ' +
           std::to_string(t[2] + 1) + '\n';
  }
  if (d.is_strip && !d.segments.empty()) {
    out += "l " + std::to_string(d.segments.front()[0] + 1);
    for (const auto& s : d.segments) out += ' ' + std::to_string(s[1] + 1);
    out += '\n';
  } else {
    for (const auto& s : d.segments) {
      out += "l " + std::to_string(s[0] + 1) + ' ' + std::to_string(s[1] + 1) + '\n';
    }
  }
  return out;
}

}  // namespace semexp::viewer_export
