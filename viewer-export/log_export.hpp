#pragma once
// Viewer export of a log (issue: "semexp export"): replay rebuilds the maps, and at each
// requested time the background mesh, the object meshes, the MAV's path so far, the last
// planning iteration's candidates and the occupancy leaves are taken as one snapshot; the
// scene's ground-truth meshes come from the scene the log names. export_all() writes them.

#include <string>
#include <vector>

#include "common/result.hpp"
#include "viewer-export/export.hpp"

namespace semexp::viewer_export {

struct LogExportOptions {
  std::vector<double> at_s;  // log times (seconds), at most 100, 1 ms apart; empty = the end
  // Empty: the scene the log names. A scene whose checksum differs from the one the log
  // recorded is an error (the log was recorded on another scene).
  std::string gt_scene;
  // The ground truth was asked for by name: a log naming no scene is then an error (else the
  // layer is skipped).
  bool gt_required = false;
};

// Builds the export input of a log. Errors name the log.
Result<ExportInput> export_input_from_log(const std::string& log_path,
                                          const LogExportOptions& options,
                                          const ExportOptions& export_options);

}  // namespace semexp::viewer_export
