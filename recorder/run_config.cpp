#include "recorder/run_config.hpp"

#include <algorithm>
#include <cmath>

#include "common/config_binding.hpp"
#include "common/read_file.hpp"
#include "pipeline/config_describe.hpp"
#include "sim/scene.hpp"

namespace semexp::sim {

template <class V>
void describe(V& v, CameraConfig& c) {
  v.field("width", c.width);
  v.field("height", c.height);
  v.field("fx", c.fx);
  v.field("fy", c.fy);
  v.field("cx", c.cx);
  v.field("cy", c.cy);
  v.field("d_min", c.d_min);
  v.field("d_max", c.d_max);
  v.field("sigma_min", c.sigma_min);
  v.field("sigma_max", c.sigma_max);
  v.field("sigma_scale", c.sigma_scale);
  v.field("noise", c.noise);
  v.field("invalid_classes", c.invalid_classes);
  v.field("invalid_name_patterns", c.invalid_name_patterns);
  v.field("dropout", c.dropout);
  v.field("packet_size", c.packet_size);
}

template <class V>
void describe(V& v, DetectorConfig& c) {
  v.field("classes", c.classes);
  v.field("min_mask_fraction", c.min_mask_fraction);
  v.field("miss_probability", c.miss_probability);
  v.field("bleed_pixels", c.bleed_pixels);
  v.field("confidence_mean", c.confidence_mean);
  v.field("confidence_sigma", c.confidence_sigma);
}

// The camera extrinsic is the fixed default (camera along body x), not a YAML field.
template <class V>
void describe(V& v, MavConfig& c) {
  v.field("v_max", c.v_max);
  v.field("omega_max", c.omega_max);
  v.field("a_max", c.a_max);
  v.field("yaw_acc_max", c.yaw_acc_max);
  v.field("radius", c.radius);
  v.field("rate_hz", c.rate_hz);
  v.field("pass_radius", c.pass_radius);
  v.field("goal_tolerance", c.goal_tolerance);
  v.field("yaw_tolerance", c.yaw_tolerance);
}

}  // namespace semexp::sim

namespace semexp::recorder {

namespace {

const std::vector<std::pair<std::string, Method>> kMethods = {{"semantic", Method::kSemantic},
                                                              {"classic", Method::kClassic}};

}  // namespace

template <class V>
void describe(V& v, LogOptions& c) {
  v.field("compression", c.compression);
  v.field("compression_level", c.compression_level);
  v.field("chunk_size", c.chunk_size);
  v.field("flush_interval_s", c.flush_interval_s);
  v.field("digest_only", c.digest_only);
  v.field("gain_images", c.gain_images);
}

namespace {

template <class V>
void describe_run(V& v, RunConfig& c) {
  v.field("scene", c.scene);
  v.choice("method", c.method, kMethods);
  v.field("seed", c.seed);
  v.field("max_time", c.max_time);
  v.field("camera_rate_hz", c.camera_rate_hz);
  v.field("start_position", c.start_position);
  v.field("start_yaw", c.start_yaw);
  v.field("bounds", c.bounds);
  v.field("flight_z_min", c.flight_z_min);
  v.field("flight_z_max", c.flight_z_max);
  v.field("planning_margin", c.planning_margin);
  v.section("camera", c.camera);
  v.section("detector", c.detector);
  v.section("mav", c.mav);
  v.section("pipeline", c.pipeline);
  v.section("log", c.log);
}

Status prefixed(const Status& s, const std::string& what) {
  return s.is_ok() ? s : Status(s.code(), what + ": " + s.message());
}

}  // namespace

template <class V>
void describe(V& v, RunConfig& c) {
  describe_run(v, c);
}

const char* method_name(Method m) { return m == Method::kClassic ? "classic" : "semantic"; }

Result<Method> parse_method(const std::string& name) {
  for (const auto& [n, m] : kMethods)
    if (n == name) return m;
  return error(ErrorCode::kInvalidArgument,
               "method '" + name + "' is not one of semantic, classic");
}

namespace {
// The writer's options as configured, before the writer's own checks.
log::LogWriterOptions as_writer_options(const LogOptions& l) {
  log::LogWriterOptions o;
  o.compression = mcap::compression_option(l.compression).value_or(mcap::Compression::kZstd);
  o.compression_level = l.compression_level;
  o.chunk_size = l.chunk_size;
  o.flush_interval_ns = uint64_t(std::llround(l.flush_interval_s * 1e9));
  return o;
}
}  // namespace

Status LogOptions::validate() const {
  if (!mcap::compression_option(compression))
    return error(ErrorCode::kInvalidArgument,
                 "log.compression: '" + compression + "' is not one of none, zstd, lz4");
  if (chunk_size < 1024 || chunk_size > (uint64_t(1) << 30))
    return error(ErrorCode::kInvalidArgument, "log.chunk_size: must be in [1 KiB, 1 GiB]");
  if (!(flush_interval_s >= 0.0) || flush_interval_s > 3600.0)
    return error(ErrorCode::kInvalidArgument, "log.flush_interval_s: must be in [0, 3600]");
  // The level's range depends on the compression: the writer's own check, before any flight.
  if (Status s = as_writer_options(*this).validate(); !s) return prefixed(s, "log");
  return Status::ok();
}

Result<log::LogWriterOptions> LogOptions::writer_options() const {
  if (Status s = validate(); !s) return s;
  return as_writer_options(*this);
}

Status RunConfig::validate() const {
  if (scene.empty()) return error(ErrorCode::kInvalidArgument, "scene: empty");
  if (!(max_time > 0.0) || max_time > 1e6)
    return error(ErrorCode::kInvalidArgument, "max_time: must be in (0, 1e6] s");
  if (!(camera_rate_hz > 0.0) || camera_rate_hz > 1000.0)
    return error(ErrorCode::kInvalidArgument, "camera_rate_hz: must be in (0, 1000]");
  if (!start_position.allFinite() || !std::isfinite(start_yaw))
    return error(ErrorCode::kInvalidArgument, "start_position/start_yaw: must be finite");
  if (!(flight_z_min < flight_z_max))
    return error(ErrorCode::kInvalidArgument, "flight_z_min: must be below flight_z_max");
  if (!(planning_margin >= 0.0f) || planning_margin > 1.0f)
    return error(ErrorCode::kInvalidArgument, "planning_margin: must be in [0, 1] m");
  if (Status s = camera.validate(); !s) return prefixed(s, "camera");
  if (Status s = detector.validate(); !s) return prefixed(s, "detector");
  // The simulated detector reports classes of the scenes' vocabulary; a misspelt class, or
  // classes of interest it never reports, found no object and said nothing.
  for (const auto& c : detector.classes) {
    const auto& known = sim::known_classes();
    if (std::find(known.begin(), known.end(), c) == known.end())
      return error(ErrorCode::kInvalidArgument, "detector.classes: unknown class '" + c + "'");
  }
  if (!detector.classes.empty() &&
      std::none_of(pipeline.classes_of_interest.begin(), pipeline.classes_of_interest.end(),
                   [&](const std::string& c) {
                     return std::find(detector.classes.begin(), detector.classes.end(), c) !=
                            detector.classes.end();
                   })) {
    std::string want, have;
    for (const auto& c : pipeline.classes_of_interest) want += (want.empty() ? "" : ", ") + c;
    for (const auto& c : detector.classes) have += (have.empty() ? "" : ", ") + c;
    return error(ErrorCode::kInvalidArgument,
                 "pipeline.classes_of_interest [" + want +
                     "]: the detector reports none of them (detector.classes [" + have + "])");
  }
  if (Status s = mav.validate(); !s) return prefixed(s, "mav");
  if (mav.rate_hz < camera_rate_hz)
    return error(ErrorCode::kInvalidArgument, "mav.rate_hz: must be at least camera_rate_hz");
  if (Status s = resolved_pipeline().validate(); !s) return prefixed(s, "pipeline");
  if (Status s = log.validate(); !s) return s;
  return Status::ok();
}

pipeline::PipelineConfig RunConfig::resolved_pipeline() const {
  pipeline::PipelineConfig p = pipeline;
  p.camera.width = camera.width;
  p.camera.height = camera.height;
  p.camera.fx = camera.fx;
  p.camera.fy = camera.fy;
  p.camera.cx = camera.cx;
  p.camera.cy = camera.cy;
  p.camera.d_min = camera.d_min;
  p.camera.d_max = camera.d_max;
  return p;
}

RunConfig default_run_config(Method method) {
  RunConfig c;
  c.method = method;
  if (method == Method::kClassic) c.pipeline.planner = pipeline::classic_planner_config();
  return c;
}

Result<RunConfig> parse_run_config(const std::string& yaml_text, const std::string& source,
                                   std::optional<Method> method) {
  // The method's preset is the base the file's own values apply to, so a file may still set
  // any planner field of either method.
  RunConfig probe;
  if (Status s = config::load_yaml(yaml_text, source, probe); !s) return s;
  RunConfig c = default_run_config(method ? *method : probe.method);
  if (Status s = config::load_yaml(yaml_text, source, c); !s) return s;
  if (method) c.method = *method;
  if (Status s = c.validate(); !s) return prefixed(s, source);
  return c;
}

Result<RunConfig> load_run_config(const std::string& path, std::optional<Method> method) {
  auto text = read_file(path);
  if (!text) return text.status();
  return parse_run_config(*text, path, method);
}

std::string to_yaml(const RunConfig& config) {
  RunConfig copy = config;
  return config::to_yaml(copy);
}

}  // namespace semexp::recorder
