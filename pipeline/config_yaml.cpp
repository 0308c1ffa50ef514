#include "pipeline/config_yaml.hpp"

#include "common/config_binding.hpp"
#include "pipeline/config_describe.hpp"

namespace semexp::pipeline {

template <class V>
void describe(V& v, PinholeCamera& c) {
  v.field("width", c.width);
  v.field("height", c.height);
  v.field("fx", c.fx);
  v.field("fy", c.fy);
  v.field("cx", c.cx);
  v.field("cy", c.cy);
  v.field("d_min", c.d_min);
  v.field("d_max", c.d_max);
}

namespace {

// The pipeline with its camera: the layout of a log's pipeline_config_yaml.
struct WithCamera {
  PipelineConfig* config;
};
template <class V>
void describe(V& v, WithCamera& c) {
  v.section("camera", c.config->camera);
  describe(v, *c.config);
}

}  // namespace

std::string pipeline_config_to_yaml(const PipelineConfig& config) {
  PipelineConfig copy = config;
  WithCamera w{&copy};
  return config::to_yaml(w);
}

Result<PipelineConfig> parse_pipeline_config(const std::string& yaml_text,
                                             const std::string& source,
                                             const PipelineConfig& base) {
  PipelineConfig c = base;
  WithCamera w{&c};
  if (Status s = config::load_yaml(yaml_text, source, w); !s) return s;
  if (Status s = c.validate(); !s) return Status(s.code(), source + ": " + s.message());
  return c;
}

}  // namespace semexp::pipeline
