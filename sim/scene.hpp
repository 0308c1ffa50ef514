#pragma once
// A labelled triangle-mesh scene: the simulator's ground truth. Vertices in the world frame W
// (Z-up, metres), an instance id per face, an instance table with a class per instance, and a
// colour per vertex (every loader bakes material colours into vertex colours, so the camera
// interpolates one kind of colour).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"

namespace semexp::sim {

// Face instance id of faces that belong to no instance; pixel id where a ray hits nothing.
inline constexpr uint32_t kNoInstance = 0xFFFFFFFFu;

// One object (or structure part) of the scene.
struct Instance {
  uint32_t id = kNoInstance;
  std::string name;        // unique within the scene, e.g. "ChairA_01_003"
  std::string class_name;  // e.g. "chair"
  Eigen::Matrix4f T_W_model = Eigen::Matrix4f::Identity();  // model frame to world
  Eigen::AlignedBox3f aabb;  // of the instance's (kept) faces in W; empty if it has none
  uint32_t num_faces = 0;    // kept (non-degenerate) faces
};

// What a loader produces before validation (also how tests build scenes in memory).
struct SceneData {
  std::string name;
  std::vector<Eigen::Vector3f> vertices;  // p_W
  std::vector<std::array<uint32_t, 3>> faces;
  std::vector<uint32_t> face_instance;                // one per face, or empty: all kNoInstance
  std::vector<std::array<uint8_t, 3>> vertex_colors;  // one per vertex, or empty: grey
  std::vector<Instance> instances;  // aabb and num_faces are recomputed from the faces
  std::string checksum;             // sha256 hex of the source file bytes ("" in memory)
  // sha256 hex of the file the instance table came from when it is not the mesh file (the
  // bundled format's instances JSON, a Matterport3D .house); "" otherwise.
  std::string instances_checksum;
};

// Immutable after creation; every accessor is const and thread safe for concurrent reads.
class Scene {
 public:
  Scene() = default;

  // Validates and builds a scene. `label` (the source file) prefixes every error. Rejects
  // non-finite vertices, out-of-range indices, faces naming an instance id not in the table,
  // duplicate instance ids, size mismatches and scenes without any kept face; skips and
  // counts degenerate faces (repeated index or zero area).
  static Result<Scene> create(SceneData data, const std::string& label);

  const std::vector<Eigen::Vector3f>& vertices() const { return vertices_; }
  const std::vector<std::array<uint32_t, 3>>& faces() const { return faces_; }
  const std::vector<uint32_t>& face_instance() const { return face_instance_; }
  // Per-vertex RGB8 (every loader produces vertex colours).
  const std::vector<std::array<uint8_t, 3>>& vertex_colors() const { return vertex_colors_; }
  const std::vector<Instance>& instances() const { return instances_; }  // sorted by id
  const Instance* instance(uint32_t id) const;
  // The class of a face's instance, or "" for faces of no instance.
  const std::string& face_class(uint32_t face) const;

  Eigen::AlignedBox3f bounds() const { return bounds_; }
  std::string name() const { return name_; }
  std::string checksum() const { return checksum_; }
  std::string instances_checksum() const { return instances_checksum_; }
  uint32_t skipped_degenerate_faces() const { return skipped_degenerate_; }
  // Instances of the table left without a face (none given, or all degenerate): they are not
  // in instances(), since nothing of them can be seen or reconstructed.
  const std::vector<std::string>& instances_without_faces() const { return faceless_; }

 private:
  std::string name_;
  std::string checksum_, instances_checksum_;
  std::vector<Eigen::Vector3f> vertices_;
  std::vector<std::array<uint32_t, 3>> faces_;
  std::vector<uint32_t> face_instance_;
  std::vector<std::array<uint8_t, 3>> vertex_colors_;
  std::vector<Instance> instances_;
  Eigen::AlignedBox3f bounds_;
  uint32_t skipped_degenerate_ = 0;
  std::vector<std::string> faceless_;
};

// The region a flight explores: its configured `bounds` (empty: the scene's bounds), within the
// scene's bounds and within the map's configured `map_bounds` (empty: none). A box that misses
// the region so far is taken as it is (nothing of the scene lies in it). Both the recorder's
// progress and `semexp metrics` measure the explored volume in it.
Eigen::AlignedBox3f explored_region(const Eigen::AlignedBox3f& scene_bounds,
                                    const Eigen::AlignedBox3f& bounds,
                                    const Eigen::AlignedBox3f& map_bounds);

// Checks that `scene` is the one a log was recorded on: its mesh file's checksum and, when the
// log names it, its instance table's (an edited table changes what counts as an object).
// Empty logged checksums are not checked. The error names both paths.
Status check_scene_is_logged(const Scene& scene, const std::string& scene_path,
                             const std::string& logged_sha256,
                             const std::string& logged_instances_sha256,
                             const std::string& log_path);

// Options of the loaders.
struct LoadOptions {
  // Class names a manifest may use; a class outside the list is an error ("unknown class").
  // Empty: the default vocabulary (known_classes()).
  std::vector<std::string> known_classes;
  // glTF/GLB/OBJ: node name pattern -> class, first match wins (case-insensitive substring);
  // no match -> "other". Empty: default_name_patterns().
  std::vector<std::pair<std::string, std::string>> name_patterns;
};

// The default class vocabulary: the bundled scene's categories, Matterport3D's mpcat40 names
// and the classes of the default name patterns.
const std::vector<std::string>& known_classes();
const std::vector<std::pair<std::string, std::string>>& default_name_patterns();

// Loads a scene, choosing the format from the path:
//  - a folder holding one `*.ply` with an instances JSON beside it (the bundled format), or a
//    folder with a Matterport3D `*.house` and its `*.ply`;
//  - a `.ply` with a per-face `instance_id` (bundled; the JSON is `<stem without _scene>
//    _instances.json` or `<stem>_instances.json`) or with per-face `segment_id`/`category_id`
//    (Matterport3D house_segmentations; the category table is `<stem>.house` beside it);
//  - a `.house` or an instances `.json`: the mesh beside it;
//  - `.gltf`, `.glb`, `.obj` (and other assimp formats): node names as instances.
Result<Scene> load_scene(const std::string& path, const LoadOptions& options = {});

// The single loaders, for callers that know the format.
Result<Scene> load_bundled_scene(const std::string& ply_path, const std::string& json_path,
                                 const LoadOptions& options = {});
Result<Scene> load_matterport_scene(const std::string& ply_path, const std::string& house_path,
                                    const LoadOptions& options = {});
Result<Scene> load_assimp_scene(const std::string& path, const LoadOptions& options = {});

// Parses "PATTERN=CLASS" (a command-line name pattern) into a LoadOptions::name_patterns item.
Result<std::pair<std::string, std::string>> parse_name_pattern(const std::string& text);

// Instances per class, sorted by class name.
std::vector<std::pair<std::string, uint32_t>> instances_per_class(const Scene& scene);

// The instance whose closed surface encloses p, if any: each of six rays from p
// crosses that instance's faces an odd number of times (an open surface, such as a chair,
// lets one ray out and encloses nothing). Instances whose box holds more than half the
// scene's (room shells, around any point inside them) are not considered.
std::optional<uint32_t> enclosing_instance(const Scene& scene, const Eigen::Vector3f& p);

}  // namespace semexp::sim
