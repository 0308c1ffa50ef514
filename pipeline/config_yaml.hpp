#pragma once
// The pipeline's configuration as YAML text, camera included: what a log stores so that replay
// builds the same pipeline whatever recorded the run (simulator, dataset import, a flight
// stack). Parsing is of text only (no file I/O); unknown keys, wrong types and out-of-range
// values are errors naming `source`, the key and the line.

#include <string>

#include "common/result.hpp"
#include "pipeline/pipeline.hpp"

namespace semexp::pipeline {

std::string pipeline_config_to_yaml(const PipelineConfig& config);

// Applies `yaml_text` on top of `base` (keys absent keep base's values) and validates.
Result<PipelineConfig> parse_pipeline_config(const std::string& yaml_text,
                                             const std::string& source,
                                             const PipelineConfig& base = PipelineConfig{});

}  // namespace semexp::pipeline
