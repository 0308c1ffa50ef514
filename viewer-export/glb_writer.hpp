#pragma once
// glTF 2.0 binary (GLB) written by hand: one node per GlbNode, one mesh primitive per Drawable
// (TRIANGLES, LINES or LINE_STRIP), POSITION (with min/max), NORMAL for triangles, COLOR_0 and
// uint32 indices; a JSON chunk padded with spaces and a BIN chunk padded with zeros to 4 bytes.
// glTF is Y-up: positions and normals are written as (x, z, -y) of the Z-up world.
// Node names carry the layer, instance id and sanitised class; `extras` carry the raw values.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "viewer-export/geometry.hpp"

namespace semexp::viewer_export {

// glTF's COLOR_0 is linear: the writer converts the meshes' sRGB bytes (as cameras and the
// other formats store them) to linear values, so viewers show the recorded colours.
enum class GlbColourEncoding {
  kFloat,         // VEC3 floats in [0, 1]: 12 bytes a vertex, exact
  kUnsignedByte,  // VEC4 normalized unsigned bytes (alpha 255): 4 bytes a vertex, dark
                  // colours quantised coarsely after linearisation
};

// sRGB byte to linear [0, 1] (the IEC 61966-2-1 transfer function) and back.
float srgb_to_linear(uint8_t c);
uint8_t linear_to_srgb(float v);

struct GlbOptions {
  GlbColourEncoding colours = GlbColourEncoding::kFloat;
  bool normals = true;  // NORMAL for primitives with triangles
};

struct GlbNode {
  std::string name;  // used as given (callers pass sanitised names)
  std::string layer;
  std::optional<uint32_t> instance_id;
  std::string class_name;  // untrusted; JSON-escaped into extras, invalid UTF-8 replaced
  std::vector<Drawable> drawables;
};

// The GLB bytes. Fails (kBadInput, naming the node) on inconsistent drawables; nodes without
// geometry are written as empty nodes.
Result<std::vector<uint8_t>> encode_glb(const std::vector<GlbNode>& nodes,
                                        const GlbOptions& options = {});

}  // namespace semexp::viewer_export
