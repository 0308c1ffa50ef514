// Scene loaders: the bundled format, Matterport3D house segmentations, assimp formats.
#include <assimp/DefaultIOSystem.h>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/json_parse.hpp"
#include "common/read_file.hpp"
#include "sim/ply.hpp"
#include "sim/scene.hpp"
#include "sim/sha256.hpp"

namespace semexp::sim {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_known_class(const std::string& c, const LoadOptions& options) {
  const auto& vocab = options.known_classes.empty() ? known_classes() : options.known_classes;
  return std::find(vocab.begin(), vocab.end(), c) != vocab.end();
}

// Vertices (x, y, z and optional red, green, blue) and triangulated faces of a PLY; polygons
// are split as fans, `face_rows` maps each triangle to its PLY face row.
struct PlyMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint8_t, 3>> colors;
  std::vector<std::array<uint32_t, 3>> faces;
  std::vector<uint64_t> face_rows;
};

Result<PlyMesh> ply_mesh(const PlyFile& ply, const std::string& label) {
  auto fail = [&](const std::string& what) {
    return Status(ErrorCode::kBadInput, label + ": " + what);
  };
  const PlyElement* ve = ply.element("vertex");
  const PlyElement* fe = ply.element("face");
  if (!ve) return fail("no 'vertex' element");
  if (!fe) return fail("no 'face' element");
  const PlyProperty* px = ve->property("x");
  const PlyProperty* py = ve->property("y");
  const PlyProperty* pz = ve->property("z");
  if (!px || !py || !pz || px->is_list || py->is_list || pz->is_list) {
    return fail("element 'vertex' lacks scalar x, y, z properties");
  }
  const PlyProperty* pr = ve->property("red");
  const PlyProperty* pg = ve->property("green");
  const PlyProperty* pb = ve->property("blue");
  const bool has_color = pr && pg && pb && !pr->is_list && !pg->is_list && !pb->is_list;
  const PlyProperty* vi = fe->property("vertex_indices");
  if (!vi) vi = fe->property("vertex_index");
  if (!vi || !vi->is_list) return fail("element 'face' lacks the list 'vertex_indices'");
  PlyMesh m;
  m.vertices.resize(ve->count);
  for (uint64_t i = 0; i < ve->count; ++i) {
    m.vertices[i] =
        Eigen::Vector3f(float(px->values[i]), float(py->values[i]), float(pz->values[i]));
  }
  if (has_color) {
    // Integer colours are 0..255; float ones 0..1 (the convention of PLY writers that store
    // float colours), both clamped. A NaN colour is an error.
    m.colors.resize(ve->count);
    for (const PlyProperty* p : {pr, pg, pb}) {
      const double scale =
          p->type == "float" || p->type == "float32" || p->type == "double" || p->type == "float64"
              ? 255.0
              : 1.0;
      const size_t channel = p == pr ? 0 : p == pg ? 1 : 2;
      for (uint64_t i = 0; i < ve->count; ++i) {
        const double v = p->values[i] * scale;
        if (std::isnan(v)) {
          return fail("element 'vertex' row " + std::to_string(i) + ": colour '" + p->name +
                      "' is not a number");
        }
        m.colors[i][channel] = uint8_t(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  }
  m.faces.reserve(fe->count);
  m.face_rows.reserve(fe->count);
  for (uint64_t f = 0; f < fe->count; ++f) {
    const uint64_t b = vi->offsets[f], n = vi->offsets[f + 1] - b;
    if (n < 3) {
      return fail("element 'face' row " + std::to_string(f) + ": " + std::to_string(n) +
                  " vertex indices (need at least 3)");
    }
    for (uint64_t k = 0; k < n; ++k) {
      const int64_t idx = vi->items[b + k];
      if (idx < 0 || uint64_t(idx) >= ve->count) {
        return fail("element 'face' row " + std::to_string(f) + ": vertex index " +
                    std::to_string(idx) + " out of range (" + std::to_string(ve->count) +
                    " vertices)");
      }
    }
    for (uint64_t k = 1; k + 1 < n; ++k) {
      m.faces.push_back(
          {uint32_t(vi->items[b]), uint32_t(vi->items[b + k]), uint32_t(vi->items[b + k + 1])});
      m.face_rows.push_back(f);
    }
  }
  return m;
}

std::string stem_name(const std::string& path) { return fs::path(path).stem().string(); }

}  // namespace

// ---- the bundled format -------------------------------------------------------------------

Result<Scene> load_bundled_scene(const std::string& ply_path, const std::string& json_path,
                                 const LoadOptions& options) {
  auto bytes = read_file(ply_path);
  if (!bytes) return bytes.status();
  auto ply = parse_ply(bytes.value(), ply_path);
  if (!ply) return ply.status();
  auto mesh = ply_mesh(ply.value(), ply_path);
  if (!mesh) return mesh.status();
  const PlyProperty* iid = ply->element("face")->property("instance_id");
  if (!iid || iid->is_list) {
    return Status(ErrorCode::kBadInput, ply_path + ": element 'face' lacks 'instance_id'");
  }

  auto jbytes = read_file(json_path);
  if (!jbytes) return jbytes.status();
  auto parsed = parse_json(jbytes.value(), json_path);
  if (!parsed) return parsed.status();
  const nlohmann::json j = std::move(parsed).value();
  auto jfail = [&](const std::string& what) {
    return Status(ErrorCode::kBadInput, json_path + ": " + what);
  };
  if (!j.is_object() || !j.contains("instances") || !j["instances"].is_array()) {
    return jfail("no 'instances' array");
  }
  if (j.contains("up") && j["up"] != "+Z") return jfail("'up' must be \"+Z\"");
  if (j.contains("units") && j["units"] != "metres") return jfail("'units' must be \"metres\"");

  SceneData d;
  std::set<std::string> names;
  for (size_t k = 0; k < j["instances"].size(); ++k) {
    const auto& e = j["instances"][k];
    const std::string where = "instances[" + std::to_string(k) + "]";
    if (!e.is_object()) return jfail(where + ": not an object");
    if (!e.contains("instance_id") || !e["instance_id"].is_number_integer() ||
        e["instance_id"].get<int64_t>() < 0 || e["instance_id"].get<int64_t>() >= kNoInstance) {
      return jfail(where + ": missing or bad 'instance_id'");
    }
    if (!e.contains("name") || !e["name"].is_string() || e["name"].get<std::string>().empty()) {
      return jfail(where + ": missing, empty or bad 'name'");
    }
    if (!e.contains("category") || !e["category"].is_string()) {
      return jfail(where + ": missing or bad 'category'");
    }
    Instance inst;
    inst.id = uint32_t(e["instance_id"].get<int64_t>());
    inst.name = e["name"].get<std::string>();
    inst.class_name = e["category"].get<std::string>();
    if (!is_known_class(inst.class_name, options)) {
      return jfail(where + " ('" + inst.name + "'): unknown class '" + inst.class_name + "'");
    }
    if (!names.insert(inst.name).second) {
      return jfail(where + ": duplicate instance name '" + inst.name + "'");
    }
    if (e.contains("T_world_model")) {
      const auto& t = e["T_world_model"];
      bool ok = t.is_array() && t.size() == 4;
      for (size_t r = 0; ok && r < 4; ++r) {
        ok = t[r].is_array() && t[r].size() == 4;
        for (size_t c = 0; ok && c < 4; ++c) {
          // Finite as a float, not only as a double (1e300 became infinity).
          ok = t[r][c].is_number() && std::isfinite(t[r][c].get<float>());
          if (ok) inst.T_W_model(long(r), long(c)) = t[r][c].get<float>();
        }
      }
      if (!ok) return jfail(where + ": 'T_world_model' is not a finite 4x4 matrix");
    }
    d.instances.push_back(std::move(inst));
  }

  std::set<uint32_t> ids;
  for (size_t k = 0; k < d.instances.size(); ++k) {
    if (!ids.insert(d.instances[k].id).second) {
      return jfail("instances[" + std::to_string(k) + "]: instance_id " +
                   std::to_string(d.instances[k].id) + " is given twice");
    }
  }
  d.face_instance.resize(mesh->faces.size());
  for (size_t f = 0; f < mesh->faces.size(); ++f) {
    const double v = iid->values[mesh->face_rows[f]];
    if (v < 0 && v == std::floor(v)) {
      d.face_instance[f] = kNoInstance;
      continue;
    }
    if (!(v >= 0 && v < double(kNoInstance)) || v != std::floor(v)) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      return Status(ErrorCode::kBadInput, ply_path + ": element 'face' row " +
                                              std::to_string(mesh->face_rows[f]) +
                                              ": instance_id " + buf +
                                              " is not a whole number "
                                              "in 0.." +
                                              std::to_string(kNoInstance - 1));
    }
    if (!ids.count(uint32_t(v))) {
      return Status(ErrorCode::kBadInput,
                    ply_path + ": element 'face' row " + std::to_string(mesh->face_rows[f]) +
                        ": instance_id " + std::to_string(int64_t(v)) + " not in " + json_path);
    }
    d.face_instance[f] = uint32_t(v);
  }
  std::string name = stem_name(ply_path);
  if (name.size() > 6 && name.ends_with("_scene")) name.resize(name.size() - 6);
  d.name = name;
  d.vertices = std::move(mesh->vertices);
  d.vertex_colors = std::move(mesh->colors);
  d.faces = std::move(mesh->faces);
  d.checksum = sha256_hex(bytes->data(), bytes->size());
  d.instances_checksum = sha256_hex(jbytes->data(), jbytes->size());
  return Scene::create(std::move(d), ply_path);
}

// ---- Matterport3D house segmentations -----------------------------------------------------
//
// `<house>.ply` has per-face material_id, segment_id and category_id; `<house>.house` (ASCII
// 1.1) holds the category table (C records: category_index, category_mapping_index,
// category_mapping_name, mpcat40_index, mpcat40_name), the objects (O records: object_index,
// region_index, category_index, centre, two axes, radii) and the segments (E records:
// segment_index, object_index, id, ...). A face's segment_id is an E record's id, which names
// its object: each object becomes an instance of its category's mpcat40 class. Faces whose
// segment has no object belong to no instance.

Result<Scene> load_matterport_scene(const std::string& ply_path, const std::string& house_path,
                                    const LoadOptions& options) {
  auto bytes = read_file(ply_path);
  if (!bytes) return bytes.status();
  auto ply = parse_ply(bytes.value(), ply_path);
  if (!ply) return ply.status();
  auto mesh = ply_mesh(ply.value(), ply_path);
  if (!mesh) return mesh.status();
  const PlyElement* fe = ply->element("face");
  const PlyProperty* seg = fe->property("segment_id");
  if (!seg || seg->is_list || !fe->property("category_id")) {
    return Status(ErrorCode::kBadInput,
                  ply_path + ": element 'face' lacks 'segment_id'/'category_id'");
  }

  auto hbytes = read_file(house_path);
  if (!hbytes) return hbytes.status();
  std::istringstream in(hbytes.value());
  std::string line;
  int line_no = 0;
  auto hfail = [&](const std::string& what) {
    return Status(ErrorCode::kBadInput,
                  house_path + ": line " + std::to_string(line_no) + ": " + what);
  };
  std::getline(in, line);
  ++line_no;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "ASCII 1.1") return hfail("not a Matterport3D .house file (want 'ASCII 1.1')");

  std::map<int64_t, std::string> category_class;  // category_index -> mpcat40 name
  struct Object {
    int64_t category = -1;
    Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
    int line = 0;
  };
  std::map<int64_t, Object> objects;
  std::map<int64_t, int64_t> segment_object;  // E id -> object index
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string t; ls >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    auto num = [&](size_t i, double& out) -> bool {
      if (i >= tok.size()) return false;
      try {
        size_t used = 0;
        out = std::stod(tok[i], &used);
        return used == tok[i].size() && std::isfinite(out);
      } catch (...) {
        return false;
      }
    };
    double a = 0, b = 0;
    if (tok[0] == "C") {
      if (tok.size() < 6 || !num(1, a)) return hfail("malformed C (category) record");
      std::string cls = tok[5];
      if (!is_known_class(cls, options)) {
        return hfail("category " + tok[1] + ": unknown class '" + cls + "'");
      }
      category_class[int64_t(a)] = cls;
    } else if (tok[0] == "O") {
      double v[12];
      bool ok = num(1, a) && num(3, b);
      for (int k = 0; ok && k < 9; ++k) ok = num(size_t(4 + k), v[k]);
      if (!ok) return hfail("malformed O (object) record");
      Object o;
      o.category = int64_t(b);
      o.line = line_no;
      const Eigen::Vector3f c = Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
      Eigen::Vector3f a0 = Eigen::Vector3d(v[3], v[4], v[5]).cast<float>();
      Eigen::Vector3f a1 = Eigen::Vector3d(v[6], v[7], v[8]).cast<float>();
      if (a0.norm() > 0 && a1.norm() > 0) {
        a0.normalize();
        a1 = (a1 - a1.dot(a0) * a0).normalized();
        o.T.block<3, 1>(0, 0) = a0;
        o.T.block<3, 1>(0, 1) = a1;
        o.T.block<3, 1>(0, 2) = a0.cross(a1);
      }
      o.T.block<3, 1>(0, 3) = c;
      objects[int64_t(a)] = o;
    } else if (tok[0] == "E") {
      double id = 0;
      if (!num(2, a) || !num(3, id)) return hfail("malformed E (segment) record");
      segment_object[int64_t(id)] = int64_t(a);
    }
  }

  SceneData d;
  for (const auto& [idx, o] : objects) {
    Instance inst;
    if (idx < 0 || idx >= int64_t(kNoInstance)) {
      line_no = o.line;
      return hfail("bad object index");
    }
    inst.id = uint32_t(idx);
    if (o.category < 0) {
      inst.class_name = "unlabeled";
    } else {
      auto it = category_class.find(o.category);
      if (it == category_class.end()) {
        line_no = o.line;
        return hfail("object " + std::to_string(idx) + ": category " + std::to_string(o.category) +
                     " not in the category table");
      }
      inst.class_name = it->second;
    }
    inst.name = inst.class_name + "_" + std::to_string(idx);
    inst.T_W_model = o.T;
    d.instances.push_back(std::move(inst));
  }
  d.face_instance.resize(mesh->faces.size(), kNoInstance);
  for (size_t f = 0; f < mesh->faces.size(); ++f) {
    auto it = segment_object.find(int64_t(seg->values[mesh->face_rows[f]]));
    if (it != segment_object.end() && objects.count(it->second)) {
      d.face_instance[f] = uint32_t(it->second);
    }
  }
  d.name = stem_name(ply_path);
  d.vertices = std::move(mesh->vertices);
  d.vertex_colors = std::move(mesh->colors);
  d.faces = std::move(mesh->faces);
  d.checksum = sha256_hex(bytes->data(), bytes->size());
  d.instances_checksum = sha256_hex(hbytes->data(), hbytes->size());
  return Scene::create(std::move(d), ply_path);
}

// ---- assimp formats -----------------------------------------------------------------------

// assimp's OBJ importer merges every object statement ("o NAME") of one name into one object,
// so two chairs both called "chair" became one instance. The text assimp reads has each
// repeated name made unique ("chair_1", skipping names the file uses); groups ("g") keep the
// format's meaning, where a group named again is the same group. Empty if nothing repeats.
std::string obj_with_unique_object_names(std::string_view text) {
  auto statement = [](std::string_view line, std::string_view* name) {
    size_t i = line.find_first_not_of(" \t");
    if (i == std::string_view::npos || line[i] != 'o' || i + 1 >= line.size() ||
        (line[i + 1] != ' ' && line[i + 1] != '\t'))
      return false;
    std::string_view rest = line.substr(i + 1);
    const size_t b = rest.find_first_not_of(" \t"), e = rest.find_last_not_of(" \t\r");
    *name = b == std::string_view::npos ? std::string_view() : rest.substr(b, e - b + 1);
    return true;
  };
  std::vector<std::string_view> lines;
  for (size_t at = 0; at <= text.size();) {
    const size_t nl = text.find('\n', at);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    lines.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  std::set<std::string, std::less<>> used;
  bool repeats = false;
  for (auto l : lines) {
    std::string_view name;
    if (statement(l, &name) && !used.emplace(name).second) repeats = true;
  }
  if (!repeats) return {};
  std::string out;
  out.reserve(text.size() + 64);
  std::set<std::string, std::less<>> seen;
  for (size_t k = 0; k < lines.size(); ++k) {
    std::string_view name;
    if (statement(lines[k], &name) && !seen.emplace(name).second) {
      std::string fresh;
      for (int n = 1; fresh.empty() || used.count(fresh); ++n)
        fresh = std::string(name) + "_" + std::to_string(n);
      used.insert(fresh);
      seen.insert(fresh);
      out += "o " + fresh;
    } else {
      out += lines[k];
    }
    if (k + 1 < lines.size()) out += '\n';
  }
  return out;
}

// Serves `text` in place of the file at `path`; every other file (materials, buffers) from disk.
class ReplacedFileIO : public Assimp::DefaultIOSystem {
 public:
  ReplacedFileIO(std::string path, std::string text)
      : path_(std::move(path)), text_(std::move(text)) {}
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    std::error_code ec;
    if (file && fs::equivalent(fs::path(file), fs::path(path_), ec)) {
      return new Assimp::MemoryIOStream(reinterpret_cast<const uint8_t*>(text_.data()),
                                        text_.size(), false);
    }
    return Assimp::DefaultIOSystem::Open(file, mode);
  }

 private:
  std::string path_, text_;
};

Result<Scene> load_assimp_scene(const std::string& path, const LoadOptions& options) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  Assimp::Importer importer;
  const std::string ext = lower(fs::path(path).extension().string());
  // assimp's glTF JSON parser recurses per level of nesting: a pathological file is refused
  // here rather than overflowing the stack. A .glb's JSON is its first chunk (after a 12-byte
  // header and the chunk's 8-byte length and type).
  if (ext == ".gltf" || ext == ".glb") {
    std::string_view json(*bytes);
    if (ext == ".glb") {
      uint32_t len = 0;
      if (json.size() >= 20) std::memcpy(&len, json.data() + 12, 4);
      json = json.size() >= 20 ? json.substr(20, len) : std::string_view();
    }
    auto doc = parse_json(json, path);
    if (!doc && json_nesting_depth(json) > kMaxJsonDepth) return doc.status();
    // assimp also recurses per level of the node hierarchy: its depth (the longest chain of
    // children, by Kahn's topological order; nodes in a cycle are left to assimp) is bounded.
    if (doc && doc->is_object() && doc->contains("nodes") && (*doc)["nodes"].is_array()) {
      const auto& nodes = (*doc)["nodes"];
      const size_t n = nodes.size();
      std::vector<std::vector<size_t>> children(n);
      std::vector<size_t> parents(n, 0), depth(n, 1);
      for (size_t i = 0; i < n; ++i) {
        if (!nodes[i].is_object() || !nodes[i].contains("children")) continue;
        const auto& c = nodes[i]["children"];
        if (!c.is_array()) continue;
        for (const auto& k : c) {
          if (!k.is_number_unsigned() || k.get<uint64_t>() >= n) continue;
          children[i].push_back(size_t(k.get<uint64_t>()));
          ++parents[children[i].back()];
        }
      }
      std::vector<size_t> ready;
      for (size_t i = 0; i < n; ++i) {
        if (parents[i] == 0) ready.push_back(i);
      }
      constexpr size_t kMaxNodeDepth = 1000;
      while (!ready.empty()) {
        const size_t u = ready.back();
        ready.pop_back();
        if (depth[u] > kMaxNodeDepth) {
          return Status(ErrorCode::kBadInput,
                        path + ": node " + std::to_string(u) + " lies " + std::to_string(depth[u]) +
                            " levels deep; at most " + std::to_string(kMaxNodeDepth));
        }
        for (size_t v : children[u]) {
          depth[v] = std::max(depth[v], depth[u] + 1);
          if (--parents[v] == 0) ready.push_back(v);
        }
      }
    }
  }
  if (ext == ".obj") {
    std::string text = obj_with_unique_object_names(*bytes);
    if (!text.empty()) importer.SetIOHandler(new ReplacedFileIO(path, std::move(text)));
  }
  // From the path, not the bytes: text formats reference side files (buffers, materials).
  const aiScene* ai = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
  if (!ai || !ai->mRootNode || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    // assimp leaves its error empty for a file it read that holds no mesh.
    std::string why = importer.GetErrorString();
    if (why.empty()) {
      why = ai && ai->mNumMeshes == 0 ? "the file holds no mesh" : "assimp could not import it";
    }
    return Status(ErrorCode::kBadInput, path + ": " + why);
  }
  const auto& patterns =
      options.name_patterns.empty() ? default_name_patterns() : options.name_patterns;
  // glTF is Y-up by specification; the world is Z-up.
  Eigen::Matrix4f T_up = Eigen::Matrix4f::Identity();
  if (ext == ".gltf" || ext == ".glb") {
    T_up.block<3, 3>(0, 0) =
        Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitX()).toRotationMatrix();
  }

  SceneData d;
  std::map<std::string, int> name_uses;
  struct Item {
    const aiNode* node;
    Eigen::Matrix4f T;
  };
  // The root's own transform counts too (one top-level glTF node becomes assimp's root).
  Eigen::Matrix4f T_root;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) T_root(r, k) = ai->mRootNode->mTransformation[r][k];
  std::vector<Item> stack{{ai->mRootNode, T_up * T_root}};
  std::vector<Item> order;
  while (!stack.empty()) {
    Item it = stack.back();
    stack.pop_back();
    order.push_back(it);
    for (int c = int(it.node->mNumChildren) - 1; c >= 0; --c) {
      const aiMatrix4x4& m = it.node->mChildren[c]->mTransformation;
      Eigen::Matrix4f local;
      for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) local(r, k) = m[r][k];
      stack.push_back({it.node->mChildren[c], it.T * local});
    }
  }
  for (const auto& [node, T] : order) {
    if (node->mNumMeshes == 0) continue;
    Instance inst;
    inst.id = uint32_t(d.instances.size());
    std::string name = node->mName.length ? node->mName.C_Str() : "node";
    if (name_uses[name]++ > 0) name += "_" + std::to_string(name_uses[name] - 1);
    inst.name = name;
    inst.class_name = "other";
    const std::string lname = lower(name);
    for (const auto& [pattern, cls] : patterns) {
      if (lname.find(lower(pattern)) != std::string::npos) {
        inst.class_name = cls;
        break;
      }
    }
    inst.T_W_model = T;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* mesh = ai->mMeshes[node->mMeshes[k]];
      if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
      aiColor4D diffuse(0.7f, 0.7f, 0.7f, 1.0f);
      if (mesh->mMaterialIndex < ai->mNumMaterials) {
        ai->mMaterials[mesh->mMaterialIndex]->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse);
      }
      const uint32_t base = uint32_t(d.vertices.size());
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D& p = mesh->mVertices[v];
        d.vertices.push_back((T * Eigen::Vector4f(p.x, p.y, p.z, 1.0f)).head<3>());
        const aiColor4D c = mesh->HasVertexColors(0) ? mesh->mColors[0][v] : diffuse;
        auto to8 = [](float x) { return uint8_t(std::clamp(x, 0.0f, 1.0f) * 255.0f + 0.5f); };
        d.vertex_colors.push_back({to8(c.r), to8(c.g), to8(c.b)});
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        d.faces.push_back(
            {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
        d.face_instance.push_back(inst.id);
      }
    }
    d.instances.push_back(std::move(inst));
  }
  d.name = stem_name(path);
  d.checksum = sha256_hex(bytes->data(), bytes->size());
  return Scene::create(std::move(d), path);
}

// ---- dispatch -----------------------------------------------------------------------------

Result<Scene> load_scene(const std::string& path, const LoadOptions& options) {
  std::error_code ec;
  // A relative path that is not there from the working directory is also looked for in the
  // folder above the executable's (the checkout, for build/semexp): the bundled scenes, and
  // the scene a log names, load from anywhere. Errors name the path as given.
  if (!path.empty() && fs::path(path).is_relative() && !fs::exists(path, ec)) {
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const fs::path beside = exe.parent_path().parent_path() / path;
      if (fs::exists(beside, ec)) return load_scene(beside.string(), options);
    }
  }
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> plys, houses;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (!e.is_regular_file()) continue;
      if (e.path().extension() == ".ply") plys.push_back(e.path());
      if (e.path().extension() == ".house") houses.push_back(e.path());
    }
    std::sort(plys.begin(), plys.end());
    if (plys.size() != 1) {
      return Status(ErrorCode::kBadInput, path + ": a scene folder must hold exactly one .ply (" +
                                              std::to_string(plys.size()) + " found)");
    }
    return load_scene(plys[0].string(), options);
  }
  if (!fs::exists(path, ec)) return Status(ErrorCode::kNotFound, path + ": no such file");
  const std::string ext = lower(fs::path(path).extension().string());
  const fs::path p(path);
  // A sidecar names its mesh: <house>.house -> <house>.ply; <x>_instances.json ->
  // <x>_scene.ply or <x>.ply.
  if (ext == ".house") {
    return load_matterport_scene((p.parent_path() / (p.stem().string() + ".ply")).string(), path,
                                 options);
  }
  if (ext == ".json") {
    std::string stem = p.stem().string();
    if (stem.ends_with("_instances")) stem.resize(stem.size() - 10);
    for (const auto& c :
         {p.parent_path() / (stem + "_scene.ply"), p.parent_path() / (stem + ".ply")}) {
      if (fs::is_regular_file(c, ec)) return load_bundled_scene(c.string(), path, options);
    }
    return Status(ErrorCode::kNotFound, path + ": no " + stem + "_scene.ply beside it");
  }
  if (ext != ".ply") return load_assimp_scene(path, options);

  // Peek at the header to tell the bundled format from Matterport's.
  std::string head;
  {
    std::ifstream in(path, std::ios::binary);
    head.resize(1 << 20);  // a header with many comments can pass 64 KiB
    in.read(head.data(), std::streamsize(head.size()));
    head.resize(size_t(in.gcount()));
  }
  auto header = parse_ply_header(head, path);
  if (!header) return header.status();
  const PlyElement* fe = header->element("face");
  if (fe && fe->property("instance_id")) {
    std::string stem = p.stem().string();
    std::vector<fs::path> candidates;
    if (stem.ends_with("_scene")) {
      candidates.push_back(p.parent_path() / (stem.substr(0, stem.size() - 6) + "_instances.json"));
    }
    candidates.push_back(p.parent_path() / (stem + "_instances.json"));
    candidates.push_back(p.parent_path() / (stem + ".json"));
    for (const auto& c : candidates) {
      if (fs::is_regular_file(c, ec)) return load_bundled_scene(path, c.string(), options);
    }
    return Status(ErrorCode::kNotFound, path + ": no instances JSON beside it (looked for " +
                                            candidates[0].string() + ")");
  }
  if (fe && fe->property("segment_id") && fe->property("category_id")) {
    const fs::path house = p.parent_path() / (p.stem().string() + ".house");
    return load_matterport_scene(path, house.string(), options);
  }
  return Status(ErrorCode::kBadInput,
                path +
                    ": PLY faces carry neither 'instance_id' (bundled format) nor "
                    "'segment_id'/'category_id' (Matterport3D)");
}

}  // namespace semexp::sim
