#include "viewer-export/viewer_page.hpp"

#include <cassert>
#include <nlohmann/json.hpp>

namespace semexp::viewer_export {
namespace {

using nlohmann::json;

std::string base64(const std::vector<uint8_t>& in) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = uint32_t(in[i]) << 16 | uint32_t(in[i + 1]) << 8 | in[i + 2];
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint32_t(in[i]) << 16;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = uint32_t(in[i]) << 16 | uint32_t(in[i + 1]) << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// JSON that is safe inside a <script> element: no '<', '>' or '&' survive, nor the line
// separators JavaScript once treated as line ends.
std::string script_safe_json(const json& j) {
  const std::string text = j.dump(-1, ' ', true, json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '<':
        out += "\\u003c";
        break;
      case '>':
        out += "\\u003e";
        break;
      case '&':
        out += "\\u0026";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void replace_once(std::string& s, const std::string& marker, const std::string& with) {
  const size_t at = s.find(marker);
  assert(at != std::string::npos);
  s.replace(at, marker.size(), with);
}

}  // namespace

std::string render_viewer_page(const ViewerPage& page) {
  json layers = json::array();
  std::string blobs;
  for (size_t i = 0; i < page.layers.size(); ++i) {
    const ViewerLayer& l = page.layers[i];
    const std::string id = "glb-" + std::to_string(i);
    json j = {{"kind", l.kind}, {"label", l.label}, {"blob", id}};
    if (l.time_index) j["time_index"] = *l.time_index;
    if (l.instance_id) j["instance_id"] = *l.instance_id;
    if (!l.class_name.empty()) j["class"] = l.class_name;
    layers.push_back(std::move(j));
    blobs += "<script type=\"application/octet-stream\" id=\"" + id + "\">" + base64(l.glb) +
             "</script>\n";
  }
  json data = {{"title", page.title}, {"times_s", page.times_s}, {"layers", layers}};
  if (page.legend) {
    json stops = json::array();
    for (const ColormapStop& s : distance_colormap_stops()) {
      stops.push_back({{"t", s.t}, {"rgb", {s.colour.r, s.colour.g, s.colour.b}}});
    }
    data["legend"] = {{"min", page.legend->min_m}, {"max", page.legend->max_m}, {"stops", stops}};
  }
  std::string html = viewer_page_template();
  // The data goes in last so nothing inside it can be mistaken for a marker.
  replace_once(html, "<!--SEMEXP_BLOBS-->", blobs);
  replace_once(html, "/*SEMEXP_DATA*/", script_safe_json(data));
  return html;
}

}  // namespace semexp::viewer_export
