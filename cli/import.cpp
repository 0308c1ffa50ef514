// semexp import tum: a TUM RGB-D sequence becomes a log (inputs, integrations, map deltas).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/verb.hpp"
#include "common/json_parse.hpp"
#include "common/read_file.hpp"
#include "pipeline/config_yaml.hpp"
#include "recorder/tum_import.hpp"
#include "sim/scene.hpp"

namespace semexp::cli {
namespace {

struct ImportArgs {
  std::string dir, output, masks, mask_classes, pipeline_config;
  double depth_scale = 5000.0;
  int width = 320, height = 240;
  float fx = 262.5f, fy = 262.5f, cx = 159.5f, cy = 119.5f;
  bool force = false;
};

int run_import(const ImportArgs& a) {
  recorder::TumImportOptions o;
  o.sequence.depth_scale = a.depth_scale;
  o.sequence.masks_dir = a.masks;
  pipeline::PipelineConfig base;
  base.camera.width = a.width;
  base.camera.height = a.height;
  base.camera.fx = a.fx;
  base.camera.fy = a.fy;
  base.camera.cx = a.cx;
  base.camera.cy = a.cy;
  if (!a.pipeline_config.empty()) {
    auto text = read_file(a.pipeline_config);
    if (!text) {
      std::cerr << "semexp import: " << text.status().message() << "\n";
      return kExitBadInput;
    }
    auto c = pipeline::parse_pipeline_config(*text, a.pipeline_config, base);
    if (!c) {
      std::cerr << "semexp import: " << c.status().message() << "\n";
      return kExitBadInput;
    }
    base = *c;
  }
  if (Status s = base.validate(); !s) {
    std::cerr << "semexp import: " << s.message() << "\n";
    return kExitBadInput;
  }
  o.pipeline = base;
  if (!a.mask_classes.empty()) {
    auto text = read_file(a.mask_classes);
    if (!text) {
      std::cerr << "semexp import: " << text.status().message() << "\n";
      return kExitBadInput;
    }
    auto parsed = parse_json(*text, a.mask_classes);
    if (!parsed) {
      std::cerr << "semexp import: " << parsed.status().message() << "\n";
      return kExitBadInput;
    }
    try {
      const nlohmann::json& j = *parsed;
      if (!j.is_object()) throw std::runtime_error("expected an object of id: class");
      for (const auto& [k, v] : j.items()) {
        uint32_t id = 0;
        const auto r = std::from_chars(k.data(), k.data() + k.size(), id);
        if (r.ec != std::errc() || r.ptr != k.data() + k.size() || id == 0 || id > 65535 ||
            !v.is_string())
          throw std::runtime_error("entry '" + k + "': expected an id in 1..65535 and a class");
        const auto& known = sim::known_classes();
        if (std::find(known.begin(), known.end(), v.get<std::string>()) == known.end())
          throw std::runtime_error("entry '" + k + "': unknown class '" + v.get<std::string>() +
                                   "'");
        o.mask_classes[id] = v.get<std::string>();
      }
    } catch (const std::exception& e) {
      std::cerr << "semexp import: " << a.mask_classes << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  if (!a.masks.empty() && a.mask_classes.empty()) {
    std::cerr << "semexp import: --masks " << a.masks
              << ": needs --mask-classes to say which class each id is\n";
    return kExitBadInput;
  }
  if (!output_is_not_input("import", a.output, {a.pipeline_config, a.mask_classes}) ||
      !new_log_may_be_written("import", a.output, a.force)) {
    return kExitBadInput;
  }
  auto r = recorder::import_tum(a.dir, a.output, o);
  if (!r) {
    std::cerr << "semexp import: " << r.status().message() << "\n";
    return kExitBadInput;
  }
  std::printf("%s: %zu frames imported (%zu without a pose dropped, %zu instance masks)\n",
              a.output.c_str(), r->frames, r->dropped_without_pose, r->detections);
  return kExitOk;
}

const VerbRegistrar kImport{Verb{
    "import", "Turn a recorded dataset into a semexp log (tum: the TUM RGB-D layout)",
    [](CLI::App& sub) -> std::function<int()> {
      auto a = std::make_shared<ImportArgs>();
      sub.require_subcommand(1);
      CLI::App* tum = sub.add_subcommand("tum", "A TUM RGB-D sequence folder");
      tum->add_option("DIR", a->dir, "Sequence folder (rgb.txt, depth.txt, groundtruth.txt)")
          ->required();
      tum->add_option("-o,--output", a->output, "The log to write (.mcap)")->required();
      tum->add_option("--masks", a->masks, "Folder of instance id PNGs named like the depth")
          ->check(CLI::ExistingDirectory);
      tum->add_option("--mask-classes", a->mask_classes, "JSON {\"id\": \"class\"} for the masks");
      tum->add_option("--depth-scale", a->depth_scale, "Depth PNG units per metre (TUM: 5000)")
          ->check(positive());
      tum->add_option("--width", a->width);
      tum->add_option("--height", a->height);
      tum->add_option("--fx", a->fx);
      tum->add_option("--fy", a->fy);
      tum->add_option("--cx", a->cx);
      tum->add_option("--cy", a->cy);
      tum->add_option("--pipeline-config", a->pipeline_config, "Pipeline YAML");
      tum->add_flag("--force", a->force, "Overwrite the output if it exists");
      return [a] { return run_import(*a); };
    }}};

}  // namespace
}  // namespace semexp::cli
