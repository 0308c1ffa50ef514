#include "viewer-export/export.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/json_parse.hpp"
#include "common/read_file.hpp"
#include "viewer-export/obj_writer.hpp"
#include "viewer-export/octomap_export.hpp"
#include "viewer-export/ply_writer.hpp"
#include "viewer-export/sanitize.hpp"
#include "viewer-export/viewer_page.hpp"

namespace semexp::viewer_export {
namespace {

using nlohmann::json;

constexpr Rgb8 kPathColour{230, 40, 200};
constexpr Rgb8 kYawColour{40, 200, 230};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

// "t000012500ms": the time in milliseconds, fixed width so names sort by time.
std::string time_tag(double t) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "t%09lldms", static_cast<long long>(std::llround(t * 1000.0)));
  return buf;
}

std::string id_tag(uint32_t id) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%06u", id);
  return buf;
}

const char* extension(MeshFormat f) {
  switch (f) {
    case MeshFormat::kGlb:
      return ".glb";
    case MeshFormat::kPlyBinary:
      return ".ply";
    case MeshFormat::kPlyAscii:
      return ".ascii.ply";
    case MeshFormat::kObj:
      return ".obj";
  }
  return "";
}

// One export run: the canonical folder, the files written so far, the viewer's layers.
class Exporter {
 public:
  Exporter(const ExportOptions& options, std::filesystem::path dir)
      : options_(options), dir_(std::move(dir)) {}

  bool wrote(const std::string& name) const { return names_.count(name) > 0; }

  // The checked path of a new file `name` inside the output folder.
  Result<std::filesystem::path> reserve(const std::string& name) {
    if (!names_.insert(name).second) {
      return error(ErrorCode::kInternal, "export: file name '" + name + "' produced twice");
    }
    return output_path(dir_, name);
  }

  Status write(const std::string& name, const std::string_view bytes, ManifestEntry entry) {
    Result<std::filesystem::path> path = reserve(name);
    if (!path) return path.status();
    std::ofstream out(*path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out.flush()) return error(ErrorCode::kIo, path->string() + ": cannot write");
    entry.file = name;
    entry.bytes = bytes.size();
    manifest_.files.push_back(std::move(entry));
    return Status::ok();
  }

  // Writes one mesh-like layer in every chosen format and adds it to the viewer.
  Status write_layer(const std::string& stem, ManifestEntry entry, const GlbNode& node,
                     const std::string& viewer_label) {
    const Drawable merged = merge(node.drawables);
    entry.vertices = merged.vertex_count();
    entry.faces = merged.triangles.size();
    entry.line_segments = merged.segments.size();
    std::optional<std::vector<uint8_t>> glb;
    auto get_glb = [&]() -> Status {
      if (glb) return Status::ok();
      Result<std::vector<uint8_t>> bytes = encode_glb({node}, options_.glb);
      if (!bytes) return bytes.status();
      glb = std::move(bytes).value();
      return Status::ok();
    };
    for (MeshFormat f : options_.formats) {
      ManifestEntry e = entry;
      e.format = to_string(f);
      std::string bytes;
      switch (f) {
        case MeshFormat::kGlb: {
          if (Status s = get_glb(); !s) return s;
          bytes.assign(glb->begin(), glb->end());
          break;
        }
        case MeshFormat::kPlyBinary:
        case MeshFormat::kPlyAscii:
          bytes = encode_ply(
              merged,
              f == MeshFormat::kPlyAscii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian,
              node.name);
          break;
        case MeshFormat::kObj:
          bytes = encode_obj(merged, node.name);
          break;
      }
      if (Status s = write(stem + extension(f), bytes, e); !s) return s;
    }
    if (options_.viewer_page) {
      if (Status s = get_glb(); !s) return s;
      ViewerLayer layer;
      layer.kind = node.layer;
      layer.label = viewer_label;
      layer.time_index = entry.time_index;
      layer.instance_id = entry.instance_id;
      layer.class_name = entry.class_name;
      layer.glb = std::move(*glb);
      page_.layers.push_back(std::move(layer));
    }
    return Status::ok();
  }

  Manifest& manifest() { return manifest_; }
  ViewerPage& page() { return page_; }
  const ExportOptions& options() const { return options_; }

 private:
  const ExportOptions& options_;
  std::filesystem::path dir_;
  std::set<std::string> names_;
  Manifest manifest_;
  ViewerPage page_;
};

bool wants(const ExportOptions& o, Layer l) {
  for (Layer x : o.layers) {
    if (x == l) return true;
  }
  return false;
}

Status export_snapshot(Exporter& ex, const ExportSnapshot& snap, size_t index) {
  const ExportOptions& o = ex.options();
  const std::string tag = time_tag(snap.time_s);
  const std::string where =
      "snapshot " + std::to_string(index) + " (t = " + std::to_string(snap.time_s) + " s)";
  ManifestEntry base;
  base.time_s = snap.time_s;
  base.time_index = index;

  if (wants(o, Layer::kBackground) && snap.background && !snap.background->empty()) {
    if (Status s = validate_mesh(*snap.background, where + ": background mesh"); !s) return s;
    GlbNode node{"background_" + tag,
                 to_string(Layer::kBackground),
                 std::nullopt,
                 "",
                 {mesh_drawable(*snap.background, o.colour_mode, o.legend)}};
    ManifestEntry e = base;
    e.layer = node.layer;
    e.colour_mode = to_string(o.colour_mode);
    if (Status s = ex.write_layer(node.name, e, node, "background"); !s) return s;
  }

  if (wants(o, Layer::kObjects)) {
    std::set<uint32_t> seen;
    for (size_t k = 0; k < snap.objects.size(); ++k) {
      const ObjectMesh& obj = snap.objects[k];
      const std::string what = where + ": object " + std::to_string(k) + " (instance " +
                               std::to_string(obj.instance_id) + ")";
      if (!seen.insert(obj.instance_id).second) {
        return error(ErrorCode::kBadInput, what + ": instance id appears twice");
      }
      if (obj.mesh.empty()) continue;
      if (Status s = validate_mesh(obj.mesh, what); !s) return s;
      const std::string cls = sanitize_name(obj.class_name, o.max_name_length);
      GlbNode node{"object_" + id_tag(obj.instance_id) + "_" + cls + "_" + tag,
                   to_string(Layer::kObjects),
                   obj.instance_id,
                   obj.class_name,
                   {mesh_drawable(obj.mesh, o.colour_mode, o.legend)}};
      ManifestEntry e = base;
      e.layer = node.layer;
      e.instance_id = obj.instance_id;
      e.class_name = obj.class_name;
      e.colour_mode = to_string(o.colour_mode);
      if (Status s =
              ex.write_layer(node.name, e, node, std::to_string(obj.instance_id) + " " + cls);
          !s) {
        return s;
      }
    }
  }

  if (wants(o, Layer::kPath) && snap.path) {
    const MavPath& p = *snap.path;
    if (p.times_s.size() != p.positions.size() ||
        (!p.yaws.empty() && p.yaws.size() != p.positions.size())) {
      return error(ErrorCode::kBadInput, where + ": path: " + std::to_string(p.positions.size()) +
                                             " positions, " + std::to_string(p.times_s.size()) +
                                             " times, " + std::to_string(p.yaws.size()) + " yaws");
    }
    for (size_t i = 0; i < p.yaws.size(); ++i) {
      if (!std::isfinite(p.yaws[i])) {
        return error(ErrorCode::kBadInput,
                     where + ": path vertex " + std::to_string(i) + ": non-finite yaw");
      }
    }
    GlbNode node{"path_" + tag, to_string(Layer::kPath), std::nullopt, "", {}};
    Drawable strip = path_strip(p, kPathColour);
    if (!strip.empty()) node.drawables.push_back(std::move(strip));
    Drawable ticks = yaw_ticks(p, o.yaw_tick_m, kYawColour);
    if (!ticks.empty()) node.drawables.push_back(std::move(ticks));
    if (!node.drawables.empty()) {
      ManifestEntry e = base;
      e.layer = node.layer;
      if (Status s = ex.write_layer(node.name, e, node, "path"); !s) return s;
    }
  }

  if (wants(o, Layer::kCandidates) && snap.candidates && !snap.candidates->candidates.empty()) {
    for (size_t i = 0; i < snap.candidates->candidates.size(); ++i) {
      const Candidate& c = snap.candidates->candidates[i];
      if (!c.position.allFinite() || !std::isfinite(c.utility)) {
        return error(ErrorCode::kBadInput, where + ": candidate " + std::to_string(i) +
                                               ": non-finite position or utility");
      }
    }
    GlbNode node{"candidates_" + tag,
                 to_string(Layer::kCandidates),
                 std::nullopt,
                 "",
                 {candidate_markers(*snap.candidates, o.candidate_radius_m)}};
    ManifestEntry e = base;
    e.layer = node.layer;
    e.iteration = snap.candidates->iteration;
    if (Status s = ex.write_layer(node.name, e, node, "candidates"); !s) return s;
  }

  if (wants(o, Layer::kOctomap) && snap.occupancy) {
    const std::string stem = "background_map_" + tag;
    const std::string names[3] = {stem + ".ot", stem + "_color.ot", stem + ".bt"};
    const char* formats[3] = {"octomap_ot_semexp", "octomap_ot_color", "octomap_bt"};
    std::filesystem::path paths[3];
    for (int i = 0; i < 3; ++i) {
      Result<std::filesystem::path> path = ex.reserve(names[i]);
      if (!path) return path.status();
      paths[i] = *path;
    }
    Result<OctomapStats> stats = write_octomap_files(*snap.occupancy, paths[0], paths[1], paths[2]);
    if (!stats) return error(stats.status().code(), where + ": " + stats.status().message());
    for (int i = 0; i < 3; ++i) {
      ManifestEntry e = base;
      e.layer = to_string(Layer::kOctomap);
      e.format = formats[i];
      e.file = names[i];
      e.octree_leaves = stats->leaves;
      std::error_code ec;
      e.bytes = size_t(std::filesystem::file_size(paths[i], ec));
      ex.manifest().files.push_back(std::move(e));
    }
  }
  return Status::ok();
}

}  // namespace

const char* to_string(MeshFormat format) {
  switch (format) {
    case MeshFormat::kGlb:
      return "glb";
    case MeshFormat::kPlyBinary:
      return "ply_binary";
    case MeshFormat::kPlyAscii:
      return "ply_ascii";
    case MeshFormat::kObj:
      return "obj";
  }
  return "unknown";
}

Result<std::vector<MeshFormat>> parse_formats(const std::string& comma_separated) {
  std::vector<MeshFormat> out;
  auto add = [&out](MeshFormat f) {
    for (MeshFormat x : out) {
      if (x == f) return;
    }
    out.push_back(f);
  };
  for (const std::string& item : split(comma_separated)) {
    if (item == "glb") {
      add(MeshFormat::kGlb);
    } else if (item == "ply") {
      add(MeshFormat::kPlyBinary);
      add(MeshFormat::kPlyAscii);
    } else if (item == "ply_binary") {
      add(MeshFormat::kPlyBinary);
    } else if (item == "ply_ascii") {
      add(MeshFormat::kPlyAscii);
    } else if (item == "obj") {
      add(MeshFormat::kObj);
    } else {
      return error(ErrorCode::kInvalidArgument,
                   "--format: " +
                       (item.empty() ? std::string("an empty item")
                                     : "unknown format '" + sanitize_name(item) + "'") +
                       " (glb, ply, ply_binary, ply_ascii, obj)");
    }
  }
  return out;
}

const char* to_string(Layer layer) {
  switch (layer) {
    case Layer::kBackground:
      return "background";
    case Layer::kObjects:
      return "objects";
    case Layer::kPath:
      return "path";
    case Layer::kCandidates:
      return "candidates";
    case Layer::kGroundTruth:
      return "ground_truth";
    case Layer::kOctomap:
      return "octomap";
  }
  return "unknown";
}

Result<std::vector<Layer>> parse_layers(const std::string& comma_separated) {
  const std::vector<std::pair<std::string, Layer>> names = {{"background", Layer::kBackground},
                                                            {"objects", Layer::kObjects},
                                                            {"path", Layer::kPath},
                                                            {"candidates", Layer::kCandidates},
                                                            {"gt", Layer::kGroundTruth},
                                                            {"ground_truth", Layer::kGroundTruth},
                                                            {"octomap", Layer::kOctomap}};
  std::vector<Layer> out;
  auto add = [&out](Layer l) {
    for (Layer x : out) {
      if (x == l) return;
    }
    out.push_back(l);
  };
  for (const std::string& item : split(comma_separated)) {
    if (item == "all") {
      for (const auto& [n, l] : names) add(l);
      continue;
    }
    bool found = false;
    for (const auto& [n, l] : names) {
      if (n == item) {
        add(l);
        found = true;
      }
    }
    if (!found) {
      return error(ErrorCode::kInvalidArgument,
                   "--what: " +
                       (item.empty() ? std::string("an empty item")
                                     : "unknown layer '" + sanitize_name(item) + "'") +
                       " (background, objects, path, candidates, gt, octomap, all)");
    }
  }
  return out;
}

Status ExportOptions::validate() const {
  if (formats.empty() && !viewer_page) {
    return error(ErrorCode::kInvalidArgument, "ExportOptions.formats: empty and no viewer page");
  }
  if (layers.empty()) return error(ErrorCode::kInvalidArgument, "ExportOptions.layers: empty");
  if (Status s = legend.validate(); !s) return s;
  if (max_name_length < 1 || max_name_length > 128) {
    return error(ErrorCode::kInvalidArgument, "ExportOptions.max_name_length must be in [1, 128]");
  }
  if (!(candidate_radius_m > 0.0f) || !(candidate_radius_m < 10.0f)) {
    return error(ErrorCode::kInvalidArgument,
                 "ExportOptions.candidate_radius_m must be in (0, 10) m");
  }
  if (!(yaw_tick_m > 0.0f) || !(yaw_tick_m < 10.0f)) {
    return error(ErrorCode::kInvalidArgument, "ExportOptions.yaw_tick_m must be in (0, 10) m");
  }
  return Status::ok();
}

std::string Manifest::to_json() const {
  json files_json = json::array();
  for (const ManifestEntry& e : files) {
    json j = {{"file", e.file}, {"layer", e.layer}, {"format", e.format}, {"bytes", e.bytes}};
    if (e.time_s) j["time_s"] = *e.time_s;
    if (e.time_index) j["time_index"] = *e.time_index;
    if (e.instance_id) j["instance_id"] = *e.instance_id;
    if (!e.class_name.empty()) j["class"] = e.class_name;
    if (e.layer == to_string(Layer::kOctomap)) {
      j["octree_leaves"] = e.octree_leaves;
    } else {
      j["vertices"] = e.vertices;
      j["faces"] = e.faces;
      j["line_segments"] = e.line_segments;
    }
    if (!e.colour_mode.empty()) j["colour_mode"] = e.colour_mode;
    if (e.iteration) j["iteration"] = *e.iteration;
    files_json.push_back(std::move(j));
  }
  json doc = {{"format", "semexp-export"},
              {"version", 1},
              {"title", title},
              {"times_s", times_s},
              {"colour_mode", to_string(colour_mode)},
              {"files", files_json}};
  if (colour_mode == ColourMode::kObservedDistance) {
    json stops = json::array();
    for (const ColormapStop& s : distance_colormap_stops()) {
      stops.push_back({{"t", s.t}, {"rgb", {s.colour.r, s.colour.g, s.colour.b}}});
    }
    doc["legend"] = {
        {"quantity", "min_distance"},
        {"unit", "m"},
        {"colormap", kDistanceColormapName},
        {"min", legend.min_m},
        {"max", legend.max_m},
        {"stops", stops},
        {"unobserved_rgb", {legend.unobserved.r, legend.unobserved.g, legend.unobserved.b}}};
  }
  return doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

Result<Manifest> export_all(const ExportInput& input, const ExportOptions& options,
                            const std::string& out_dir) {
  if (Status s = options.validate(); !s) return s;
  for (size_t i = 0; i < input.snapshots.size(); ++i) {
    const double t = input.snapshots[i].time_s;
    if (!std::isfinite(t) || t < 0.0 || t > 1e7) {
      return error(ErrorCode::kBadInput,
                   "snapshot " + std::to_string(i) + ": time must be in [0, 1e7] s");
    }
    if (i > 0 && std::llround(t * 1000.0) <= std::llround(input.snapshots[i - 1].time_s * 1000.0)) {
      return error(ErrorCode::kBadInput,
                   "snapshot " + std::to_string(i) + ": times must increase by at least 1 ms");
    }
  }
  Result<std::filesystem::path> dir = prepare_output_dir(out_dir);
  if (!dir) return dir.status();
  // The files a previous export into this folder listed in its manifest: those this export does
  // not write again are removed at the end, so that the folder holds one export, not a mix of
  // two (the viewer page and manifest would list only the new). Other files are left alone.
  std::vector<std::string> previous;
  if (auto text = read_file((*dir / "manifest.json").string())) {
    if (auto old = parse_json(*text, "manifest.json");
        old && old->is_object() && old->contains("files") && (*old)["files"].is_array()) {
      for (const auto& f : (*old)["files"]) {
        if (!f.is_object() || !f.contains("file") || !f["file"].is_string()) continue;
        const std::string name = f["file"].get<std::string>();
        if (!name.empty() && name != "." && name != ".." &&
            std::filesystem::path(name).filename() == name) {
          previous.push_back(name);
        }
      }
    }
  }
  Exporter ex(options, *dir);
  ex.manifest().title = input.title;
  ex.manifest().colour_mode = options.colour_mode;
  ex.manifest().legend = options.legend;
  for (size_t i = 0; i < input.snapshots.size(); ++i) {
    ex.manifest().times_s.push_back(input.snapshots[i].time_s);
    if (Status s = export_snapshot(ex, input.snapshots[i], i); !s) return s;
  }
  if (wants(options, Layer::kGroundTruth)) {
    for (size_t i = 0; i < input.ground_truth.size(); ++i) {
      const GroundTruthMesh& gt = input.ground_truth[i];
      if (gt.mesh.empty()) continue;
      const std::string what = "ground truth " + std::to_string(i);
      if (Status s = validate_mesh(gt.mesh, what); !s) return s;
      char idx[32];
      std::snprintf(idx, sizeof(idx), "%03zu", i);
      const std::string name = sanitize_name(gt.name, options.max_name_length);
      // Ground truth keeps its own colours: distance colouring means nothing for it.
      GlbNode node{std::string("gt_") + idx + "_" + name,
                   to_string(Layer::kGroundTruth),
                   gt.instance_id,
                   gt.name,
                   {mesh_drawable(gt.mesh, ColourMode::kRecorded, options.legend)}};
      ManifestEntry e;
      e.layer = node.layer;
      e.instance_id = gt.instance_id;
      e.class_name = gt.name;
      e.colour_mode = to_string(ColourMode::kRecorded);
      if (Status s = ex.write_layer(node.name, e, node, "ground truth " + name); !s) return s;
    }
  }
  if (options.viewer_page) {
    ViewerPage& page = ex.page();
    page.title = input.title;
    page.times_s = ex.manifest().times_s;
    if (options.colour_mode == ColourMode::kObservedDistance) page.legend = options.legend;
    const std::string html = render_viewer_page(page);
    ManifestEntry e;
    e.layer = "viewer";
    e.format = "html";
    if (Status s = ex.write("index.html", html, e); !s) return s;
  }
  Manifest manifest = ex.manifest();
  ManifestEntry self;
  self.layer = "manifest";
  self.format = "json";
  self.file = "manifest.json";
  manifest.files.push_back(self);
  if (Status s = ex.write("manifest.json", manifest.to_json(), ManifestEntry{}); !s) return s;
  for (const std::string& name : previous) {
    std::error_code ec;
    const auto p = *dir / name;
    if (!ex.wrote(name) &&
        std::filesystem::is_regular_file(std::filesystem::symlink_status(p, ec))) {
      std::filesystem::remove(p, ec);
    }
  }
  return manifest;
}

}  // namespace semexp::viewer_export
