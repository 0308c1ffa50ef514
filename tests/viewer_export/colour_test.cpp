#include "viewer-export/colour.hpp"

#include <gtest/gtest.h>

#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

TEST(Colormap, EndsAndStops) {
  const auto& stops = distance_colormap_stops();
  EXPECT_EQ(colormap(0.0f), stops.front().colour);
  EXPECT_EQ(colormap(1.0f), stops.back().colour);
  EXPECT_EQ(colormap(-5.0f), stops.front().colour);
  EXPECT_EQ(colormap(7.0f), stops.back().colour);
  EXPECT_EQ(colormap(NAN), stops.front().colour);
  for (const ColormapStop& s : stops) EXPECT_EQ(colormap(s.t), s.colour) << s.t;
}

// Between two stops every channel moves monotonically from one to the other.
TEST(Colormap, InterpolatesMonotonicallyBetweenStops) {
  const auto& stops = distance_colormap_stops();
  for (size_t i = 0; i + 1 < stops.size(); ++i) {
    Rgb8 prev = stops[i].colour;
    for (int k = 1; k <= 50; ++k) {
      const float t = stops[i].t + (stops[i + 1].t - stops[i].t) * float(k) / 50.0f;
      const Rgb8 c = colormap(t);
      auto between = [](int prev_v, int v, int a, int b) {
        return a <= b ? (v >= prev_v && v <= b) : (v <= prev_v && v >= b);
      };
      EXPECT_TRUE(between(prev.r, c.r, stops[i].colour.r, stops[i + 1].colour.r)) << t;
      EXPECT_TRUE(between(prev.g, c.g, stops[i].colour.g, stops[i + 1].colour.g)) << t;
      EXPECT_TRUE(between(prev.b, c.b, stops[i].colour.b, stops[i + 1].colour.b)) << t;
      prev = c;
    }
  }
}

TEST(DistanceColour, RangeAndUnobserved) {
  DistanceLegend legend;
  legend.min_m = 1.0f;
  legend.max_m = 2.0f;
  EXPECT_EQ(distance_colour(0.5f, legend), colormap(0.0f));
  EXPECT_EQ(distance_colour(1.5f, legend), colormap(0.5f));
  EXPECT_EQ(distance_colour(9.0f, legend), colormap(1.0f));
  EXPECT_EQ(distance_colour(INFINITY, legend), legend.unobserved);
  EXPECT_EQ(distance_colour(NAN, legend), legend.unobserved);
}

TEST(DistanceLegend, Validate) {
  EXPECT_TRUE(DistanceLegend{}.validate());
  DistanceLegend bad;
  bad.max_m = 0.0f;
  EXPECT_FALSE(bad.validate());
  bad = {};
  bad.min_m = -1.0f;
  EXPECT_FALSE(bad.validate());
  bad = {};
  bad.max_m = INFINITY;
  Status s = bad.validate();
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("max_m"), std::string::npos);
}

TEST(VertexColours, Modes) {
  TriangleMesh box = test::make_box({0, 0, 0}, {1, 1, 1});
  DistanceLegend legend;
  EXPECT_EQ(vertex_colours(box, ColourMode::kRecorded, legend), box.colors);
  const std::vector<Rgb8> by_distance = vertex_colours(box, ColourMode::kObservedDistance, legend);
  ASSERT_EQ(by_distance.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(by_distance[i], distance_colour(box.min_distance[i], legend));
  }
  box.colors.clear();
  box.min_distance.clear();
  for (const Rgb8& c : vertex_colours(box, ColourMode::kRecorded, legend)) {
    EXPECT_EQ(c, kDefaultGrey);
  }
  for (const Rgb8& c : vertex_colours(box, ColourMode::kObservedDistance, legend)) {
    EXPECT_EQ(c, legend.unobserved);
  }
}

}  // namespace
}  // namespace semexp::viewer_export
