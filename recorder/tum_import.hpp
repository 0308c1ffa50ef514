#pragma once
// `semexp import tum`: a sequence in the TUM RGB-D layout becomes a log like any other: every
// depth frame (with the nearest RGB image and optional instance masks) goes through the
// Recorder, so the log holds the inputs, the integrate calls and the map deltas, and replay
// maps it again (and verifies it). No planning: the trajectory is the recorded one.

#include <map>
#include <string>

#include "common/result.hpp"
#include "pipeline/pipeline.hpp"
#include "recorder/tum_sequence.hpp"

namespace semexp::recorder {

struct TumImportOptions {
  TumOptions sequence;
  pipeline::PipelineConfig pipeline;  // camera intrinsics included (Table I by default)
  // Instance masks: 16-bit PNGs of instance ids (0 = none), named like the depth images; each
  // id's class from this table (ids not in it are skipped).
  std::map<uint32_t, std::string> mask_classes;
  uint64_t seed = 0;
};

struct TumImportResult {
  size_t frames = 0;
  size_t dropped_without_pose = 0;
  size_t detections = 0;
};

Result<TumImportResult> import_tum(const std::string& dir, const std::string& output,
                                   const TumImportOptions& options);

}  // namespace semexp::recorder
