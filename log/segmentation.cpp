#include "log/segmentation.hpp"

#include "log/mask_rle.hpp"

namespace semexp::log {

semexp::Segmentation::Instance& add_instance(semexp::Segmentation& seg, uint32_t instance_id,
                                             std::string class_name, float confidence,
                                             const uint8_t* mask) {
  const int w = static_cast<int>(seg.width()), h = static_cast<int>(seg.height());
  auto* instance = seg.add_instances();
  instance->set_instance_id(instance_id);
  instance->set_class_name(std::move(class_name));
  instance->set_confidence(confidence);
  instance->set_mask_rle(encode_mask_rle(mask, w, h));
  const MaskStats stats = mask_stats(mask, w, h);
  instance->set_area(stats.area);
  auto* box = instance->mutable_box();
  box->set_x0(stats.x0);
  box->set_y0(stats.y0);
  box->set_x1(stats.x1);
  box->set_y1(stats.y1);
  return *instance;
}

Result<std::vector<uint8_t>> decode_instance_mask(const semexp::Segmentation& seg, int index) {
  if (index < 0 || index >= seg.instances_size()) {
    return error(ErrorCode::kBadInput, "segmentation of frame " +
                                           std::to_string(seg.frame_index()) + ": no instance " +
                                           std::to_string(index));
  }
  if (seg.width() > 1u << 20 || seg.height() > 1u << 20) {
    return error(ErrorCode::kBadInput, "segmentation of frame " +
                                           std::to_string(seg.frame_index()) + ": size " +
                                           std::to_string(seg.width()) + " x " +
                                           std::to_string(seg.height()) + " out of range");
  }
  auto mask = decode_mask_rle(seg.instances(index).mask_rle(), static_cast<int>(seg.width()),
                              static_cast<int>(seg.height()));
  if (!mask.is_ok()) {
    return error(ErrorCode::kBadInput, "segmentation of frame " +
                                           std::to_string(seg.frame_index()) + ", instance " +
                                           std::to_string(index) + ": " + mask.status().message());
  }
  return mask;
}

}  // namespace semexp::log
