#pragma once
// PLY written by hand (Debian's assimp binary PLY exporter corrupts files with vertex colours):
// vertex x y z (float), red green blue (uchar), scalar_min_distance (float, metres; -1 = never
// observed), face vertex_indices (list uchar int), edge vertex1 vertex2 (int) for lines.
// The `scalar_` prefix is CloudCompare's convention: it loads the property as a scalar field
// named "min_distance"; other readers see a plain float property.

#include <string>
#include <string_view>

#include "viewer-export/geometry.hpp"

namespace semexp::viewer_export {

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

const char* to_string(PlyEncoding encoding);

// The file's bytes. `comment` goes into the header (line breaks replaced). The drawable must
// be valid (Drawable::validate).
std::string encode_ply(const Drawable& d, PlyEncoding encoding, std::string_view comment = {});

}  // namespace semexp::viewer_export
