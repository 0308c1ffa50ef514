// `semexp scene info SCENE [--json]`: what a simulator scene holds.
#include <CLI/CLI.hpp>

#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/verb.hpp"
#include "sim/scene.hpp"

namespace semexp::cli {
namespace {

struct SceneInfoOptions {
  std::string path;
  bool json = false;
  std::vector<std::string> class_patterns;
};

int scene_info(const SceneInfoOptions& o) {
  sim::LoadOptions lo;
  for (const auto& item : o.class_patterns) {
    auto pattern = sim::parse_name_pattern(item);
    if (!pattern) {
      std::cerr << "semexp scene info: --class-pattern: " << pattern.status().message() << "\n";
      return kExitBadInput;
    }
    lo.name_patterns.push_back(*pattern);
  }
  auto scene = sim::load_scene(o.path, lo);
  if (!scene) {
    std::cerr << "semexp scene info: " << scene.status().message() << "\n";
    return kExitBadInput;
  }
  const sim::Scene& s = *scene;
  const auto per_class = sim::instances_per_class(s);
  const Eigen::AlignedBox3f b = s.bounds();
  if (o.json) {
    nlohmann::ordered_json j;
    j["name"] = s.name();
    j["path"] = o.path;
    j["sha256"] = s.checksum();
    j["bounds"] = {{"min", {b.min().x(), b.min().y(), b.min().z()}},
                   {"max", {b.max().x(), b.max().y(), b.max().z()}}};
    j["vertices"] = s.vertices().size();
    j["triangles"] = s.faces().size();
    j["skipped_degenerate_faces"] = s.skipped_degenerate_faces();
    j["instances"] = s.instances().size();
    j["instances_without_faces"] = s.instances_without_faces();
    nlohmann::ordered_json classes = nlohmann::ordered_json::object();
    for (const auto& [cls, n] : per_class) classes[cls] = n;
    j["instances_per_class"] = classes;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << "scene      " << s.name() << "\n"
            << "sha256     " << s.checksum() << "\n"
            << std::fixed << std::setprecision(3) << "bounds     [" << b.min().x() << ", "
            << b.min().y() << ", " << b.min().z() << "] .. [" << b.max().x() << ", " << b.max().y()
            << ", " << b.max().z() << "] m\n"
            << "vertices   " << s.vertices().size() << "\n"
            << "triangles  " << s.faces().size() << " (" << s.skipped_degenerate_faces()
            << " degenerate skipped)\n"
            << "instances  " << s.instances().size() << "\n";
  for (const auto& [cls, n] : per_class) {
    std::cout << "  " << std::left << std::setw(16) << cls << std::right << n << "\n";
  }
  if (!s.instances_without_faces().empty()) {
    std::cout << "dropped    " << s.instances_without_faces().size()
              << " instances without a face:";
    for (const auto& name : s.instances_without_faces()) std::cout << " " << name;
    std::cout << "\n";
  }
  return kExitOk;
}

const VerbRegistrar kSceneVerb{Verb{
    "scene", "Inspect simulator scenes (bundled, Matterport3D, glTF/GLB/OBJ)",
    [](CLI::App& sub) -> std::function<int()> {
      auto opts = std::make_shared<SceneInfoOptions>();
      sub.require_subcommand(1);
      CLI::App* info = sub.add_subcommand("info", "Bounds, triangle count, instances per class");
      info->add_option("SCENE", opts->path, "Scene folder or file")->required();
      info->add_flag("--json", opts->json, "Print JSON");
      info->add_option("--class-pattern", opts->class_patterns,
                       "glTF/GLB/OBJ: PATTERN=CLASS, node names containing PATTERN get CLASS "
                       "(repeatable, first match wins; replaces the default table)");
      return [opts, info]() { return info->parsed() ? scene_info(*opts) : kExitBadInput; };
    }}};

}  // namespace
}  // namespace semexp::cli
