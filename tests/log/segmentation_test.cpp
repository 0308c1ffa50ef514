#include "log/segmentation.hpp"

#include <gtest/gtest.h>

namespace semexp::log {
namespace {

TEST(LogSegmentation, InstancesRoundTripWithBoxAndArea) {
  semexp::Segmentation seg;
  seg.set_width(5);
  seg.set_height(3);
  const std::vector<uint8_t> mask = {0, 0, 9, 9, 0,  //
                                     0, 0, 9, 0, 0,  //
                                     0, 0, 0, 0, 0};
  auto& inst = add_instance(seg, 4, "chair", 0.75f, mask.data());
  EXPECT_EQ(inst.instance_id(), 4u);
  EXPECT_EQ(inst.area(), 3u);
  EXPECT_EQ(inst.box().x0(), 2u);
  EXPECT_EQ(inst.box().x1(), 4u);
  EXPECT_EQ(inst.box().y1(), 2u);
  auto back = decode_instance_mask(seg, 0);
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(*back, (std::vector<uint8_t>{0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(LogSegmentation, RejectsBadMessages) {
  semexp::Segmentation seg;
  seg.set_frame_index(3);
  seg.set_width(4);
  seg.set_height(4);
  EXPECT_FALSE(decode_instance_mask(seg, 0).is_ok());
  seg.add_instances()->set_mask_rle("\x05");  // 5 of 16 pixels
  auto r = decode_instance_mask(seg, 0);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("frame 3"), std::string::npos);
  seg.set_width(4000000000u);
  EXPECT_FALSE(decode_instance_mask(seg, 0).is_ok());
  EXPECT_FALSE(decode_instance_mask(seg, -1).is_ok());
}

}  // namespace
}  // namespace semexp::log
