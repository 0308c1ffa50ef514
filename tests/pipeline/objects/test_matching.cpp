#include "pipeline/mapping/matching.hpp"

#include <gtest/gtest.h>

#include "pipeline/mapping/object_maps.hpp"
#include "tests/pipeline/objects/synthetic.hpp"

namespace semexp::pipeline {
namespace {

using test::detection_of;
using test::look_at;
using test::render;
using test::Shape;

// Signed distance to an axis-aligned box.
float box_distance(const Shape& b, const Eigen::Vector3f& p) {
  const Eigen::Vector3f c = 0.5f * (b.a + b.b), h = 0.5f * (b.b - b.a);
  const Eigen::Vector3f q = (p - c).cwiseAbs() - h;
  return q.cwiseMax(0.0f).norm() + std::min(q.maxCoeff(), 0.0f);
}

// Two chairs (boxes): A in front, B behind it and partly hidden by it, and a wall.
struct TwoChairs {
  std::vector<Shape> shapes = {
      Shape::box({4.0f, -4.0f, 0.0f}, {4.1f, 4.0f, 3.0f}, 0, {80, 80, 80}),
      Shape::box({2.0f, -0.45f, 0.0f}, {2.4f, -0.05f, 0.8f}, 1, {200, 30, 30}),
      Shape::box({2.9f, -0.25f, 0.0f}, {3.3f, 0.35f, 0.9f}, 2, {30, 200, 30})};
  Eigen::Isometry3f pose(int i) const {
    const float y = -0.2f + 0.08f * float(i);
    return look_at({0.2f, y, 0.9f}, {3.0f, y, 0.4f});
  }
};

TEST(Matching, ConfigValidation) {
  EXPECT_TRUE(MatchingConfig{}.validate().is_ok());
  MatchingConfig c;
  c.iou_threshold = 0.0f;
  EXPECT_NE(c.validate().message().find("iou_threshold"), std::string::npos);
  c = {};
  c.min_mask_fraction = 1.0f;
  EXPECT_NE(c.validate().message().find("min_mask_fraction"), std::string::npos);
  ObjectMaps maps(ObjectMapConfig{}, c);
  const auto r = render(TwoChairs{}.shapes, TwoChairs{}.pose(0));
  EXPECT_EQ(maps.integrate(r.frame, {}, {}).status().code(), ErrorCode::kInvalidArgument);
}

TEST(Matching, TwoChairsWithOcclusionAreMatchedOverASequence) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  std::map<uint32_t, uint32_t> object_of_instance;
  for (int i = 0; i < 6; ++i) {
    const auto r = render(scene.shapes, scene.pose(i));
    // Alternate the detection order: association must not depend on it.
    std::vector<uint32_t> order = i % 2 ? std::vector<uint32_t>{2, 1} : std::vector<uint32_t>{1, 2};
    std::vector<Detection> dets;
    for (uint32_t inst : order) dets.push_back(detection_of(r, inst, "chair"));
    auto up = maps.integrate(r.frame, dets, r.frame.depth);
    ASSERT_TRUE(up.is_ok()) << up.status().message();
    ASSERT_EQ(up->decisions.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      const MatchDecision& m = up->decisions[k];
      ASSERT_NE(m.object_id, 0u);
      if (i == 0) {
        EXPECT_EQ(m.outcome, MatchOutcome::kCreated);
        object_of_instance[order[k]] = m.object_id;
      } else {
        EXPECT_EQ(m.outcome, MatchOutcome::kMatched) << "frame " << i << " det " << k;
        EXPECT_EQ(m.object_id, object_of_instance[order[k]]) << "frame " << i;
        EXPECT_GE(m.iou, 0.5f);
      }
    }
    EXPECT_EQ(maps.objects().size(), 2u) << "frame " << i;
  }
  ASSERT_EQ(maps.objects().size(), 2u);
  // Each object's surface lies on its own box: the occluded chair B took nothing of A.
  for (const auto& [inst, id] : object_of_instance) {
    const ObjectMap* obj = maps.find(id);
    ASSERT_NE(obj, nullptr);
    const Shape& own = scene.shapes[inst];
    const Shape& other = scene.shapes[inst == 1 ? 2 : 1];
    const TriangleMesh m = obj->mesh();
    ASSERT_GT(m.vertices.size(), 100u);
    size_t on_own = 0;
    for (const auto& v : m.vertices) {
      EXPECT_GT(box_distance(other, v), 0.05f)
          << "object " << id << " has a vertex on the other chair";
      on_own += std::abs(box_distance(own, v)) < 0.03f;
    }
    EXPECT_GE(on_own, m.vertices.size() * 95 / 100) << "object " << id;
  }
}

TEST(Matching, RenderedMaskRespectsOcclusion) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  const auto r = render(scene.shapes, scene.pose(0));
  ASSERT_TRUE(maps.integrate(r.frame, {detection_of(r, 1, "chair"), detection_of(r, 2, "chair")},
                             r.frame.depth)
                  .is_ok());
  const auto r2 = render(scene.shapes, scene.pose(1));
  const ObjectMaskImage masks = maps.render(r2.frame.camera, r2.frame.T_WC, r2.frame.depth);
  // Compare with the true instance image: the rendered masks agree on most pixels and never
  // show the hidden chair where the front chair is.
  size_t agree = 0, union_px = 0;
  for (size_t k = 0; k < masks.id.data.size(); ++k) {
    const uint32_t truth = r2.instance.data[k];
    const uint32_t got = masks.id.data[k];
    if (truth == 0 && got == 0) continue;
    ++union_px;
    agree += (truth == 1 && got == 1) || (truth == 2 && got == 2);
    if (truth == 1) {
      EXPECT_NE(got, 2u);
    }
  }
  EXPECT_GE(double(agree) / double(union_px), 0.85);
  // Without background occlusion, a wall in front would not hide them; with a wall-like
  // background depth of 1 m everywhere they are all hidden.
  Image<float> near_wall(320, 240, 1.0f);
  EXPECT_TRUE(maps.render(r2.frame.camera, r2.frame.T_WC, near_wall).visible.empty());
}

TEST(Matching, DetectionOfAnotherClassDoesNotMatch) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  auto r = render(scene.shapes, scene.pose(0));
  ASSERT_TRUE(maps.integrate(r.frame, {detection_of(r, 1, "chair")}, r.frame.depth).is_ok());
  r = render(scene.shapes, scene.pose(1));
  auto up = maps.integrate(r.frame, {detection_of(r, 1, "table")}, r.frame.depth);
  ASSERT_TRUE(up.is_ok());
  EXPECT_EQ(up->decisions[0].outcome, MatchOutcome::kCreated);
  EXPECT_EQ(up->decisions[0].iou, 0.0f);
  ASSERT_EQ(maps.objects().size(), 2u);
  EXPECT_EQ(maps.objects()[1]->class_name(), "table");
  // The chair, visible but not detected as a chair, was integrated without foreground.
  EXPECT_EQ(up->undetected_visible, std::vector<uint32_t>{1});
}

TEST(Matching, UndetectedVisibleObjectGetsDepthButNoForeground) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  for (int i = 0; i < 3; ++i) {
    const auto r = render(scene.shapes, scene.pose(i));
    ASSERT_TRUE(maps.integrate(r.frame, {detection_of(r, 1, "chair"), detection_of(r, 2, "chair")},
                               r.frame.depth)
                    .is_ok());
  }
  ASSERT_EQ(maps.objects().size(), 2u);
  // Snapshot chair A's voxels.
  const ObjectMap& a = *maps.find(1);
  std::map<std::array<int, 3>, std::array<ObjectVoxel, 512>> before;
  for (const auto& bc : a.sorted_block_coords())
    before[{bc.x(), bc.y(), bc.z()}] = a.block(bc)->voxels;
  const auto r = render(scene.shapes, scene.pose(3));
  auto up = maps.integrate(r.frame, {detection_of(r, 2, "chair")}, r.frame.depth);
  ASSERT_TRUE(up.is_ok());
  EXPECT_EQ(up->undetected_visible, std::vector<uint32_t>{1});
  ASSERT_EQ(maps.objects().size(), 2u);
  size_t weight_up = 0, compared = 0;
  for (const auto& bc : a.sorted_block_coords()) {
    auto it = before.find({bc.x(), bc.y(), bc.z()});
    const auto& now = a.block(bc)->voxels;
    for (int i = 0; i < 512; ++i) {
      const ObjectVoxel old = it == before.end() ? ObjectVoxel{} : it->second[size_t(i)];
      EXPECT_EQ(now[size_t(i)].foreground, old.foreground);
      weight_up += now[size_t(i)].weight > old.weight;
      ++compared;
    }
  }
  EXPECT_GT(weight_up, 1000u) << "depth was integrated into the undetected chair";
  // The delta holds an entry for it too.
  bool has_a = false;
  for (const auto& e : up->delta.entries) has_a |= e.object_id == 1 && !e.created;
  EXPECT_TRUE(has_a);
}

// Clears the mask below the top third of its rows.
void keep_top_third(Detection& d) {
  int top = d.mask.height, bottom = 0;
  for (int y = 0; y < d.mask.height; ++y)
    for (int x = 0; x < d.mask.width; ++x)
      if (d.mask.at(x, y)) top = std::min(top, y), bottom = std::max(bottom, y);
  for (int y = top + (bottom - top) / 3; y < d.mask.height; ++y)
    for (int x = 0; x < d.mask.width; ++x) d.mask.at(x, y) = 0;
}

// A detection with a low IoU against object 1: matched to it by the rule beyond IoU when the
// rule is on, a second object when it is off.
void expect_fallback_match(const MatchDecision& m, const ObjectMaps& maps, bool rule_on) {
  EXPECT_LT(m.iou, 0.5f);
  if (rule_on) {
    EXPECT_EQ(m.outcome, MatchOutcome::kMatched);
    EXPECT_TRUE(m.by_containment);
    EXPECT_EQ(m.object_id, 1u);
    EXPECT_EQ(maps.objects().size(), 1u);
  } else {
    EXPECT_EQ(m.outcome, MatchOutcome::kCreated);
    EXPECT_EQ(maps.objects().size(), 2u);
  }
}

TEST(Matching, PartlyKnownObjectSeenWholeIsMatchedByContainment) {
  TwoChairs scene;
  for (const bool containment : {true, false}) {
    MatchingConfig mc;
    if (!containment) mc.min_containment = 0.0f;
    ObjectMaps maps(ObjectMapConfig{}, mc);
    auto r = render(scene.shapes, scene.pose(0));
    // First only the top third of chair A is detected (and so mapped).
    Detection part = detection_of(r, 1, "chair");
    keep_top_third(part);
    ASSERT_TRUE(maps.integrate(r.frame, {part}, r.frame.depth).is_ok());
    ASSERT_EQ(maps.objects().size(), 1u);
    r = render(scene.shapes, scene.pose(1));
    auto up = maps.integrate(r.frame, {detection_of(r, 1, "chair")}, r.frame.depth);
    ASSERT_TRUE(up.is_ok());
    expect_fallback_match(up->decisions[0], maps, containment);
  }
}

TEST(Matching, PartOfAKnownObjectIsMatchedByCoverage) {
  TwoChairs scene;
  for (const bool coverage : {true, false}) {
    MatchingConfig mc;
    if (!coverage) mc.min_coverage = mc.min_inside_extent = 0.0f;  // the 3D rule would match it
    ObjectMaps maps(ObjectMapConfig{}, mc);
    auto r = render(scene.shapes, scene.pose(0));
    ASSERT_TRUE(maps.integrate(r.frame, {detection_of(r, 1, "chair")}, r.frame.depth).is_ok());
    ASSERT_EQ(maps.objects().size(), 1u);
    // Then only the top third of chair A is detected: it lies on the object's render, whose
    // IoU with it is about a third and which is not mostly inside it.
    r = render(scene.shapes, scene.pose(1));
    Detection part = detection_of(r, 1, "chair");
    keep_top_third(part);
    auto up = maps.integrate(r.frame, {part}, r.frame.depth);
    ASSERT_TRUE(up.is_ok());
    expect_fallback_match(up->decisions[0], maps, coverage);
  }
}

// A flat view for associate() on its own: depth 2 m everywhere (identity pose), and a render
// whose pixel (x, y) shows object id_at(x, y) (0: none) on rows [60, 200), columns [40, 280).
struct FlatView {
  static constexpr int W = 320, H = 240;
  DepthFrame frame;
  ObjectMaskImage rendered;
  template <typename F>
  explicit FlatView(F&& id_at) {
    frame.camera.width = W;
    frame.camera.height = H;
    frame.T_WC = Eigen::Isometry3f::Identity();
    frame.depth = Image<float>(W, H, 2.0f);
    rendered.id = Image<uint32_t>(W, H, 0);
    rendered.depth = Image<float>(W, H, 0.0f);
    for (int y = 60; y < 200; ++y)
      for (int x = 40; x < 280; ++x) {
        const uint32_t id = id_at(x, y);
        if (!id) continue;
        rendered.id.at(x, y) = id;
        rendered.depth.at(x, y) = 2.0f;
        ++rendered.visible[id].pixels;
      }
  }
};
// A chair detection covering pixels [x0, x1) x [y0, y1).
Detection box_detection(int x0, int x1, int y0, int y1) {
  Detection d{"chair", 0.9f, Image<uint8_t>(FlatView::W, FlatView::H, 0)};
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) d.mask.at(x, y) = 1;
  return d;
}

// Two overlapping copies of one chair (a duplicate made earlier) split its render between
// them: a detection with 35 % of its pixels on each, whose renders both reach far outside it,
// passes neither IoU, containment nor coverage by one object. Coverage counts both: it matches
// the one it overlaps most instead of starting a third copy.
TEST(Matching, DetectionSpanningSplitCopiesIsMatchedByCoverage) {
  // Detection: x in [100, 200), y in [80, 180). Object 1 owns x in [40, 135), object 2 x in
  // [135, 170) and [200, 280) on rows [60, 200): 35 % of the detection each, 30 % on neither.
  const FlatView view([](int x, int) -> uint32_t {
    return x < 135 ? 1 : (x < 170 || x >= 200) ? 2 : 0;
  });
  const DepthFrame& frame = view.frame;
  const ObjectMaskImage& rendered = view.rendered;
  const Detection det = box_detection(100, 200, 80, 180);
  const std::map<uint32_t, std::string> classes = {{1, "chair"}, {2, "chair"}};
  for (const bool coverage : {true, false}) {
    MatchingConfig mc;
    if (!coverage) mc.min_coverage = 0.0f;
    const auto d = associate({det}, frame, rendered, classes, mc);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_LT(d[0].iou, mc.iou_threshold);
    if (coverage) {
      EXPECT_EQ(d[0].outcome, MatchOutcome::kMatched);
      EXPECT_EQ(d[0].object_id, 1u);  // 3500 pixels on object 1, 3500 on 2: ties go to the first
      EXPECT_TRUE(d[0].by_containment);
    } else {
      EXPECT_EQ(d[0].outcome, MatchOutcome::kCreated);
    }
  }
  // A detection mostly on a chair of another class's render is still new.
  const std::map<uint32_t, std::string> other = {{1, "chair"}, {2, "table"}};
  EXPECT_EQ(associate({det}, frame, rendered, other, MatchingConfig{})[0].outcome,
            MatchOutcome::kCreated);
}

// A detection lying mostly on an object that another detection takes (by IoU) goes to the
// next object it lies on; with none, it is discarded, not made a new object: the copy would
// lie behind the object at equal depth, never show in the render, and be made again every frame.
TEST(Matching, DetectionOnATakenObjectGoesToTheNextOrIsDiscarded) {
  const FlatView view([](int x, int) -> uint32_t { return x < 200 ? 1 : 2; });
  const DepthFrame& frame = view.frame;
  const ObjectMaskImage& rendered = view.rendered;
  auto box = box_detection;
  // A: IoU 0.64 with object 1. B: 62.5 % on object 1, 37.5 % on object 2, IoU under 0.2 with
  // either, neither render mostly inside it.
  const std::vector<Detection> dets = {box(60, 180, 70, 190), box(150, 230, 80, 180)};
  auto d = associate(dets, frame, rendered, {{1, "chair"}, {2, "chair"}}, MatchingConfig{});
  EXPECT_EQ(d[0].outcome, MatchOutcome::kMatched);
  EXPECT_EQ(d[0].object_id, 1u);
  EXPECT_FALSE(d[0].by_containment);
  EXPECT_EQ(d[1].outcome, MatchOutcome::kMatched);
  EXPECT_EQ(d[1].object_id, 2u);
  d = associate(dets, frame, rendered, {{1, "chair"}, {2, "table"}}, MatchingConfig{});
  EXPECT_EQ(d[0].object_id, 1u);
  EXPECT_EQ(d[1].outcome, MatchOutcome::kDiscardedCovered);
  EXPECT_STREQ(to_string(d[1].outcome), "discarded_covered");
}

// An object whose render shows nothing of it from here (its known side hidden behind the side
// now measured) is matched by its extent: most of the detection's points lie inside it.
TEST(Matching, DetectionInsideAKnownExtentIsMatchedIn3D) {
  const FlatView view([](int, int) -> uint32_t { return 0; });  // nothing visible
  const DepthFrame& frame = view.frame;
  const ObjectMaskImage& rendered = view.rendered;
  const Detection det = box_detection(100, 200, 80, 180);
  // The detection's points: camera z = 2, x and y within +-0.5 m.
  const Eigen::AlignedBox3f around(Eigen::Vector3f(-0.6f, -0.6f, 2.05f),
                                   Eigen::Vector3f(0.6f, 0.6f, 2.4f));  // 5 cm behind: grown
  const Eigen::AlignedBox3f elsewhere(Eigen::Vector3f(3.0f, 0.0f, 0.0f),
                                      Eigen::Vector3f(3.5f, 0.5f, 0.5f));
  const std::map<uint32_t, std::string> classes = {{1, "chair"}, {2, "table"}, {3, "chair"}};
  const std::map<uint32_t, Eigen::AlignedBox3f> extents = {
      {1, elsewhere}, {2, around}, {3, around}};
  MatchingConfig mc;
  auto d = associate({det}, frame, rendered, classes, mc, extents);
  EXPECT_EQ(d[0].outcome, MatchOutcome::kMatched);
  EXPECT_EQ(d[0].object_id, 3u);  // not the table, not the chair elsewhere
  EXPECT_TRUE(d[0].by_containment);
  EXPECT_EQ(d[0].iou, 0.0f);
  mc.min_inside_extent = 0.0f;
  EXPECT_EQ(associate({det}, frame, rendered, classes, mc, extents)[0].outcome,
            MatchOutcome::kCreated);
  mc = MatchingConfig{};
  mc.occlusion_tolerance = 0.01f;  // the box no longer reaches the points
  EXPECT_EQ(associate({det}, frame, rendered, classes, mc, extents)[0].outcome,
            MatchOutcome::kCreated);
}

TEST(Matching, ObjectSeenFromTheOtherSideIsNotDuplicated) {
  // One chair (a box) seen from the front and above, then from straight behind: its known
  // front face now lies 0.4 m behind the back face the camera measures. That back face is
  // inside the object's extent (the top face seen first spans it), so it does not hide the
  // object from its own detection.
  const std::vector<Shape> shapes = {
      Shape::box({2.0f, -0.2f, 0.0f}, {2.4f, 0.2f, 0.8f}, 1, {200, 30, 30})};
  const Eigen::Vector3f centre(2.2f, 0.0f, 0.4f);
  auto view = [&](float degrees) {
    const float a = degrees * float(M_PI) / 180.0f;
    const Eigen::Vector3f eye =
        centre + Eigen::Vector3f(1.6f * std::cos(a), 1.6f * std::sin(a), 0.8f);
    return render(shapes, look_at(eye, centre));
  };
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  const auto front = view(180.0f);
  ASSERT_TRUE(
      maps.integrate(front.frame, {detection_of(front, 1, "chair")}, front.frame.depth).is_ok());
  const auto back = view(0.0f);
  // Rendered from behind, the object shows its front face's pixels too.
  const ObjectMaskImage masks = maps.render(back.frame.camera, back.frame.T_WC, back.frame.depth);
  size_t on_chair = 0, chair = 0;
  for (size_t k = 0; k < masks.id.data.size(); ++k) {
    chair += back.instance.data[k] == 1;
    on_chair += back.instance.data[k] == 1 && masks.id.data[k] == 1;
  }
  EXPECT_GE(double(on_chair), 0.5 * double(chair));  // the front face, farther: smaller
  auto up = maps.integrate(back.frame, {detection_of(back, 1, "chair")}, back.frame.depth);
  ASSERT_TRUE(up.is_ok());
  EXPECT_EQ(up->decisions[0].outcome, MatchOutcome::kMatched);
  EXPECT_FALSE(up->decisions[0].by_containment);
  EXPECT_EQ(maps.objects().size(), 1u);
}

TEST(Matching, AnUndetectedObjectDoesNotSpreadOntoItsNeighbour) {
  // Chair A (detected once) with chair B pressed against its side, then 30 frames circling
  // both with no detection at all: A gets depth and colour, but its render must not creep onto
  // B. It did, when new voxels from undetected frames kept the unknown foreground prior (which
  // counts as foreground): the render took B's pixels, whose depth made more such voxels, and
  // a later detection of B lay on A's render; then the matching rules gave B to A, or B's
  // detection made a new object every frame.
  const std::vector<Shape> shapes = {
      Shape::box({-6.0f, -6.0f, -0.2f}, {6.0f, 6.0f, 0.0f}, 0, {90, 90, 90}),
      Shape::box({2.0f, -0.2f, 0.0f}, {2.4f, 0.2f, 0.8f}, 1, {200, 30, 30}),
      Shape::box({2.0f, 0.2f, 0.0f}, {2.4f, 0.6f, 0.8f}, 2, {30, 200, 30})};
  const Eigen::Vector3f centre(2.2f, 0.2f, 0.4f);
  auto view = [&](int i) {
    const float a = float(M_PI) * (0.7f + 0.6f * float(i) / 30.0f);
    return render(
        shapes,
        look_at(centre + Eigen::Vector3f(1.5f * std::cos(a), 1.5f * std::sin(a), 0.8f), centre));
  };
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  const auto first = view(0);
  ASSERT_TRUE(
      maps.integrate(first.frame, {detection_of(first, 1, "chair")}, first.frame.depth).is_ok());
  ASSERT_EQ(maps.objects().size(), 1u);
  const ObjectMap& a = *maps.objects()[0];
  auto on_b = [&] {
    // Foreground surface voxels of A more than two voxels inside B.
    size_t n = 0;
    for (const auto& bc : a.sorted_block_coords()) {
      const auto& vox = a.block(bc)->voxels;
      for (int i = 0; i < 512; ++i) {
        const Eigen::Vector3i v = bc * 8 + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
        if (a.is_surface(vox[size_t(i)]) && a.voxel_centre(v).y() > 0.2f + 2.0f * a.resolution())
          ++n;
      }
    }
    return n;
  };
  const size_t before = on_b();
  size_t weight_up = 0;
  for (int i = 1; i <= 30; ++i) {
    const auto r = view(i);
    auto up = maps.integrate(r.frame, {}, r.frame.depth);
    ASSERT_TRUE(up.is_ok());
    weight_up += up->changed_voxels;
  }
  EXPECT_GT(weight_up, 1000u) << "A was integrated while undetected";
  EXPECT_LE(on_b(), before) << "A's surface spread onto B";
  const auto last = view(30);
  auto up = maps.integrate(last.frame, {detection_of(last, 2, "chair")}, last.frame.depth);
  ASSERT_TRUE(up.is_ok());
  EXPECT_EQ(up->decisions[0].outcome, MatchOutcome::kCreated) << "B is a chair of its own";
}

TEST(Matching, TheExtentStaysOnTheDetectionsOverAFlight) {
  // A chair on a floor before a wall, seen over 60 frames from a camera circling it. The
  // object's rendered pixels outside each detection show the floor and the wall next to it;
  // they are integrated (free space, foreground 0) but must not grow the extent, or it would
  // creep over the floor by up to `margin` a frame. And the faces seen ever more obliquely
  // must stay in the render (their zero crossing, not only the one-voxel band): without that
  // the render shrank to a quarter of the detection by frame 7 and a second object was made.
  const std::vector<Shape> shapes = {
      Shape::box({-6.0f, -6.0f, -0.2f}, {6.0f, 6.0f, 0.0f}, 0, {90, 90, 90}),
      Shape::box({2.6f, -6.0f, 0.0f}, {2.8f, 6.0f, 3.0f}, 0, {120, 120, 120}),
      Shape::box({2.0f, -0.2f, 0.0f}, {2.4f, 0.2f, 0.8f}, 1, {200, 30, 30})};
  const Eigen::Vector3f centre(2.2f, 0.0f, 0.4f);
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  ObjectMaps replayed(ObjectMapConfig{}, MatchingConfig{});
  for (int i = 0; i < 60; ++i) {
    const float a = float(M_PI) * (0.6f + 0.8f * float(i % 20) / 20.0f);
    const float dist = 1.2f + 0.3f * float(i / 20);
    const Eigen::Vector3f eye =
        centre + Eigen::Vector3f(dist * std::cos(a), dist * std::sin(a), 0.7f);
    const auto r = render(shapes, look_at(eye, centre));
    auto up = maps.integrate(r.frame, {detection_of(r, 1, "chair")}, r.frame.depth);
    ASSERT_TRUE(up.is_ok()) << up.status().message();
    ASSERT_TRUE(replayed.apply_delta(up->delta).is_ok());
    ASSERT_EQ(maps.objects().size(), 1u)
        << "frame " << i << " iou " << up->decisions[0].iou << " px " << up->decisions[0].pixels
        << " extent " << maps.objects()[0]->extent().min().transpose() << " / "
        << maps.objects()[0]->extent().max().transpose();
  }
  const Eigen::AlignedBox3f e = maps.objects()[0]->extent();
  const Eigen::AlignedBox3f chair(Eigen::Vector3f(2.0f, -0.2f, 0.0f),
                                  Eigen::Vector3f(2.4f, 0.2f, 0.8f));
  EXPECT_LE((chair.min() - e.min()).maxCoeff(), 0.05f) << e.min().transpose();
  EXPECT_LE((e.max() - chair.max()).maxCoeff(), 0.05f) << e.max().transpose();

  // The crossing surface the render uses (word operations on per-block state bits, kept across
  // blocks) is, voxel for voxel, the one of the definition; and replaying the deltas into a
  // fresh map rebuilds the same.
  // The definition, voxel by voxel through voxel() lookups.
  auto crossing = [](const ObjectMap& obj, const Eigen::Vector3i& v) {
    const ObjectVoxel* x = obj.voxel(v);
    if (!x || !x->observed() || !obj.is_foreground(*x)) return false;
    if (obj.is_surface(*x)) return true;
    for (int n = 0; n < 6; ++n) {
      Eigen::Vector3i u = v;
      u[n / 2] += n % 2 ? 1 : -1;
      const ObjectVoxel* y = obj.voxel(u);
      if (y && y->observed() && (y->tsdf > 0) != (x->tsdf > 0)) return true;
    }
    return false;
  };
  auto check = [&](const ObjectMap& obj, const char* what) {
    size_t surface = 0, band = 0;
    obj.for_each_block([&](const ObjectMap::Block& b) {
      for (int i = 0; i < ObjectMap::kBlockVoxels; ++i) {
        const Eigen::Vector3i v = b.coord * 8 + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
        const bool bit = (b.surface[size_t(i) >> 6] >> (i & 63)) & 1;
        ASSERT_EQ(bit, crossing(obj, v)) << what << " voxel " << v.transpose();
        surface += bit;
        band += obj.is_surface(b.voxels[size_t(i)]);
      }
    });
    EXPECT_GT(surface, band) << what;
  };
  check(*maps.objects()[0], "integrated");
  ASSERT_EQ(replayed.objects().size(), 1u);
  check(*replayed.objects()[0], "replayed");
}

TEST(Matching, SmallAndDepthlessDetectionsAreDiscarded) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  const auto r = render(scene.shapes, scene.pose(0));
  Detection tiny{"chair", 0.8f, Image<uint8_t>(320, 240, 0)};
  for (int y = 100; y < 105; ++y)
    for (int x = 100; x < 105; ++x) tiny.mask.at(x, y) = 1;
  Detection sky{"chair", 0.8f, Image<uint8_t>(320, 240, 0)};
  DepthFrame frame = r.frame;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 100; ++x) {
      sky.mask.at(x, y) = 1;
      frame.depth.at(x, y) = 0.0f;  // no valid depth there
    }
  auto up = maps.integrate(frame, {tiny, sky, detection_of(r, 1, "chair")}, {});
  ASSERT_TRUE(up.is_ok()) << up.status().message();
  EXPECT_EQ(up->decisions[0].outcome, MatchOutcome::kDiscardedSmall);
  EXPECT_EQ(up->decisions[1].outcome, MatchOutcome::kDiscardedDepth);
  EXPECT_EQ(up->decisions[2].outcome, MatchOutcome::kCreated);
  EXPECT_EQ(up->discarded_small, 1u);
  EXPECT_EQ(up->discarded_depth, 1u);
  EXPECT_EQ(up->created, 1u);
  EXPECT_EQ(maps.objects().size(), 1u);
}

TEST(Matching, BadInputsGiveClearErrors) {
  TwoChairs scene;
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  const auto r = render(scene.shapes, scene.pose(0));
  const Detection good = detection_of(r, 1, "chair");
  {
    Detection d = good;
    d.mask = Image<uint8_t>(160, 120, 1);
    auto up = maps.integrate(r.frame, {good, d}, {});
    ASSERT_FALSE(up.is_ok());
    EXPECT_NE(up.status().message().find("detection 1"), std::string::npos);
    EXPECT_NE(up.status().message().find("160x120"), std::string::npos);
  }
  {
    Detection d = good;
    d.class_name.clear();
    auto up = maps.integrate(r.frame, {d}, {});
    ASSERT_FALSE(up.is_ok());
    EXPECT_NE(up.status().message().find("empty class"), std::string::npos);
  }
  {
    DepthFrame f = r.frame;
    f.depth.at(17, 23) = std::numeric_limits<float>::quiet_NaN();
    auto up = maps.integrate(f, {good}, {});
    ASSERT_FALSE(up.is_ok());
    EXPECT_EQ(up.status().code(), ErrorCode::kBadInput);
    EXPECT_NE(up.status().message().find("(17, 23)"), std::string::npos) << up.status().message();
  }
  {
    DepthFrame f = r.frame;
    f.depth.at(3, 4) = -1.0f;
    EXPECT_FALSE(maps.integrate(f, {good}, {}).is_ok());
    f = r.frame;
    f.depth.at(3, 4) = std::numeric_limits<float>::infinity();
    EXPECT_FALSE(maps.integrate(f, {good}, {}).is_ok());
  }
  {
    DepthFrame f = r.frame;
    f.T_WC.linear() *= 1.1f;
    auto up = maps.integrate(f, {good}, {});
    ASSERT_FALSE(up.is_ok());
    EXPECT_NE(up.status().message().find("orthonormal"), std::string::npos);
  }
  {
    DepthFrame f = r.frame;
    f.rgb = Image<Rgb8>(10, 10);
    EXPECT_NE(maps.integrate(f, {good}, {}).status().message().find("colour"), std::string::npos);
    EXPECT_NE(maps.integrate(r.frame, {good}, Image<float>(10, 10, 1.0f))
                  .status()
                  .message()
                  .find("background"),
              std::string::npos);
  }
  {
    Detection d = good;
    d.confidence = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(maps.integrate(r.frame, {d}, {}).is_ok());
  }
  // Nothing was changed by the bad calls.
  EXPECT_TRUE(maps.objects().empty());
  EXPECT_EQ(maps.version(), 0u);
}

// The voxels of two object maps are the same, block for block.
void expect_same_voxels(const ObjectMap& a, const ObjectMap& b) {
  ASSERT_EQ(a.sorted_block_coords(), b.sorted_block_coords());
  for (const auto& c : a.sorted_block_coords())
    EXPECT_TRUE(a.block(c)->voxels == b.block(c)->voxels) << c.transpose();
}

TEST(Matching, ADuplicateIsFusedIntoTheOlderObject) {
  // A chair detected first in part (its left half), then whole from where no rule can match
  // the two (every fallback off, IoU threshold 1): a second object is created over the first.
  // At the next integration the first one, lying wholly inside the second's extent, is found
  // a duplicate and the two are fused into the older id; the delta (format 2, through its
  // byte form) replays the fusion exactly. Two separate chairs side by side stay two objects.
  const std::vector<Shape> shapes = {
      Shape::box({-6.0f, -6.0f, -0.2f}, {6.0f, 6.0f, 0.0f}, 0, {90, 90, 90}),
      Shape::box({2.0f, -0.2f, 0.0f}, {2.4f, 0.2f, 0.8f}, 1, {200, 30, 30}),
      Shape::box({2.0f, 0.5f, 0.0f}, {2.4f, 0.9f, 0.8f}, 2, {30, 200, 30})};
  MatchingConfig strict;
  strict.iou_threshold = 1.0f;
  strict.min_containment = strict.min_coverage = strict.min_inside_extent = 0.0f;
  ObjectMaps maps(ObjectMapConfig{}, strict), replayed(ObjectMapConfig{}, strict);
  auto step = [&](const test::Rendered& r, const std::vector<Detection>& dets) {
    auto up = maps.integrate(r.frame, dets, r.frame.depth);
    EXPECT_TRUE(up.is_ok()) << up.status().message();
    auto parsed = parse_objects_delta(serialize_objects_delta(up->delta));
    EXPECT_TRUE(parsed.is_ok()) << parsed.status().message();
    EXPECT_TRUE(replayed.apply_delta(*parsed).is_ok());
    return *up;
  };
  const auto r0 = render(shapes, look_at({0.4f, 0.0f, 1.2f}, {2.2f, 0.0f, 0.4f}));
  Detection half = detection_of(r0, 1, "chair");
  int x_min = half.mask.width, x_max = -1;
  for (int y = 0; y < half.mask.height; ++y)
    for (int x = 0; x < half.mask.width; ++x)
      if (half.mask.at(x, y)) x_min = std::min(x_min, x), x_max = std::max(x_max, x);
  ASSERT_LT(x_min, x_max);
  for (int y = 0; y < half.mask.height; ++y)
    for (int x = (x_min + x_max) / 2; x < half.mask.width; ++x) half.mask.at(x, y) = 0;
  EXPECT_EQ(step(r0, {half}).decisions[0].outcome, MatchOutcome::kCreated);
  const auto r1 = render(shapes, look_at({0.5f, 0.1f, 1.2f}, {2.2f, 0.0f, 0.4f}));
  EXPECT_EQ(step(r1, {detection_of(r1, 1, "chair")}).decisions[0].outcome, MatchOutcome::kCreated);
  ASSERT_EQ(maps.objects().size(), 2u);
  const Eigen::AlignedBox3f whole = maps.objects()[1]->extent();

  const ObjectsUpdate fused = step(r1, {});
  ASSERT_EQ(fused.delta.merged.size(), 1u);
  EXPECT_EQ(fused.delta.merged[0], std::make_pair(uint32_t(2), uint32_t(1)));
  ASSERT_EQ(maps.objects().size(), 1u);
  EXPECT_EQ(maps.objects()[0]->id(), 1u);
  EXPECT_TRUE(maps.objects()[0]->extent().contains(whole));
  ASSERT_EQ(replayed.objects().size(), 1u);
  expect_same_voxels(*maps.objects()[0], *replayed.objects()[0]);
  // Nothing more to fuse; a later detection of the chair is not a third object (2 is gone).
  const auto r2 = render(shapes, look_at({0.5f, -0.1f, 1.2f}, {2.2f, 0.0f, 0.4f}));
  EXPECT_TRUE(step(r2, {}).delta.merged.empty());

  // Two chairs 0.3 m apart, each detected: never fused.
  ObjectMaps two(ObjectMapConfig{}, MatchingConfig{});
  for (int i = 0; i < 8; ++i) {
    const auto r =
        render(shapes, look_at({0.4f, 0.35f + 0.1f * float(i - 4), 1.2f}, {2.2f, 0.35f, 0.4f}));
    auto up = two.integrate(r.frame, {detection_of(r, 1, "chair"), detection_of(r, 2, "chair")},
                            r.frame.depth);
    ASSERT_TRUE(up.is_ok());
    EXPECT_TRUE(up->delta.merged.empty()) << "frame " << i;
  }
  EXPECT_EQ(two.objects().size(), 2u);
}

}  // namespace
}  // namespace semexp::pipeline
