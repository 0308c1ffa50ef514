#pragma once
// The offline viewer: one self-contained HTML page (three.js inlined at build time, the scene
// embedded as base64 GLB) that loads nothing from the network. Per-layer toggles, a time slider
// when there are several times, a legend for distance colouring. When everything has loaded
// the page sets document.title to "ready" (or "error: ..." and lists errors in #errors).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "viewer-export/colour.hpp"

namespace semexp::viewer_export {

struct ViewerLayer {
  std::string kind;   // "background", "objects", "path", "candidates", "ground_truth"
  std::string label;  // shown as text
  std::optional<size_t> time_index;  // into ViewerPage::times_s; absent = shown at every time
  std::optional<uint32_t> instance_id;
  std::string class_name;  // untrusted; only ever shown as text
  std::vector<uint8_t> glb;
};

struct ViewerPage {
  std::string title;
  std::vector<double> times_s;
  std::vector<ViewerLayer> layers;
  std::optional<DistanceLegend> legend;  // set when meshes are coloured by observed distance
};

// The page's HTML. Strings from the input are JSON-escaped with '<', '>' and '&' as \u escapes,
// so nothing in a class name can close a script element.
std::string render_viewer_page(const ViewerPage& page);

// The page template with three.js inlined (generated at build time from viewer-export/web/).
std::string viewer_page_template();

}  // namespace semexp::viewer_export
