#include "log/protobuf_schema.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/descriptor_database.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/stubs/logging.h>

#include <set>
#include <vector>

namespace semexp::log {
namespace pb = google::protobuf;

namespace {

void add_file(const pb::FileDescriptor& file, std::set<std::string>& seen,
              pb::FileDescriptorSet& out) {
  if (!seen.insert(file.name()).second) return;
  for (int i = 0; i < file.dependency_count(); ++i) add_file(*file.dependency(i), seen, out);
  file.CopyTo(out.add_file());
}

std::string serialize_deterministic(const pb::Message& m) {
  std::string out;
  {
    pb::io::StringOutputStream stream(&out);
    pb::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    m.SerializeToCodedStream(&coded);
  }
  return out;
}

class CollectErrors : public pb::DescriptorPool::ErrorCollector {
 public:
  void AddError(const std::string& filename, const std::string& element_name,
                const pb::Message* /*descriptor*/, ErrorLocation /*location*/,
                const std::string& message) override {
    if (!first.empty()) return;
    first = filename + (element_name.empty() ? "" : " (" + element_name + ")") + ": " + message;
  }
  std::string first;
};

}  // namespace

std::string file_descriptor_set(const pb::Descriptor& descriptor) {
  pb::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(*descriptor.file(), seen, set);
  return serialize_deterministic(set);
}

struct DynamicSchema::Impl {
  pb::SimpleDescriptorDatabase database;
  CollectErrors errors;
  pb::DescriptorPool pool{&database, &errors};
  pb::DynamicMessageFactory factory{&pool};
};

DynamicSchema::DynamicSchema(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DynamicSchema::~DynamicSchema() = default;

Result<std::unique_ptr<DynamicSchema>> DynamicSchema::build(
    std::string_view message_name, std::span<const uint8_t> descriptor_set) {
  pb::FileDescriptorSet set;
  if (descriptor_set.size() > static_cast<size_t>(INT32_MAX) ||
      !set.ParseFromArray(descriptor_set.data(), static_cast<int>(descriptor_set.size()))) {
    return error(ErrorCode::kBadInput,
                 "schema " + std::string(message_name) + ": not a FileDescriptorSet");
  }
  auto impl = std::make_unique<Impl>();
  std::set<std::string> names;
  for (const auto& file : set.file()) {
    if (!names.insert(file.name()).second) {
      // Some writers repeat a shared import; identical copies are harmless.
      pb::FileDescriptorProto previous;
      if (impl->database.FindFileByName(file.name(), &previous) &&
          serialize_deterministic(previous) == serialize_deterministic(file)) {
        continue;
      }
      return error(ErrorCode::kBadInput, "schema " + std::string(message_name) + ": file " +
                                             file.name() + " appears twice, differently");
    }
    if (!impl->database.Add(file)) {
      return error(ErrorCode::kBadInput, "schema " + std::string(message_name) + ": file " +
                                             file.name() + " conflicts with another file");
    }
  }
  // Imports of well-known types the writer left out.
  std::vector<std::string> pending(names.begin(), names.end());
  for (size_t i = 0; i < pending.size(); ++i) {
    pb::FileDescriptorProto proto;
    if (!impl->database.FindFileByName(pending[i], &proto)) continue;
    for (const auto& dep : proto.dependency()) {
      if (names.count(dep) != 0) continue;
      const pb::FileDescriptor* builtin = pb::DescriptorPool::generated_pool()->FindFileByName(dep);
      if (builtin == nullptr || dep.rfind("google/protobuf/", 0) != 0) continue;
      pb::FileDescriptorProto copy;
      builtin->CopyTo(&copy);
      impl->database.Add(copy);
      names.insert(dep);
      pending.push_back(dep);
    }
  }
  const pb::Descriptor* descriptor = impl->pool.FindMessageTypeByName(std::string(message_name));
  if (descriptor == nullptr) {
    std::string why = impl->errors.first.empty()
                          ? "the FileDescriptorSet does not define it"
                          : "the FileDescriptorSet does not build: " + impl->errors.first;
    return error(ErrorCode::kBadInput, "schema " + std::string(message_name) + ": " + why);
  }
  std::unique_ptr<DynamicSchema> schema(new DynamicSchema(std::move(impl)));
  schema->descriptor_ = descriptor;
  return schema;
}

Result<std::unique_ptr<pb::Message>> DynamicSchema::parse(std::span<const uint8_t> data) const {
  const pb::Message* prototype = impl_->factory.GetPrototype(descriptor_);
  if (prototype == nullptr) {
    return error(ErrorCode::kBadInput, "schema " + descriptor_->full_name() + ": no prototype");
  }
  std::unique_ptr<pb::Message> message(prototype->New());
  if (data.size() > static_cast<size_t>(INT32_MAX) ||
      !message->ParseFromArray(data.data(), static_cast<int>(data.size()))) {
    return error(ErrorCode::kBadInput,
                 "message is not a valid " + descriptor_->full_name() + " encoding");
  }
  return message;
}

void silence_protobuf_logging() { pb::SetLogHandler(nullptr); }

}  // namespace semexp::log
