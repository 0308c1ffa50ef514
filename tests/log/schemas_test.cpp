// The Foxglove-compatible schemas must keep Foxglove's package, message names, field names,
// numbers and types (facts of the published @foxglove/schemas protobuf definitions), or
// Foxglove and Lichtblick do not display the channels. The node test
// (tests/node/foxglove/validate_foxglove.mjs) checks the same against the npm package itself.
#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "foxglove/ArrowPrimitive.pb.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/CompressedImage.pb.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/PosesInFrame.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace semexp::log {
namespace {
namespace pb = google::protobuf;

// "name:number:type" per field in declaration order, type as in .proto ("repeated " prefix).
std::string signature(const pb::Descriptor& d) {
  std::string out;
  for (int i = 0; i < d.field_count(); ++i) {
    const pb::FieldDescriptor* f = d.field(i);
    std::string type;
    if (f->message_type() != nullptr) {
      type = f->message_type()->full_name();
    } else if (f->enum_type() != nullptr) {
      type = f->enum_type()->full_name();
    } else {
      type = f->type_name();
    }
    if (!out.empty()) out += " ";
    out +=
        f->name() + ":" + std::to_string(f->number()) + ":" + (f->is_repeated() ? "*" : "") + type;
  }
  return out;
}

TEST(LogFoxgloveSchemas, MatchThePublishedDefinitions) {
  const std::map<std::string, std::string> expected = {
      {"foxglove.RawImage",
       "timestamp:1:google.protobuf.Timestamp frame_id:7:string width:2:fixed32 "
       "height:3:fixed32 encoding:4:string step:5:fixed32 data:6:bytes"},
      {"foxglove.CompressedImage",
       "timestamp:1:google.protobuf.Timestamp frame_id:4:string data:2:bytes format:3:string"},
      {"foxglove.CameraCalibration",
       "timestamp:1:google.protobuf.Timestamp frame_id:9:string width:2:fixed32 "
       "height:3:fixed32 distortion_model:4:string D:5:*double K:6:*double R:7:*double "
       "P:8:*double"},
      {"foxglove.PoseInFrame",
       "timestamp:1:google.protobuf.Timestamp frame_id:2:string pose:3:foxglove.Pose"},
      {"foxglove.PosesInFrame",
       "timestamp:1:google.protobuf.Timestamp frame_id:2:string poses:3:*foxglove.Pose"},
      {"foxglove.FrameTransform",
       "timestamp:1:google.protobuf.Timestamp parent_frame_id:2:string child_frame_id:3:string "
       "translation:4:foxglove.Vector3 rotation:5:foxglove.Quaternion"},
      {"foxglove.FrameTransforms", "transforms:1:*foxglove.FrameTransform"},
      {"foxglove.SceneUpdate",
       "deletions:1:*foxglove.SceneEntityDeletion entities:2:*foxglove.SceneEntity"},
      {"foxglove.SceneEntity",
       "timestamp:1:google.protobuf.Timestamp frame_id:2:string id:3:string "
       "lifetime:4:google.protobuf.Duration frame_locked:5:bool "
       "metadata:6:*foxglove.KeyValuePair arrows:7:*foxglove.ArrowPrimitive "
       "cubes:8:*foxglove.CubePrimitive spheres:9:*foxglove.SpherePrimitive "
       "cylinders:10:*foxglove.CylinderPrimitive lines:11:*foxglove.LinePrimitive "
       "triangles:12:*foxglove.TriangleListPrimitive texts:13:*foxglove.TextPrimitive "
       "models:14:*foxglove.ModelPrimitive"},
      {"foxglove.SceneEntityDeletion",
       "timestamp:1:google.protobuf.Timestamp type:2:foxglove.SceneEntityDeletion.Type "
       "id:3:string"},
      {"foxglove.CubePrimitive",
       "pose:1:foxglove.Pose size:2:foxglove.Vector3 color:3:foxglove.Color"},
      {"foxglove.SpherePrimitive",
       "pose:1:foxglove.Pose size:2:foxglove.Vector3 color:3:foxglove.Color"},
      {"foxglove.CylinderPrimitive",
       "pose:1:foxglove.Pose size:2:foxglove.Vector3 bottom_scale:3:double top_scale:4:double "
       "color:5:foxglove.Color"},
      {"foxglove.LinePrimitive",
       "type:1:foxglove.LinePrimitive.Type pose:2:foxglove.Pose thickness:3:double "
       "scale_invariant:4:bool points:5:*foxglove.Point3 color:6:foxglove.Color "
       "colors:7:*foxglove.Color indices:8:*fixed32"},
      {"foxglove.TriangleListPrimitive",
       "pose:1:foxglove.Pose points:2:*foxglove.Point3 color:3:foxglove.Color "
       "colors:4:*foxglove.Color indices:5:*fixed32"},
      {"foxglove.TextPrimitive",
       "pose:1:foxglove.Pose billboard:2:bool font_size:3:double scale_invariant:4:bool "
       "color:5:foxglove.Color text:6:string"},
      {"foxglove.ArrowPrimitive",
       "pose:1:foxglove.Pose shaft_length:2:double shaft_diameter:3:double "
       "head_length:4:double head_diameter:5:double color:6:foxglove.Color"},
      {"foxglove.ModelPrimitive",
       "pose:1:foxglove.Pose scale:2:foxglove.Vector3 color:3:foxglove.Color "
       "override_color:4:bool url:5:string media_type:6:string data:7:bytes"},
      {"foxglove.KeyValuePair", "key:1:string value:2:string"},
      {"foxglove.Pose", "position:1:foxglove.Vector3 orientation:2:foxglove.Quaternion"},
      {"foxglove.Vector3", "x:1:double y:2:double z:3:double"},
      {"foxglove.Point3", "x:1:double y:2:double z:3:double"},
      {"foxglove.Quaternion", "x:1:double y:2:double z:3:double w:4:double"},
      {"foxglove.Color", "r:1:double g:2:double b:3:double a:4:double"},
  };
  // Link the generated files in (their descriptors register when the classes are used).
  (void)foxglove::RawImage::descriptor();
  (void)foxglove::CompressedImage::descriptor();
  (void)foxglove::CameraCalibration::descriptor();
  (void)foxglove::PoseInFrame::descriptor();
  (void)foxglove::PosesInFrame::descriptor();
  (void)foxglove::FrameTransforms::descriptor();
  (void)foxglove::SceneUpdate::descriptor();
  for (const auto& [name, sig] : expected) {
    const pb::Descriptor* d = pb::DescriptorPool::generated_pool()->FindMessageTypeByName(name);
    ASSERT_NE(d, nullptr) << name;
    EXPECT_EQ(signature(*d), sig) << name;
    EXPECT_EQ(d->file()->syntax(), pb::FileDescriptor::SYNTAX_PROTO3) << name;
    EXPECT_EQ(d->file()->name(), "foxglove/" + d->name() + ".proto") << name;
  }
  const auto* deletion = foxglove::SceneEntityDeletion::Type_descriptor();
  EXPECT_EQ(deletion->FindValueByName("MATCHING_ID")->number(), 0);
  EXPECT_EQ(deletion->FindValueByName("ALL")->number(), 1);
  const auto* line = foxglove::LinePrimitive::Type_descriptor();
  EXPECT_EQ(line->FindValueByName("LINE_STRIP")->number(), 0);
  EXPECT_EQ(line->FindValueByName("LINE_LOOP")->number(), 1);
  EXPECT_EQ(line->FindValueByName("LINE_LIST")->number(), 2);
}

}  // namespace
}  // namespace semexp::log
