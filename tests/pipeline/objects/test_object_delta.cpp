#include "pipeline/mapping/object_delta.hpp"

#include <gtest/gtest.h>

#include "pipeline/mapping/object_maps.hpp"
#include "tests/pipeline/objects/synthetic.hpp"

namespace semexp::pipeline {
namespace {

using test::detection_of;
using test::look_at;
using test::render;
using test::Shape;

std::vector<Shape> scene() {
  return {Shape::box({4.0f, -4.0f, 0.0f}, {4.1f, 4.0f, 3.0f}, 0, {80, 80, 80}),
          Shape::box({2.0f, -0.45f, 0.0f}, {2.4f, -0.05f, 0.8f}, 1, {200, 30, 30}),
          Shape::sphere({2.6f, 0.5f, 0.6f}, 0.25f, 2, {30, 200, 30})};
}

test::Rendered frame(int i) {
  const float y = -0.2f + 0.1f * float(i);
  return render(scene(), look_at({0.3f, y, 0.9f}, {3.0f, y, 0.4f}));
}

std::vector<Detection> detections(const test::Rendered& r, int i) {
  std::vector<Detection> d = {detection_of(r, 1, "chair")};
  if (i != 2) d.push_back(detection_of(r, 2, "ball"));  // the ball is undetected in frame 2
  return d;
}

void expect_same_maps(const ObjectMaps& a, const ObjectMaps& b) {
  ASSERT_EQ(a.objects().size(), b.objects().size());
  EXPECT_EQ(a.version(), b.version());
  for (size_t i = 0; i < a.objects().size(); ++i) {
    const ObjectMap& x = *a.objects()[i];
    const ObjectMap& y = *b.objects()[i];
    EXPECT_EQ(x.id(), y.id());
    EXPECT_EQ(x.class_name(), y.class_name());
    EXPECT_EQ(x.resolution(), y.resolution());
    EXPECT_TRUE(x.extent().isApprox(y.extent(), 0.0f));
    EXPECT_TRUE(x.bounds().isApprox(y.bounds(), 0.0f));
    const auto bx = x.sorted_block_coords(), by = y.sorted_block_coords();
    ASSERT_EQ(bx, by) << "object " << x.id();
    for (const auto& c : bx) ASSERT_TRUE(x.block(c)->voxels == y.block(c)->voxels);
    EXPECT_EQ(x.mesh().faces, y.mesh().faces);
  }
}

TEST(ObjectDelta, SameInputsSameBytesAndReplayReproducesTheMaps) {
  ObjectMaps a(ObjectMapConfig{}, MatchingConfig{}), b(ObjectMapConfig{}, MatchingConfig{});
  ObjectMaps replayed(ObjectMapConfig{}, MatchingConfig{});
  size_t total_bytes = 0;
  for (int i = 0; i < 5; ++i) {
    const auto r = frame(i);
    auto ua = a.integrate(r.frame, detections(r, i), r.frame.depth);
    auto ub = b.integrate(r.frame, detections(r, i), r.frame.depth);
    ASSERT_TRUE(ua.is_ok() && ub.is_ok());
    const auto bytes_a = serialize_objects_delta(ua->delta);
    EXPECT_EQ(bytes_a, serialize_objects_delta(ub->delta)) << "frame " << i;
    EXPECT_EQ(ua->delta.digest, ub->delta.digest);
    EXPECT_FALSE(ua->delta.entries.empty());
    total_bytes += bytes_a.size();
    // Through the byte form, as a log reader would.
    auto parsed = parse_objects_delta(bytes_a);
    ASSERT_TRUE(parsed.is_ok()) << parsed.status().message();
    ASSERT_TRUE(replayed.apply_delta(*parsed).is_ok());
    expect_same_maps(a, replayed);
    if (i == 2) {
      EXPECT_EQ(ua->undetected_visible, std::vector<uint32_t>{2});
    }
  }
  EXPECT_GT(total_bytes, 1000u);
  // The replayed maps keep integrating exactly like the original.
  const auto r = frame(5);
  auto ua = a.integrate(r.frame, detections(r, 5), r.frame.depth);
  auto ur = replayed.integrate(r.frame, detections(r, 5), r.frame.depth);
  ASSERT_TRUE(ua.is_ok() && ur.is_ok());
  EXPECT_EQ(serialize_objects_delta(ua->delta), serialize_objects_delta(ur->delta));
  for (size_t k = 0; k < ua->decisions.size(); ++k) {
    EXPECT_EQ(ua->decisions[k].object_id, ur->decisions[k].object_id);
    EXPECT_EQ(ua->decisions[k].outcome, MatchOutcome::kMatched);
  }
}

TEST(ObjectDelta, DifferentInputsDifferentDigest) {
  ObjectMaps a(ObjectMapConfig{}, MatchingConfig{}), b(ObjectMapConfig{}, MatchingConfig{});
  auto r = frame(0);
  auto ua = a.integrate(r.frame, detections(r, 0), r.frame.depth);
  for (size_t k = 0; k < r.instance.data.size(); ++k) {
    if (r.instance.data[k] == 1) r.frame.depth.data[k] += 0.005f;
  }
  auto ub = b.integrate(r.frame, detections(r, 0), r.frame.depth);
  ASSERT_TRUE(ua.is_ok() && ub.is_ok());
  EXPECT_NE(ua->delta.digest, ub->delta.digest);
}

TEST(ObjectDelta, CorruptOrMisfittingDeltasAreRejectedWithoutChange) {
  ObjectMaps a(ObjectMapConfig{}, MatchingConfig{});
  const auto r = frame(0);
  auto ua = a.integrate(r.frame, detections(r, 0), r.frame.depth);
  ASSERT_TRUE(ua.is_ok());
  const auto bytes = serialize_objects_delta(ua->delta);
  // Every truncation and a flipped byte at many positions: an error, never a crash.
  for (size_t n = 0; n < bytes.size(); n += std::max<size_t>(1, bytes.size() / 97)) {
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(n));
    EXPECT_FALSE(parse_objects_delta(cut).is_ok()) << n;
  }
  for (size_t k = 0; k < bytes.size(); k += std::max<size_t>(1, bytes.size() / 211)) {
    auto bad = bytes;
    bad[k] ^= 0x5A;
    EXPECT_FALSE(parse_objects_delta(bad).is_ok()) << k;
  }
  // Applying the same creation twice does not fit.
  ObjectMaps b(ObjectMapConfig{}, MatchingConfig{});
  ASSERT_TRUE(b.apply_delta(ua->delta).is_ok());
  const Status again = b.apply_delta(ua->delta);
  EXPECT_FALSE(again.is_ok());
  EXPECT_NE(again.message().find("created again"), std::string::npos);
  // A payload that lies about its length, with a recomputed digest: rejected, nothing changes.
  ObjectsDelta d = ua->delta;
  d.entries[0].payload.pop_back();
  d.entries[0].digest = entry_digest(d.entries[0]);
  d.digest = delta_digest(d);
  ObjectMaps c(ObjectMapConfig{}, MatchingConfig{});
  EXPECT_FALSE(c.apply_delta(d).is_ok());
  EXPECT_TRUE(c.objects().empty());
  // An update of an unknown object.
  ObjectsDelta u = ua->delta;
  for (auto& e : u.entries) {
    e.created = false;
    e.digest = entry_digest(e);
  }
  u.digest = delta_digest(u);
  EXPECT_EQ(ObjectMaps(ObjectMapConfig{}, MatchingConfig{}).apply_delta(u).code(),
            ErrorCode::kNotFound);
  // Merges (format 2): of an unknown object, of an object into itself, or of one that also has
  // an entry are rejected without change; every truncation of the bytes fails to parse.
  auto merge = [&](uint32_t removed, uint32_t into) {
    ObjectsDelta m;
    m.version = b.version() + 1;
    m.merged = {{removed, into}};
    m.digest = delta_digest(m);
    return m;
  };
  for (const auto& [removed, into] : {std::pair{7u, 1u}, std::pair{1u, 1u}, std::pair{1u, 9u}}) {
    const Status st = b.apply_delta(merge(removed, into));
    EXPECT_EQ(st.code(), ErrorCode::kCorrupt) << removed << " into " << into;
    EXPECT_EQ(b.objects().size(), 2u);
  }
  const auto m_bytes = serialize_objects_delta(merge(2, 1));
  ASSERT_EQ(m_bytes[4], 2);
  for (size_t n = 0; n < m_bytes.size(); ++n)
    EXPECT_FALSE(parse_objects_delta({m_bytes.begin(), m_bytes.begin() + long(n)}).is_ok()) << n;
  auto parsed = parse_objects_delta(m_bytes);
  ASSERT_TRUE(parsed.is_ok()) << parsed.status().message();
  ASSERT_TRUE(b.apply_delta(*parsed).is_ok());
  ASSERT_EQ(b.objects().size(), 1u);
  EXPECT_EQ(b.objects()[0]->id(), 1u);
}

}  // namespace
}  // namespace semexp::pipeline
