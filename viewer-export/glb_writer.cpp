#include "viewer-export/glb_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

namespace semexp::viewer_export {
namespace {

using nlohmann::json;

constexpr uint32_t kMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126;
constexpr int kUnsignedByte = 5121;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

class BinBuilder {
 public:
  // Appends bytes as a new 4-byte aligned buffer view; returns its index.
  int add_view(const void* data, size_t size, std::optional<int> target,
               std::optional<int> stride = std::nullopt) {
    while (bin_.size() % 4 != 0) bin_.push_back(0);
    json view = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", size}};
    if (target) view["target"] = *target;
    if (stride) view["byteStride"] = *stride;
    const auto* p = static_cast<const uint8_t*>(data);
    bin_.insert(bin_.end(), p, p + size);
    views_.push_back(std::move(view));
    return int(views_.size()) - 1;
  }
  int add_accessor(json accessor) {
    accessors_.push_back(std::move(accessor));
    return int(accessors_.size()) - 1;
  }
  std::vector<uint8_t>& bin() { return bin_; }
  json& views() { return views_; }
  json& accessors() { return accessors_; }

 private:
  std::vector<uint8_t> bin_;
  json views_ = json::array();
  json accessors_ = json::array();
};

// Positions and normals, from the Z-up world into glTF's Y-up frame (+Y up, +Z forward):
// (x, y, z) -> (x, z, -y), a rotation of -90 degrees about x. Readers that follow the
// specification (three.js, Blender, f3d, semexp's own loader) stand the scene upright again.
int add_vec3(BinBuilder& b, const std::vector<Eigen::Vector3f>& v, bool with_bounds) {
  std::vector<float> flat;
  flat.reserve(v.size() * 3);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& w : v) {
    const Eigen::Vector3f p(w.x(), w.z(), 0.0f - w.y());  // 0 - y: no -0 in the file
    flat.insert(flat.end(), {p.x(), p.y(), p.z()});
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int view = b.add_view(flat.data(), flat.size() * sizeof(float), kArrayBuffer);
  json acc = {
      {"bufferView", view}, {"componentType", kFloat}, {"count", v.size()}, {"type", "VEC3"}};
  if (with_bounds) {
    acc["min"] = {lo.x(), lo.y(), lo.z()};
    acc["max"] = {hi.x(), hi.y(), hi.z()};
  }
  return b.add_accessor(std::move(acc));
}

int add_colours(BinBuilder& b, const std::vector<Rgb8>& c, GlbColourEncoding enc) {
  if (enc == GlbColourEncoding::kUnsignedByte) {
    std::vector<uint8_t> flat;
    flat.reserve(c.size() * 4);
    auto q = [](uint8_t v) { return uint8_t(std::lround(255.0f * srgb_to_linear(v))); };
    for (const auto& x : c) flat.insert(flat.end(), {q(x.r), q(x.g), q(x.b), uint8_t{255}});
    const int view = b.add_view(flat.data(), flat.size(), kArrayBuffer);
    return b.add_accessor({{"bufferView", view},
                           {"componentType", kUnsignedByte},
                           {"normalized", true},
                           {"count", c.size()},
                           {"type", "VEC4"}});
  }
  std::vector<float> flat;
  flat.reserve(c.size() * 3);
  for (const auto& x : c) {
    flat.insert(flat.end(), {srgb_to_linear(x.r), srgb_to_linear(x.g), srgb_to_linear(x.b)});
  }
  const int view = b.add_view(flat.data(), flat.size() * sizeof(float), kArrayBuffer);
  return b.add_accessor(
      {{"bufferView", view}, {"componentType", kFloat}, {"count", c.size()}, {"type", "VEC3"}});
}

int add_indices(BinBuilder& b, const std::vector<uint32_t>& idx) {
  const int view = b.add_view(idx.data(), idx.size() * sizeof(uint32_t), kElementArrayBuffer);
  uint32_t hi = 0;
  for (uint32_t i : idx) hi = std::max(hi, i);
  return b.add_accessor({{"bufferView", view},
                         {"componentType", kUnsignedInt},
                         {"count", idx.size()},
                         {"type", "SCALAR"},
                         {"min", {0}},
                         {"max", {hi}}});
}

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

}  // namespace

float srgb_to_linear(uint8_t c) {
  const float v = float(c) / 255.0f;
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

uint8_t linear_to_srgb(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(255.0f * s));
}

Result<std::vector<uint8_t>> encode_glb(const std::vector<GlbNode>& nodes,
                                        const GlbOptions& options) {
  BinBuilder b;
  json meshes = json::array();
  json gnodes = json::array();
  json scene_nodes = json::array();
  for (size_t ni = 0; ni < nodes.size(); ++ni) {
    const GlbNode& node = nodes[ni];
    json primitives = json::array();
    for (size_t di = 0; di < node.drawables.size(); ++di) {
      const Drawable& d = node.drawables[di];
      const std::string what = "glb node '" + node.name + "' drawable " + std::to_string(di);
      if (Status s = d.validate(what); !s) return s;
      if (d.empty()) continue;
      // Lines and triangles of one drawable share the vertex accessors.
      json attributes = {{"POSITION", add_vec3(b, d.positions, true)}};
      if (options.normals && !d.triangles.empty()) {
        attributes["NORMAL"] = add_vec3(b, vertex_normals(d), false);
      }
      attributes["COLOR_0"] = add_colours(b, d.colours, options.colours);
      if (!d.triangles.empty()) {
        std::vector<uint32_t> idx;
        idx.reserve(d.triangles.size() * 3);
        for (const auto& t : d.triangles) idx.insert(idx.end(), t.begin(), t.end());
        primitives.push_back({{"attributes", attributes},
                              {"indices", add_indices(b, idx)},
                              {"material", 0},
                              {"mode", 4}});
      }
      if (!d.segments.empty()) {
        std::vector<uint32_t> idx;
        int mode = 1;
        if (d.is_strip) {
          mode = 3;
          idx.push_back(d.segments.front()[0]);
          for (const auto& s : d.segments) idx.push_back(s[1]);
        } else {
          idx.reserve(d.segments.size() * 2);
          for (const auto& s : d.segments) idx.insert(idx.end(), s.begin(), s.end());
        }
        json line_attributes = attributes;
        line_attributes.erase("NORMAL");
        primitives.push_back({{"attributes", line_attributes},
                              {"indices", add_indices(b, idx)},
                              {"material", 0},
                              {"mode", mode}});
      }
    }
    json gnode = {{"name", node.name}};
    json extras = {{"layer", node.layer}};
    if (node.instance_id) extras["instance_id"] = *node.instance_id;
    if (!node.class_name.empty()) extras["class"] = node.class_name;
    gnode["extras"] = extras;
    if (!primitives.empty()) {
      gnode["mesh"] = meshes.size();
      meshes.push_back({{"name", node.name}, {"primitives", primitives}});
    }
    scene_nodes.push_back(gnodes.size());
    gnodes.push_back(std::move(gnode));
  }

  json doc = {{"asset", {{"version", "2.0"}, {"generator", "semexp viewer-export"}}}, {"scene", 0}};
  // glTF forbids empty arrays: an empty export is a scene without nodes.
  doc["scenes"] = json::array({json::object()});
  if (!gnodes.empty()) {
    doc["scenes"][0]["nodes"] = scene_nodes;
    doc["nodes"] = gnodes;
  }
  if (!meshes.empty()) {
    // Vertex colours multiply the white base colour; rough and non-metallic like a scan.
    doc["materials"] = {{{"name", "vertex_colour"},
                         {"doubleSided", true},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}},
                           {"metallicFactor", 0.0},
                           {"roughnessFactor", 1.0}}}}};
  }
  if (!meshes.empty()) doc["meshes"] = meshes;
  std::vector<uint8_t>& bin = b.bin();
  while (bin.size() % 4 != 0) bin.push_back(0);
  if (!bin.empty()) {
    doc["buffers"] = {{{"byteLength", bin.size()}}};
    doc["bufferViews"] = b.views();
    doc["accessors"] = b.accessors();
  }
  std::string text = doc.dump(-1, ' ', false, json::error_handler_t::replace);
  while (text.size() % 4 != 0) text.push_back(' ');

  const size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > std::numeric_limits<uint32_t>::max()) {
    return error(ErrorCode::kInvalidArgument, "glb: scene larger than 4 GiB");
  }
  std::vector<uint8_t> out;
  out.reserve(total);
  put_u32(out, kMagic);
  put_u32(out, 2);
  put_u32(out, uint32_t(total));
  put_u32(out, uint32_t(text.size()));
  put_u32(out, kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    put_u32(out, uint32_t(bin.size()));
    put_u32(out, kChunkBin);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

}  // namespace semexp::viewer_export
