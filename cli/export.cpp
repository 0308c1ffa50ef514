// semexp export: meshes, the path, candidates, OctoMap files and the offline viewer of a log.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <memory>

#include "cli/verb.hpp"
#include "viewer-export/log_export.hpp"

namespace semexp::cli {
namespace {

struct ExportArgs {
  std::string file, output, what = "all", format = "glb", gt;
  std::vector<double> at;
  bool by_distance = false;
};

int run_export(const ExportArgs& a) {
  viewer_export::ExportOptions eo;
  auto formats = viewer_export::parse_formats(a.format);
  if (!formats) {
    std::cerr << "semexp export: " << formats.status().message() << "\n";
    return kExitBadInput;
  }
  eo.formats = *formats;
  auto layers = viewer_export::parse_layers(a.what);
  if (!layers) {
    std::cerr << "semexp export: " << layers.status().message() << "\n";
    return kExitBadInput;
  }
  eo.layers = *layers;
  if (a.by_distance) eo.colour_mode = viewer_export::ColourMode::kObservedDistance;
  viewer_export::LogExportOptions lo;
  lo.at_s = a.at;
  lo.gt_scene = a.gt;
  // Asked for by name (not only as part of "all"): a log that names no scene is then an error.
  lo.gt_required =
      a.what != "all" && std::find(eo.layers.begin(), eo.layers.end(),
                                   viewer_export::Layer::kGroundTruth) != eo.layers.end();
  auto input = viewer_export::export_input_from_log(a.file, lo, eo);
  if (!input) {
    std::cerr << "semexp export: " << input.status().message() << "\n";
    return kExitBadInput;
  }
  auto manifest = viewer_export::export_all(*input, eo, a.output);
  if (!manifest) {
    std::cerr << "semexp export: " << manifest.status().message() << "\n";
    return kExitBadInput;
  }
  std::printf("semexp export: %zu files in %s (manifest.json, index.html)\n",
              manifest->files.size(), a.output.c_str());
  warn_if_read_in_part("export", input->log_warnings);
  return kExitOk;
}

const VerbRegistrar kExport{Verb{
    "export", "Export meshes, path, candidates, OctoMap and an offline viewer page from a log",
    [](CLI::App& sub) -> std::function<int()> {
      auto a = std::make_shared<ExportArgs>();
      sub.add_option("FILE", a->file, "The log (.mcap)")->required();
      sub.add_option("--at", a->at, "Log time(s) to export, seconds (default: the end)");
      sub.add_option("--what", a->what,
                     "Layers: background,objects,path,candidates,gt,octomap or all");
      sub.add_option("--format", a->format,
                     "Mesh formats (comma list): glb, ply (both binary and ASCII), ply_binary, "
                     "ply_ascii, obj");
      sub.add_option("--gt", a->gt, "Ground-truth scene (default: the one the log names)");
      sub.add_flag("--colour-by-distance", a->by_distance,
                   "Colour meshes by minimum observed distance instead of recorded colour");
      sub.add_option("-o,--output", a->output, "Output folder")->required();
      return [a] { return run_export(*a); };
    }}};

}  // namespace
}  // namespace semexp::cli
