// `semexp sim render SCENE --pose x,y,z,yaw [--seed N] -o DIR`: one simulated RGB-D frame.
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include "cli/verb.hpp"
#include "sim/camera.hpp"
#include "sim/detector.hpp"
#include "sim/frame_io.hpp"
#include "sim/mav.hpp"

namespace semexp::cli {
namespace {

struct SimRenderOptions {
  std::string scene;
  std::string pose;
  uint64_t seed = 0;
  uint64_t frame = 0;
  std::string out;
  bool no_noise = false;
  std::vector<std::string> invalid_classes;
  std::vector<std::string> invalid_names;
  float dropout = 0.0f;
  std::vector<std::string> class_patterns;
};

// "x,y,z,yaw" (metres, radians) -> four finite numbers.
bool parse_pose(const std::string& text, float out[4]) {
  std::stringstream ss(text);
  std::string item;
  int k = 0;
  while (std::getline(ss, item, ',')) {
    if (k >= 4) return false;
    const char* b = item.data();
    const char* e = item.data() + item.size();
    while (b < e && *b == ' ') ++b;
    const auto r = std::from_chars(b, e, out[k]);
    if (r.ec != std::errc() || r.ptr != e || !std::isfinite(out[k])) return false;
    ++k;
  }
  return k == 4;
}

int sim_render(const SimRenderOptions& o) {
  float pose[4];
  if (!parse_pose(o.pose, pose)) {
    std::cerr << "semexp sim render: --pose: want x,y,z,yaw (four numbers), got '" << o.pose
              << "'\n";
    return kExitBadInput;
  }
  // The ray tracer's coordinates are single precision: beyond 1e18 its rays are invalid, and
  // far before that a centimetre is lost. Poses are bounded as the TUM importer's are.
  constexpr float kMaxCoordinate = 1e5f;
  if (std::abs(pose[0]) > kMaxCoordinate || std::abs(pose[1]) > kMaxCoordinate ||
      std::abs(pose[2]) > kMaxCoordinate) {
    std::cerr << "semexp sim render: --pose: x, y and z must be within 100 km of the origin, got '"
              << o.pose << "'\n";
    return kExitBadInput;
  }
  sim::LoadOptions lo;
  for (const auto& item : o.class_patterns) {
    auto pattern = sim::parse_name_pattern(item);
    if (!pattern) {
      std::cerr << "semexp sim render: --class-pattern: " << pattern.status().message() << "\n";
      return kExitBadInput;
    }
    lo.name_patterns.push_back(*pattern);
  }
  auto scene = sim::load_scene(o.scene, lo);
  if (!scene) {
    std::cerr << "semexp sim render: " << scene.status().message() << "\n";
    return kExitBadInput;
  }
  sim::CameraConfig cc;
  cc.noise = !o.no_noise;
  cc.invalid_classes = o.invalid_classes;
  cc.invalid_name_patterns = o.invalid_names;
  cc.dropout = o.dropout;
  auto camera = sim::Camera::create(*scene, cc);
  if (!camera) {
    std::cerr << "semexp sim render: " << camera.status().message() << "\n";
    return kExitBadInput;
  }
  // The pose is the body's; the camera follows from the MAV's extrinsic T_BC.
  const sim::MavConfig mc;
  sim::Mav mav(mc, sim::MavState{Eigen::Vector3f(pose[0], pose[1], pose[2]), pose[3],
                                 Eigen::Vector3f::Zero(), 0.0f});
  const float clearance = (*camera)->distance_to_surface(mav.state().position, 1.0f);
  if (clearance < mc.radius) {
    std::cerr << "semexp sim render: warning: the body sphere (R = " << mc.radius
              << " m) touches the scene at this pose\n";
  }
  const sim::Frame frame = (*camera)->render(mav.T_WC(), o.seed, o.frame);
  if (Status s = sim::write_frame_pngs(frame, o.out); !s) {
    std::cerr << "semexp sim render: " << s.message() << "\n";
    return kExitBadInput;
  }
  size_t valid = 0;
  std::set<uint32_t> visible;
  for (size_t i = 0; i < frame.valid.size(); ++i) {
    valid += frame.valid[i];
    if (frame.instance[i] != sim::kNoInstance) visible.insert(frame.instance[i]);
  }
  const auto detections = sim::detect(frame, *scene, sim::DetectorConfig{}, o.seed, o.frame);
  std::cout << "wrote " << o.out << "/{rgb,depth,instances,instances_color}.png: " << frame.width
            << "x" << frame.height << ", " << valid << " valid depth pixels, " << visible.size()
            << " instances visible, " << detections.size() << " chair detections\n";
  return kExitOk;
}

const VerbRegistrar kSimVerb{Verb{
    "sim", "Run the simulator's parts by hand", [](CLI::App& sub) -> std::function<int()> {
      auto o = std::make_shared<SimRenderOptions>();
      sub.require_subcommand(1);
      CLI::App* render = sub.add_subcommand(
          "render", "Render one RGB-D frame from a body pose: rgb, depth (mm), instance ids");
      render->add_option("SCENE", o->scene, "Scene folder or file")->required();
      render->add_option("--pose", o->pose, "Body pose x,y,z,yaw (metres, radians)")->required();
      render->add_option("--seed", o->seed, "Noise seed (default 0)")->check(unsigned_integer());
      render->add_option("--frame", o->frame, "Frame index for the noise (default 0)");
      render->add_option("-o,--output", o->out, "Output folder")->required();
      render->add_flag("--no-noise", o->no_noise, "Exact depth");
      render->add_option("--invalid-class", o->invalid_classes,
                         "Class whose faces give invalid depth (repeatable)");
      render->add_option("--invalid-name", o->invalid_names,
                         "Instance name part whose faces give invalid depth (repeatable)");
      render->add_option("--dropout", o->dropout, "Random depth dropout probability")
          ->check(CLI::Range(0.0f, 1.0f));
      render->add_option("--class-pattern", o->class_patterns,
                         "glTF/GLB/OBJ: PATTERN=CLASS for node names (repeatable)");
      return [o, render]() { return render->parsed() ? sim_render(*o) : kExitBadInput; };
    }}};

}  // namespace
}  // namespace semexp::cli
