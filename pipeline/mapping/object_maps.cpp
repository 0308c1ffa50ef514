#include "pipeline/mapping/object_maps.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "pipeline/mapping/depth_frame.hpp"

namespace semexp::pipeline {

Status validate_object_frame(const DepthFrame& frame, const Image<float>& background_depth) {
  const PinholeCamera& c = frame.camera;
  auto bad = [](const std::string& m) { return error(ErrorCode::kBadInput, "frame: " + m); };
  if (c.width <= 0 || c.height <= 0 || c.width > 16384 || c.height > 16384)
    return bad("camera size " + std::to_string(c.width) + "x" + std::to_string(c.height));
  if (!(c.fx > 0 && c.fy > 0 && std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) &&
        std::isfinite(c.cy)))
    return bad("camera intrinsics must be finite with fx, fy > 0");
  if (!(c.d_min > 0 && c.d_max > c.d_min && std::isfinite(c.d_max)))
    return bad("camera depth range must satisfy 0 < d_min < d_max");
  auto size_ok = [&](int w, int h, size_t n) {
    return w == c.width && h == c.height && n == size_t(w) * size_t(h);
  };
  if (!size_ok(frame.depth.width, frame.depth.height, frame.depth.data.size()))
    return bad("depth image is " + std::to_string(frame.depth.width) + "x" +
               std::to_string(frame.depth.height) + ", the camera " + std::to_string(c.width) +
               "x" + std::to_string(c.height));
  if (!frame.rgb.empty() && !size_ok(frame.rgb.width, frame.rgb.height, frame.rgb.data.size()))
    return bad("colour image is " + std::to_string(frame.rgb.width) + "x" +
               std::to_string(frame.rgb.height) + ", the camera " + std::to_string(c.width) + "x" +
               std::to_string(c.height));
  const Eigen::Matrix3f R = frame.T_WC.linear();
  if (!frame.T_WC.matrix().allFinite()) return bad("pose T_WC is not finite");
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3f::Identity(), 1e-3f) || R.determinant() < 0)
    return bad("pose T_WC rotation is not orthonormal");
  if (const size_t i = first_bad_depth(frame.depth.data.data(), frame.depth.data.size());
      i < frame.depth.data.size())
    return bad("depth at pixel (" + std::to_string(i % size_t(c.width)) + ", " +
               std::to_string(i / size_t(c.width)) + ") is " + std::to_string(frame.depth.data[i]) +
               " (must be finite and >= 0; 0 = invalid)");
  if (!background_depth.empty()) {
    if (!size_ok(background_depth.width, background_depth.height, background_depth.data.size()))
      return bad("background depth is " + std::to_string(background_depth.width) + "x" +
                 std::to_string(background_depth.height) + ", the camera " +
                 std::to_string(c.width) + "x" + std::to_string(c.height));
    if (const size_t k =
            first_bad_depth(background_depth.data.data(), background_depth.data.size());
        k < background_depth.data.size())
      return bad("background depth at pixel (" + std::to_string(k % size_t(c.width)) + ", " +
                 std::to_string(k / size_t(c.width)) + ") is not finite and >= 0");
  }
  return Status::ok();
}

ObjectMaps::ObjectMaps(const ObjectMapConfig& map_config, const MatchingConfig& matching_config)
    : map_config_(map_config), matching_config_(matching_config) {
  config_status_ = map_config_.validate();
  if (config_status_.is_ok()) config_status_ = matching_config_.validate();
}

const ObjectMap* ObjectMaps::find(uint32_t id) const {
  auto it = std::lower_bound(objects_.begin(), objects_.end(), id,
                             [](const auto& o, uint32_t v) { return o->id() < v; });
  return it != objects_.end() && (*it)->id() == id ? it->get() : nullptr;
}

ObjectMap* ObjectMaps::find_mutable(uint32_t id) { return const_cast<ObjectMap*>(find(id)); }

std::vector<const ObjectMap*> ObjectMaps::object_list() const {
  std::vector<const ObjectMap*> objs;
  for (const auto& o : objects_) objs.push_back(o.get());
  return objs;
}

ObjectMaskImage ObjectMaps::render(const PinholeCamera& camera, const Eigen::Isometry3f& T_WC,
                                   const Image<float>& background_depth) const {
  return render_object_masks(object_list(), camera, T_WC, background_depth, matching_config_);
}

std::vector<uint32_t> ObjectMaps::merge_duplicates(
    std::vector<std::pair<uint32_t, uint32_t>>& merged) {
  std::vector<uint32_t> targets;
  const float share = matching_config_.merge_inside_share;
  if (share <= 0.0f) return targets;
  const float tol = matching_config_.occlusion_tolerance;
  std::vector<char> involved(objects_.size(), 0);  // one merge per object per frame
  for (size_t b = 0; b < objects_.size(); ++b) {
    const ObjectMap& B = *objects_[b];
    if (involved[b] || B.extent().isEmpty()) continue;
    size_t total = 0;
    for (size_t a = 0; a < objects_.size(); ++a) {
      const ObjectMap& A = *objects_[a];
      if (a == b || involved[a] || A.extent().isEmpty() || A.class_name() != B.class_name() ||
          A.resolution() != B.resolution())
        continue;
      Eigen::AlignedBox3f grown = A.extent();
      grown.min().array() -= tol;
      grown.max().array() += tol;
      if (!grown.intersects(B.extent())) continue;
      const std::pair<uint64_t, uint64_t> revisions{A.revision(), B.revision()};
      auto known = not_duplicates_.find({A.id(), B.id()});
      if (known != not_duplicates_.end() && known->second == revisions) continue;
      const size_t inside = B.surface_voxels_inside(grown, &total);
      if (total == 0 || float(inside) < share * float(total)) {
        not_duplicates_[{A.id(), B.id()}] = revisions;
        continue;
      }
      // B duplicates A: the older of the two takes the other in.
      const size_t keep = std::min(a, b), drop = std::max(a, b);
      objects_[keep]->merge_from(*objects_[drop]);
      merged.emplace_back(objects_[drop]->id(), objects_[keep]->id());
      targets.push_back(objects_[keep]->id());
      involved[a] = involved[b] = 1;
      break;
    }
  }
  if (merged.empty()) return targets;
  // Drop the fused objects (ids ascending: objects_ is in id order).
  std::sort(merged.begin(), merged.end());
  std::sort(targets.begin(), targets.end());
  std::vector<std::unique_ptr<ObjectMap>> kept;
  for (auto& o : objects_) {
    const bool gone = std::any_of(merged.begin(), merged.end(),
                                  [&](const auto& m) { return m.first == o->id(); });
    if (!gone) kept.push_back(std::move(o));
  }
  objects_ = std::move(kept);
  // Forget the pairs of the fused objects (ids are never reused).
  std::erase_if(not_duplicates_, [&](const auto& entry) {
    return std::any_of(merged.begin(), merged.end(), [&](const auto& m) {
      return m.first == entry.first.first || m.first == entry.first.second;
    });
  });
  return targets;
}

Result<ObjectsUpdate> ObjectMaps::integrate(const DepthFrame& frame,
                                            const std::vector<Detection>& detections,
                                            const Image<float>& background_depth) {
  if (!config_status_) return config_status_;
  if (Status s = validate_object_frame(frame, background_depth); !s) return s;
  if (Status s = validate_detections(detections, frame.camera); !s) return s;
  const PinholeCamera& cam = frame.camera;
  const int W = cam.width, H = cam.height;
  if (!labels_.same_size(W, H)) labels_ = Image<uint8_t>(W, H, 0);

  ObjectsUpdate update;
  const std::vector<uint32_t> merge_targets = merge_duplicates(update.delta.merged);
  render_object_masks(object_list(), cam, frame.T_WC, background_depth, matching_config_, rendered_,
                      zbuf_);
  const ObjectMaskImage& rendered = rendered_;
  std::map<uint32_t, std::string> classes;
  std::map<uint32_t, Eigen::AlignedBox3f> extents;
  for (const auto& o : objects_) {
    classes[o->id()] = o->class_name();
    extents[o->id()] = o->extent();
  }
  update.decisions = associate(detections, frame, rendered, classes, matching_config_, extents);

  // Work list: (object or nullptr for new, detection index or -1).
  struct Job {
    ObjectMap* object;
    int detection;
  };
  std::vector<Job> jobs;
  std::vector<bool> detected(objects_.size(), false);
  for (const MatchDecision& m : update.decisions) {
    if (m.outcome == MatchOutcome::kMatched) {
      jobs.push_back({find_mutable(m.object_id), m.detection});
      ++update.matched;
    } else if (m.outcome == MatchOutcome::kDiscardedSmall) {
      ++update.discarded_small;
    } else if (m.outcome == MatchOutcome::kDiscardedDepth) {
      ++update.discarded_depth;
    } else if (m.outcome == MatchOutcome::kDiscardedCovered) {
      ++update.discarded_covered;
    }
  }
  for (const auto& j : jobs) {
    for (size_t i = 0; i < objects_.size(); ++i) {
      if (objects_[i].get() == j.object) detected[i] = true;
    }
  }
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (detected[i]) continue;
    auto it = rendered.visible.find(objects_[i]->id());
    if (it == rendered.visible.end() ||
        it->second.pixels < size_t(matching_config_.min_visible_pixels))
      continue;
    jobs.push_back({objects_[i].get(), -1});
    update.undetected_visible.push_back(objects_[i]->id());
  }
  std::sort(jobs.begin(), jobs.end(),
            [](const Job& a, const Job& b) { return a.object->id() < b.object->id(); });
  std::sort(update.undetected_visible.begin(), update.undetected_visible.end());
  for (const MatchDecision& m : update.decisions) {
    if (m.outcome == MatchOutcome::kCreated) jobs.push_back({nullptr, m.detection});
  }

  std::vector<std::unique_ptr<ObjectMap>> created;
  std::vector<uint32_t> emitted;  // ids with an entry
  auto emit_entry = [&](ObjectMap& obj, bool is_new) {
    ObjectDeltaEntry e;
    e.object_id = obj.id();
    e.class_name = obj.class_name();
    e.resolution = obj.resolution();
    e.created = is_new;
    e.extent = obj.extent();
    e.payload = encode_changed_blocks(obj.changed_blocks(), &e.voxels);
    e.digest = entry_digest(e);
    update.changed_voxels += e.voxels;
    update.delta.entries.push_back(std::move(e));
    emitted.push_back(obj.id());
  };
  // Reserved: growing would copy the entries, payloads and all (Eigen's box has no noexcept
  // move, so neither has the entry).
  update.delta.entries.reserve(jobs.size());
  for (const Job& job : jobs) {
    // Labels: detection mask = foreground; the object's rendered pixels outside it =
    // background (or no-foreground for an undetected object).
    int x0 = W, y0 = H, x1 = 0, y1 = 0;
    const uint32_t known_id = job.object ? job.object->id() : 0;
    if (job.object) {
      auto it = rendered.visible.find(known_id);
      if (it != rendered.visible.end()) {
        const auto& s = it->second;
        const uint8_t lab =
            uint8_t(job.detection >= 0 ? PixelLabel::kBackground : PixelLabel::kNoForeground);
        for (int y = s.y0; y < s.y1; ++y) {
          for (int x = s.x0; x < s.x1; ++x) {
            if (rendered.id.at(x, y) == known_id) labels_.at(x, y) = lab;
          }
        }
        x0 = s.x0, y0 = s.y0, x1 = s.x1, y1 = s.y1;
      }
    }
    if (job.detection >= 0) {
      const Image<uint8_t>& mask = detections[size_t(job.detection)].mask;
      for (int y = 0; y < H; ++y) {
        const uint8_t* row = &mask.data[size_t(y) * size_t(W)];
        for (int x = 0; x < W; ++x) {
          // Eight pixels at a time through the (mostly empty) mask.
          if (x % 8 == 0 && x + 8 <= W) {
            uint64_t eight;
            std::memcpy(&eight, row + x, sizeof eight);
            if (eight == 0) {
              x += 7;
              continue;
            }
          }
          if (!row[x]) continue;
          labels_.at(x, y) = uint8_t(PixelLabel::kForeground);
          x0 = std::min(x0, x), x1 = std::max(x1, x + 1);
          y0 = std::min(y0, y), y1 = std::max(y1, y + 1);
        }
      }
    }
    if (x0 < x1 && y0 < y1) {
      ObjectMap* obj = job.object;
      std::unique_ptr<ObjectMap> fresh;
      if (!obj) {
        const std::string& cls = detections[size_t(job.detection)].class_name;
        const uint32_t id = next_id_ + uint32_t(created.size());
        fresh = std::make_unique<ObjectMap>(id, cls, map_config_.resolution_for(cls), map_config_);
        obj = fresh.get();
      }
      const size_t first_new = obj->block_count();
      const Eigen::AlignedBox3f extent_before = obj->extent();
      obj->allocate_from_frame(frame, labels_, x0, y0, x1, y1, fresh != nullptr);
      const size_t changed = obj->integrate(frame, labels_, x0, y0, x1, y1, integrate_scratch_);
      obj->drop_unobserved_blocks(first_new);
      const bool keep = !fresh || fresh->block_count() > 0;
      const bool merged_into =
          std::binary_search(merge_targets.begin(), merge_targets.end(), obj->id());
      if (keep && (changed > 0 || merged_into || !obj->extent().isApprox(extent_before)))
        emit_entry(*obj, fresh != nullptr);
      obj->clear_changes();
      if (fresh) {
        MatchDecision& m = update.decisions[size_t(job.detection)];
        if (keep) {
          m.object_id = fresh->id();
          created.push_back(std::move(fresh));
        } else {
          // Nothing of it could be integrated (no measured point in its mask): no object is
          // created and its id is not used.
          m.outcome = MatchOutcome::kDiscardedDepth;
        }
      }
    }
    // Reset the scratch labels.
    for (int y = y0; y < y1; ++y) {
      std::fill_n(&labels_.data[size_t(y) * size_t(W) + size_t(x0)], size_t(x1 - x0), 0);
    }
  }
  // Objects that took a duplicate in but were not integrated this frame.
  for (uint32_t id : merge_targets) {
    if (std::find(emitted.begin(), emitted.end(), id) != emitted.end()) continue;
    ObjectMap* obj = find_mutable(id);
    emit_entry(*obj, false);
    obj->clear_changes();
  }
  std::sort(update.delta.entries.begin(), update.delta.entries.end(),
            [](const ObjectDeltaEntry& a, const ObjectDeltaEntry& b) {
              return a.object_id < b.object_id;
            });
  update.discarded_depth = 0;
  for (const MatchDecision& m : update.decisions) {
    if (m.outcome == MatchOutcome::kCreated) ++update.created;
    if (m.outcome == MatchOutcome::kDiscardedDepth) ++update.discarded_depth;
  }
  next_id_ += uint32_t(created.size());
  for (auto& c : created) objects_.push_back(std::move(c));
  ++version_;
  update.delta.version = version_;
  update.delta.digest = delta_digest(update.delta);
  return update;
}

Status ObjectMaps::apply_delta(const ObjectsDelta& delta) {
  if (!config_status_) return config_status_;
  if (delta_digest(delta) != delta.digest)
    return error(ErrorCode::kCorrupt,
                 "objects delta " + std::to_string(delta.version) + ": digest mismatch");
  // Check everything before changing anything.
  uint32_t prev_id = 0;
  for (const ObjectDeltaEntry& e : delta.entries) {
    const std::string where = "objects delta " + std::to_string(delta.version) + ": object " +
                              std::to_string(e.object_id);
    if (e.object_id == 0 || e.object_id <= prev_id)
      return error(ErrorCode::kCorrupt, where + ": ids not ascending");
    prev_id = e.object_id;
    if (entry_digest(e) != e.digest) return error(ErrorCode::kCorrupt, where + ": digest mismatch");
    if (e.created && find(e.object_id))
      return error(ErrorCode::kCorrupt, where + ": created again");
    if (!e.created && !find(e.object_id))
      return error(ErrorCode::kNotFound, where + ": unknown object");
    if (e.class_name.empty() || !(e.resolution >= 0.001f && e.resolution <= 1.0f))
      return error(ErrorCode::kCorrupt, where + ": bad class or resolution");
    // A dry run of the payload on a scratch map catches truncation before any change.
    ObjectMap scratch(e.object_id, e.class_name, e.resolution, map_config_);
    if (Status s = apply_changed_blocks(scratch, e.payload, where); !s) return s;
  }
  uint32_t prev_removed = 0;
  for (const auto& [removed, into] : delta.merged) {
    const std::string where = "objects delta " + std::to_string(delta.version) + ": merge of " +
                              std::to_string(removed) + " into " + std::to_string(into);
    if (removed <= prev_removed) return error(ErrorCode::kCorrupt, where + ": ids not ascending");
    prev_removed = removed;
    if (removed == into || !find(removed) || !find(into))
      return error(ErrorCode::kCorrupt, where + ": unknown object");
    for (const ObjectDeltaEntry& e : delta.entries) {
      if (e.object_id == removed)
        return error(ErrorCode::kCorrupt, where + ": the removed object has an entry");
    }
  }
  for (const ObjectDeltaEntry& e : delta.entries) {
    ObjectMap* obj = find_mutable(e.object_id);
    if (e.created) {
      auto fresh =
          std::make_unique<ObjectMap>(e.object_id, e.class_name, e.resolution, map_config_);
      obj = fresh.get();
      auto pos = std::lower_bound(objects_.begin(), objects_.end(), e.object_id,
                                  [](const auto& o, uint32_t v) { return o->id() < v; });
      objects_.insert(pos, std::move(fresh));
      next_id_ = std::max(next_id_, e.object_id + 1);
    }
    Status s = apply_changed_blocks(*obj, e.payload, "objects delta");
    (void)s;  // checked above
    obj->set_extent(e.extent);
    obj->clear_changes();
    obj->recompute_bounds();
  }
  for (const auto& m : delta.merged) {
    const uint32_t removed = m.first;
    objects_.erase(std::find_if(objects_.begin(), objects_.end(),
                                [&](const auto& o) { return o->id() == removed; }));
  }
  version_ = delta.version;
  return Status::ok();
}

std::optional<ObjectHit> ObjectMaps::raycast(const Eigen::Vector3f& origin_W,
                                             const Eigen::Vector3f& dir_W, float t_max) const {
  std::optional<ObjectHit> best;
  for (const auto& o : objects_) {
    auto h = o->raycast(origin_W, dir_W, best ? best->t : t_max);
    if (h && (!best || h->t < best->t)) best = h;
  }
  return best;
}

}  // namespace semexp::pipeline
