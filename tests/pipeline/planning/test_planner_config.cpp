#include "pipeline/planning/planner_config.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <limits>

namespace semexp::pipeline {
namespace {

TEST(PlannerConfig, DefaultsAreTableI) {
  const PlannerConfig c;
  EXPECT_TRUE(c.validate().is_ok()) << c.validate().message();
  EXPECT_EQ(c.num_candidates, 20);
  EXPECT_FLOAT_EQ(c.p_frontier, 0.5f);
  EXPECT_FLOAT_EQ(c.robot_radius, 0.125f);
  EXPECT_EQ(c.gain_width, 36);
  EXPECT_EQ(c.gain_height, 10);
  EXPECT_FLOAT_EQ(c.d_bg, 3.0f);
  EXPECT_FLOAT_EQ(c.d_obj, 1.0f);
  EXPECT_FLOAT_EQ(c.d_min, 0.1f);
  EXPECT_FLOAT_EQ(c.d_max, 10.0f);
  EXPECT_FLOAT_EQ(c.alpha_ent, 0.34f);
  EXPECT_FLOAT_EQ(c.alpha_bg, 0.33f);
  EXPECT_FLOAT_EQ(c.alpha_obj, 0.33f);
  EXPECT_FLOAT_EQ(c.v_max, 1.5f);
  EXPECT_FLOAT_EQ(c.omega_max, 0.75f);
  EXPECT_NEAR(c.horizontal_fov, 2.0 * std::atan(160.0 / 262.5), 1e-6);
}

TEST(PlannerConfig, ClassicPreset) {
  const PlannerConfig c = classic_planner_config();
  EXPECT_TRUE(c.validate().is_ok());
  EXPECT_EQ(c.alpha_ent, 1.0f);
  EXPECT_EQ(c.alpha_bg, 0.0f);
  EXPECT_EQ(c.alpha_obj, 0.0f);
  EXPECT_EQ(c.p_frontier, 1.0f);
}

struct BadCase {
  const char* field;  // must appear in the message
  std::function<void(PlannerConfig&)> edit;
};

TEST(PlannerConfig, RejectsBadValuesNamingTheField) {
  const BadCase cases[] = {
      {"alpha_ent + alpha_bg + alpha_obj", [](PlannerConfig& c) { c.alpha_ent = 0.5f; }},
      {"alpha_bg", [](PlannerConfig& c) { c.alpha_bg = -0.1f; }},
      {"alpha_obj", [](PlannerConfig& c) { c.alpha_obj = 1.5f; }},
      {"num_candidates", [](PlannerConfig& c) { c.num_candidates = 0; }},
      {"d_bg", [](PlannerConfig& c) { c.d_bg = -3.0f; }},
      {"d_obj", [](PlannerConfig& c) { c.d_obj = -1.0f; }},
      {"d_obj", [](PlannerConfig& c) { c.d_obj = 4.0f; }},
      {"d_min", [](PlannerConfig& c) { c.d_min = 20.0f; }},
      {"d_max", [](PlannerConfig& c) { c.d_max = std::numeric_limits<float>::quiet_NaN(); }},
      {"robot_radius", [](PlannerConfig& c) { c.robot_radius = 0.0f; }},
      {"p_frontier", [](PlannerConfig& c) { c.p_frontier = 1.1f; }},
      {"v_max", [](PlannerConfig& c) { c.v_max = -1.0f; }},
      {"omega_max", [](PlannerConfig& c) { c.omega_max = 0.0f; }},
      {"gain_width", [](PlannerConfig& c) { c.gain_width = 0; }},
      {"gain_height", [](PlannerConfig& c) { c.gain_height = -2; }},
      {"ompl_iterations", [](PlannerConfig& c) { c.ompl_iterations = 0; }},
      {"goal_bias", [](PlannerConfig& c) { c.goal_bias = 2.0f; }},
      {"history_max_invalid_share", [](PlannerConfig& c) { c.history_max_invalid_share = -1; }},
      {"max_run_time", [](PlannerConfig& c) { c.max_run_time = 0; }},
      {"stall_iterations", [](PlannerConfig& c) { c.stall_iterations = 0; }},
      {"progress_iterations", [](PlannerConfig& c) { c.progress_iterations = 0; }},
      {"min_progress_volume", [](PlannerConfig& c) { c.min_progress_volume = -1.0f; }},
      {"horizontal_fov", [](PlannerConfig& c) { c.horizontal_fov = 7.0f; }},
      {"max_goal_shift", [](PlannerConfig& c) { c.max_goal_shift = -1.0f; }},
  };
  for (const auto& bc : cases) {
    PlannerConfig c;
    bc.edit(c);
    const Status s = c.validate();
    EXPECT_FALSE(s.is_ok()) << bc.field;
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << bc.field;
    EXPECT_NE(s.message().find(std::string("PlannerConfig.") + bc.field), std::string::npos)
        << bc.field << ": " << s.message();
  }
}

TEST(PlannerConfig, WeightsSumWithinTolerance) {
  PlannerConfig c;
  c.alpha_ent = 0.5f;
  c.alpha_bg = 0.25f;
  c.alpha_obj = 0.25f;
  EXPECT_TRUE(c.validate().is_ok());
  c.alpha_obj = 0.2500031f;
  EXPECT_FALSE(c.validate().is_ok());
}

}  // namespace
}  // namespace semexp::pipeline
