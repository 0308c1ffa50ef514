#pragma once
// export_all(): every layer of every snapshot (background, objects, path, candidates, ground
// truth, OctoMap) into files of the chosen formats, a manifest.json describing each file and
// the offline viewer page index.html. Usage (the replay glue fills one snapshot per time):
//   ExportInput in;  in.snapshots.push_back(snapshot);  in.ground_truth = ...;
//   Result<Manifest> m = export_all(in, ExportOptions{}, "out");
// File names: background_t<ms>ms, object_<id:06>_<class>_t<ms>ms, path_t<ms>ms,
// candidates_t<ms>ms, gt_<index:03>_<name>, background_map_t<ms>ms(.ot, _color.ot, .bt), with
// .glb / .ply (binary) / .ascii.ply / .obj; index.html and manifest.json.
// Not thread safe with another export into the same folder.
// Output names are built only from sanitised strings and checked to stay inside `out_dir`.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "viewer-export/colour.hpp"
#include "viewer-export/glb_writer.hpp"
#include "viewer-export/sanitize.hpp"
#include "viewer-export/types.hpp"

namespace semexp::viewer_export {

enum class MeshFormat { kGlb, kPlyBinary, kPlyAscii, kObj };
const char* to_string(MeshFormat format);
// "glb", "ply" (binary and ASCII), "ply_binary", "ply_ascii", "obj" (for the CLI's --format).
Result<std::vector<MeshFormat>> parse_formats(const std::string& comma_separated);

enum class Layer { kBackground, kObjects, kPath, kCandidates, kGroundTruth, kOctomap };
const char* to_string(Layer layer);
// "background,objects,path,candidates,gt,octomap" (for the CLI's --what); "all" = every layer.
Result<std::vector<Layer>> parse_layers(const std::string& comma_separated);

struct ExportOptions {
  std::vector<MeshFormat> formats = {MeshFormat::kGlb};
  std::vector<Layer> layers = {Layer::kBackground, Layer::kObjects,     Layer::kPath,
                               Layer::kCandidates, Layer::kGroundTruth, Layer::kOctomap};
  ColourMode colour_mode = ColourMode::kRecorded;
  DistanceLegend legend;  // used by ColourMode::kObservedDistance
  GlbOptions glb;
  bool viewer_page = true;                     // write index.html
  size_t max_name_length = kMaxNameComponent;  // of the sanitised class part of file names
  float candidate_radius_m = 0.06f;
  float yaw_tick_m = 0.25f;
  Status validate() const;
};

// One written file.
struct ManifestEntry {
  std::string file;    // name inside the output folder
  std::string layer;   // to_string(Layer)
  std::string format;  // "glb", "ply_binary", "ply_ascii", "obj", "octomap_ot", "octomap_bt", ...
  std::optional<double> time_s;      // absent for ground truth
  std::optional<size_t> time_index;  // index into Manifest::times_s
  std::optional<uint32_t> instance_id;
  std::string class_name;  // as in the input (JSON-escaped on output)
  size_t vertices = 0;
  size_t faces = 0;
  size_t line_segments = 0;
  std::string colour_mode;           // to_string(ColourMode), "" where not applicable
  std::optional<int64_t> iteration;  // planning iteration of candidates
  size_t octree_leaves = 0;          // OctoMap files
  size_t bytes = 0;
};

struct Manifest {
  std::string title;
  std::vector<double> times_s;
  std::vector<ManifestEntry> files;
  ColourMode colour_mode = ColourMode::kRecorded;
  DistanceLegend legend;
  std::string to_json() const;  // what manifest.json holds
};

Result<Manifest> export_all(const ExportInput& input, const ExportOptions& options,
                            const std::string& out_dir);

}  // namespace semexp::viewer_export
