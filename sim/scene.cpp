#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace semexp::sim {

Result<Scene> Scene::create(SceneData data, const std::string& label) {
  auto fail = [&](const std::string& what) {
    return Status(ErrorCode::kBadInput, label + ": " + what);
  };
  const size_t nv = data.vertices.size();
  if (data.faces.empty() || nv == 0) {
    return fail("empty scene (" + std::to_string(nv) + " vertices, " +
                std::to_string(data.faces.size()) + " faces)");
  }
  if (!data.face_instance.empty() && data.face_instance.size() != data.faces.size()) {
    return fail("face instance count " + std::to_string(data.face_instance.size()) +
                " differs from face count " + std::to_string(data.faces.size()));
  }
  if (!data.vertex_colors.empty() && data.vertex_colors.size() != nv) {
    return fail("vertex colour count " + std::to_string(data.vertex_colors.size()) +
                " differs from vertex count " + std::to_string(nv));
  }
  for (size_t i = 0; i < nv; ++i) {
    if (!data.vertices[i].allFinite()) {
      return fail("vertex " + std::to_string(i) + ": non-finite coordinate (NaN or inf)");
    }
  }
  std::sort(data.instances.begin(), data.instances.end(),
            [](const Instance& a, const Instance& b) { return a.id < b.id; });
  for (size_t i = 0; i < data.instances.size(); ++i) {
    if (data.instances[i].id == kNoInstance) {
      return fail("instance '" + data.instances[i].name + "': reserved id " +
                  std::to_string(kNoInstance));
    }
    if (i > 0 && data.instances[i].id == data.instances[i - 1].id) {
      return fail("duplicate instance id " + std::to_string(data.instances[i].id));
    }
    data.instances[i].aabb.setEmpty();
    data.instances[i].num_faces = 0;
  }

  Scene s;
  s.name_ = std::move(data.name);
  s.checksum_ = std::move(data.checksum);
  s.instances_checksum_ = std::move(data.instances_checksum);
  s.instances_ = std::move(data.instances);
  s.faces_.reserve(data.faces.size());
  s.face_instance_.reserve(data.faces.size());
  s.bounds_.setEmpty();
  for (size_t f = 0; f < data.faces.size(); ++f) {
    const auto& tri = data.faces[f];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] >= nv) {
        return fail("face " + std::to_string(f) + ": vertex index " + std::to_string(tri[k]) +
                    " out of range (" + std::to_string(nv) + " vertices)");
      }
    }
    const uint32_t id = data.face_instance.empty() ? kNoInstance : data.face_instance[f];
    Instance* inst = nullptr;
    if (id != kNoInstance) {
      auto it = std::lower_bound(s.instances_.begin(), s.instances_.end(), id,
                                 [](const Instance& a, uint32_t v) { return a.id < v; });
      if (it == s.instances_.end() || it->id != id) {
        return fail("face " + std::to_string(f) + ": instance id " + std::to_string(id) +
                    " not in the instance table");
      }
      inst = &*it;
    }
    const Eigen::Vector3d a = data.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = data.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = data.vertices[tri[2]].cast<double>();
    const bool repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2];
    if (repeated || (b - a).cross(c - a).squaredNorm() == 0.0) {
      ++s.skipped_degenerate_;
      continue;
    }
    s.faces_.push_back(tri);
    s.face_instance_.push_back(id);
    for (int k = 0; k < 3; ++k) {
      s.bounds_.extend(data.vertices[tri[k]]);
      if (inst) inst->aabb.extend(data.vertices[tri[k]]);
    }
    if (inst) ++inst->num_faces;
  }
  if (s.faces_.empty()) {
    return fail("empty scene: all " + std::to_string(data.faces.size()) + " faces are degenerate");
  }
  // An instance without a face would count as an object to find that no view can show.
  for (const auto& inst : s.instances_) {
    if (inst.num_faces == 0) s.faceless_.push_back(inst.name);
  }
  std::erase_if(s.instances_, [](const Instance& i) { return i.num_faces == 0; });
  s.vertices_ = std::move(data.vertices);
  s.vertex_colors_ = std::move(data.vertex_colors);
  if (s.vertex_colors_.empty()) s.vertex_colors_.assign(nv, {180, 180, 180});
  return s;
}

const Instance* Scene::instance(uint32_t id) const {
  auto it = std::lower_bound(instances_.begin(), instances_.end(), id,
                             [](const Instance& a, uint32_t v) { return a.id < v; });
  return it != instances_.end() && it->id == id ? &*it : nullptr;
}

const std::string& Scene::face_class(uint32_t face) const {
  static const std::string kNone;
  if (face >= face_instance_.size()) return kNone;
  const Instance* inst = instance(face_instance_[face]);
  return inst ? inst->class_name : kNone;
}

const std::vector<std::string>& known_classes() {
  static const std::vector<std::string> kClasses = {
      // The bundled AWS house's categories.
      "other", "decor", "structure", "chair", "cabinet", "table", "tv", "bed", "electronics",
      "sofa",
      // Matterport3D mpcat40.
      "void", "wall", "floor", "door", "picture", "cushion", "window", "curtain",
      "chest_of_drawers", "plant", "sink", "stairs", "ceiling", "toilet", "stool", "towel",
      "mirror", "tv_monitor", "shower", "column", "bathtub", "counter", "fireplace", "lighting",
      "beam", "railing", "shelving", "blinds", "gym_equipment", "seating", "board_panel",
      "furniture", "appliances", "clothes", "objects", "misc", "unlabeled",
      // Extra classes of the default name patterns.
      "glass", "lamp"};
  return kClasses;
}

const std::vector<std::pair<std::string, std::string>>& default_name_patterns() {
  static const std::vector<std::pair<std::string, std::string>> kPatterns = {
      {"chair", "chair"},   {"stool", "chair"},     {"sofa", "sofa"},       {"couch", "sofa"},
      {"table", "table"},   {"desk", "table"},      {"bed", "bed"},         {"cabinet", "cabinet"},
      {"shelf", "cabinet"}, {"tv", "tv"},           {"monitor", "tv"},      {"window", "window"},
      {"glass", "glass"},   {"mirror", "mirror"},   {"door", "door"},       {"wall", "wall"},
      {"floor", "floor"},   {"ceiling", "ceiling"}, {"lamp", "lamp"},       {"light", "lamp"},
      {"plant", "plant"},   {"picture", "picture"}, {"portrait", "picture"}};
  return kPatterns;
}

Result<std::pair<std::string, std::string>> parse_name_pattern(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size() ||
      text.find('=', eq + 1) != std::string::npos) {
    return Status(ErrorCode::kInvalidArgument, "want PATTERN=CLASS, got '" + text + "'");
  }
  const std::string cls = text.substr(eq + 1);
  const auto& known = known_classes();
  if (std::find(known.begin(), known.end(), cls) == known.end()) {
    return Status(ErrorCode::kInvalidArgument, "'" + text + "': unknown class '" + cls + "'");
  }
  return std::pair<std::string, std::string>(text.substr(0, eq), cls);
}

std::optional<uint32_t> enclosing_instance(const Scene& scene, const Eigen::Vector3f& p) {
  const double scene_volume = double(scene.bounds().volume());
  std::map<uint32_t, std::array<uint32_t, 6>> crossings;  // per candidate, per axis ray
  for (const auto& inst : scene.instances()) {
    if (inst.aabb.contains(p) && double(inst.aabb.volume()) <= 0.5 * scene_volume) {
      crossings[inst.id] = {};
    }
  }
  if (crossings.empty()) return std::nullopt;
  // Six rays in directions no axis-aligned model lines up with (a ray through an edge could
  // count for both triangles or neither), crossed with each candidate's faces (Moller-Trumbore,
  // in double precision).
  static const std::array<Eigen::Vector3d, 6> kDirs = {
      Eigen::Vector3d(0.8517, 0.3721, 0.3691),   Eigen::Vector3d(-0.3113, 0.9017, 0.2999),
      Eigen::Vector3d(0.2711, -0.3217, 0.9071),  Eigen::Vector3d(-0.8389, -0.4013, -0.3677),
      Eigen::Vector3d(0.3307, -0.8807, -0.3391), Eigen::Vector3d(-0.2903, 0.3503, -0.8903)};
  const auto& V = scene.vertices();
  const Eigen::Vector3d o = p.cast<double>();
  for (size_t f = 0; f < scene.faces().size(); ++f) {
    const auto it = crossings.find(scene.face_instance()[f]);
    if (it == crossings.end()) continue;
    const Eigen::Vector3d a = V[scene.faces()[f][0]].cast<double>();
    const Eigen::Vector3d e1 = V[scene.faces()[f][1]].cast<double>() - a;
    const Eigen::Vector3d e2 = V[scene.faces()[f][2]].cast<double>() - a;
    const Eigen::Vector3d t = o - a;
    for (size_t k = 0; k < kDirs.size(); ++k) {
      const Eigen::Vector3d pv = kDirs[k].cross(e2);
      const double det = e1.dot(pv);
      if (std::abs(det) < 1e-18) continue;  // parallel to the triangle
      const double u = t.dot(pv) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = t.cross(e1);
      const double v = kDirs[k].dot(q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      if (e2.dot(q) / det > 0.0) ++it->second[k];
    }
  }
  for (const auto& [id, n] : crossings) {
    if (std::all_of(n.begin(), n.end(), [](uint32_t k) { return k % 2 == 1; })) return id;
  }
  return std::nullopt;
}

std::vector<std::pair<std::string, uint32_t>> instances_per_class(const Scene& scene) {
  std::map<std::string, uint32_t> counts;
  for (const auto& i : scene.instances()) ++counts[i.class_name];
  return {counts.begin(), counts.end()};
}

Eigen::AlignedBox3f explored_region(const Eigen::AlignedBox3f& scene_bounds,
                                    const Eigen::AlignedBox3f& bounds,
                                    const Eigen::AlignedBox3f& map_bounds) {
  Eigen::AlignedBox3f region = scene_bounds;
  for (const Eigen::AlignedBox3f* b : {&bounds, &map_bounds}) {
    if (b->isEmpty()) continue;
    const Eigen::AlignedBox3f both = region.intersection(*b);
    region = both.isEmpty() ? *b : both;
  }
  return region;
}

Status check_scene_is_logged(const Scene& scene, const std::string& scene_path,
                             const std::string& logged_sha256,
                             const std::string& logged_instances_sha256,
                             const std::string& log_path) {
  if (!logged_sha256.empty() && scene.checksum() != logged_sha256) {
    return Status(ErrorCode::kBadInput, scene_path + ": checksum " + scene.checksum() +
                                            " differs from the log's " + logged_sha256 + " (" +
                                            log_path + " was recorded on another scene)");
  }
  if (!logged_instances_sha256.empty() && scene.instances_checksum() != logged_instances_sha256) {
    return Status(ErrorCode::kBadInput,
                  scene_path + ": the instance table's checksum " +
                      (scene.instances_checksum().empty() ? std::string("(none)")
                                                          : scene.instances_checksum()) +
                      " differs from the log's " + logged_instances_sha256 + " (" + log_path +
                      " was recorded with other instances or classes)");
  }
  return Status::ok();
}

}  // namespace semexp::sim
