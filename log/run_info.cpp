#include "log/run_info.hpp"

#include <charconv>

namespace semexp::log {
namespace pb = google::protobuf;

semexp::RunInfo to_run_info(const RunHeader& header) {
  semexp::RunInfo info;
  info.set_format_version(kFormatVersion.to_string());
  info.set_writer_version(header.writer_version);
  info.set_build(header.build);
  info.set_config_yaml(header.config_yaml);
  info.set_pipeline_config_yaml(header.pipeline_config_yaml);
  info.set_seed(header.seed);
  info.set_method(header.method);
  info.set_scene_name(header.scene_name);
  info.set_scene_sha256(header.scene_sha256);
  info.set_scene_instances_sha256(header.scene_instances_sha256);
  info.set_source(header.source);
  return info;
}

std::map<std::string, std::string> run_metadata(const RunHeader& header) {
  return run_metadata(to_run_info(header));
}

std::map<std::string, std::string> run_metadata(const semexp::RunInfo& info) {
  std::map<std::string, std::string> out;
  const pb::Descriptor* d = info.GetDescriptor();
  const pb::Reflection* r = info.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_STRING:
        out[f->name()] = r->GetString(info, f);
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        out[f->name()] = std::to_string(r->GetUInt64(info, f));
        break;
      default:
        break;  // RunInfo has only these two kinds (checked by the tests)
    }
  }
  return out;
}

Result<semexp::RunInfo> parse_run_metadata(const std::map<std::string, std::string>& metadata) {
  semexp::RunInfo info;
  const pb::Descriptor* d = info.GetDescriptor();
  const pb::Reflection* r = info.GetReflection();
  for (const auto& [key, value] : metadata) {
    const pb::FieldDescriptor* f = d->FindFieldByName(key);
    if (f == nullptr) continue;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
      r->SetString(&info, f, value);
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_UINT64) {
      uint64_t v = 0;
      const auto res = std::from_chars(value.data(), value.data() + value.size(), v);
      if (value.empty() || res.ec != std::errc{} || res.ptr != value.data() + value.size()) {
        return error(ErrorCode::kBadInput,
                     "metadata semexp.run: " + key + " '" + value + "' is not an unsigned integer");
      }
      r->SetUInt64(&info, f, v);
    }
  }
  return info;
}

}  // namespace semexp::log
