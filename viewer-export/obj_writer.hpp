#pragma once
// Wavefront OBJ with vertex colours as the common `v x y z r g b` extension (colours in [0, 1];
// read by assimp, MeshLab, CloudCompare and Blender), `f` triangles and `l` lines (a strip as
// one polyline). OBJ carries no min_distance: use PLY for that.

#include <string>
#include <string_view>

#include "viewer-export/geometry.hpp"

namespace semexp::viewer_export {

// The file's text. `object_name` must be a sanitised name (it is written after `o`).
std::string encode_obj(const Drawable& d, std::string_view object_name);

}  // namespace semexp::viewer_export
