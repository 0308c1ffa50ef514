#include "pipeline/planning/gain.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace semexp::pipeline {

float distance_gain(float d_node, float d_exp, float d_desired, float d_max) {
  const float node = std::isnan(d_node) ? d_max : std::min(d_node, d_max);
  if (node <= d_desired || node <= d_exp) return 0.0f;
  return std::clamp((node - std::max(d_exp, d_desired)) / d_max, 0.0f, 1.0f);
}

float invalid_share(const Image<uint8_t>* history) {
  if (history == nullptr || history->data.empty()) return 0.0f;
  size_t invalid = 0;
  for (uint8_t v : history->data) invalid += (v == 0);
  return float(invalid) / float(history->data.size());
}

Result<GainImages> compute_gain_images(const PlanningMap& map, const Eigen::Vector3f& p_W,
                                       const PlannerConfig& config) {
  const int w = config.gain_width, h = config.gain_height;
  const Image<uint8_t>* history = map.history_image(p_W);
  if (history != nullptr && !history->same_size(w, h)) {
    return error(ErrorCode::kBadInput,
                 "PlanningMap::history_image: " + std::to_string(history->width) + " x " +
                     std::to_string(history->height) + " image, the gain images are " +
                     std::to_string(w) + " x " + std::to_string(h));
  }
  const SphericalLayout layout{w, h, config.vertical_fov};
  // The directions depend only on the configuration; recomputing them per position costs
  // 360 sin/cos pairs, negligible against the raycasts.
  const std::vector<Eigen::Vector3f> dirs = layout.directions_W();
  const size_t n = dirs.size();

  GainImages g;
  g.entropy = Image<float>(w, h, 0.0f);
  g.background = Image<float>(w, h, 0.0f);
  g.object = Image<float>(w, h, 0.0f);
  g.combined = Image<float>(w, h, 0.0f);

  std::vector<BackgroundRay> bg(n);
  map.cast_background_batch(p_W, dirs, config.d_min, config.d_max, bg);
  g.rays_cast += uint32_t(n);
  const float r = map.resolution();
  const float entropy_norm = (config.d_max - config.d_min) / r;
  for (size_t i = 0; i < n; ++i) {
    g.entropy.data[i] = std::clamp(bg[i].entropy_sum / entropy_norm, 0.0f, 1.0f);
    if (bg[i].hit) {
      g.background.data[i] = distance_gain(bg[i].hit_min_observed_distance, bg[i].hit_distance,
                                           config.d_bg, config.d_max);
    }
  }
  if (config.alpha_obj > 0) {
    // Objects are occluded by the background: each object ray ends a small margin behind the
    // background hit, since the background map holds the objects' surfaces too.
    const float margin = float(config.object_occlusion_margin_voxels) * r;
    std::vector<float> limits(n);
    for (size_t i = 0; i < n; ++i)
      limits[i] = bg[i].hit ? std::min(config.d_max, bg[i].hit_distance + margin) : config.d_max;
    std::vector<ObjectRay> obj(n);
    map.cast_objects_batch(p_W, dirs, config.d_min, limits, obj);
    g.rays_cast += uint32_t(n);
    for (size_t i = 0; i < n; ++i) {
      if (obj[i].hit) {
        g.object.data[i] = distance_gain(obj[i].hit_min_observed_distance, obj[i].hit_distance,
                                         config.d_obj, config.d_max);
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const float mask = (history == nullptr || history->data[i] != 0) ? 1.0f : 0.0f;
    g.entropy.data[i] *= mask;
    g.background.data[i] *= mask;
    g.object.data[i] *= mask;
    g.combined.data[i] = config.alpha_ent * g.entropy.data[i] +
                         config.alpha_bg * g.background.data[i] +
                         config.alpha_obj * g.object.data[i];
  }
  return g;
}

float window_mean(const Image<float>& image, int first_column, int columns) {
  if (image.empty()) return 0.0f;
  double sum = 0.0;
  for (int k = 0; k < columns; ++k) {
    const int c = (first_column + k) % image.width;
    for (int r = 0; r < image.height; ++r) sum += image.at(c, r);
  }
  return float(sum / (double(columns) * double(image.height)));
}

YawChoice select_yaw(const Image<float>& combined, float horizontal_fov) {
  YawChoice best;
  if (combined.empty()) return best;
  const int w = combined.width;
  const float column_width = 2.0f * SphericalLayout::kPi / float(w);
  const int columns = std::clamp(int(std::lround(horizontal_fov / column_width)), 1, w);
  // Column sums, then a circular sliding window over them.
  std::vector<double> col(size_t(w), 0.0);
  for (int c = 0; c < w; ++c)
    for (int r = 0; r < combined.height; ++r) col[size_t(c)] += combined.at(c, r);
  double window = 0.0;
  for (int k = 0; k < columns; ++k) window += col[size_t(k % w)];
  double best_sum = window;
  int best_first = 0;
  for (int first = 1; first < w; ++first) {
    window += col[size_t((first + columns - 1) % w)] - col[size_t(first - 1)];
    if (window > best_sum + 1e-12) {
      best_sum = window;
      best_first = first;
    }
  }
  best.first_column = best_first;
  best.columns = columns;
  best.yaw = wrap_angle(-SphericalLayout::kPi +
                        (float(best_first) + 0.5f * float(columns)) * column_width);
  // Recompute the mean directly so it does not carry the running sum's rounding.
  best.gain = window_mean(combined, best_first, columns);
  return best;
}

float wrap_angle(float a) {
  constexpr double kTwoPi = 6.283185307179586;
  double x = std::fmod(double(a) + kTwoPi / 2, kTwoPi);
  if (x < 0) x += kTwoPi;
  float out = float(x - kTwoPi / 2);
  if (out >= SphericalLayout::kPi) out = -SphericalLayout::kPi;
  return out;
}

float travel_time(float path_length, float yaw_from, float yaw_to, const PlannerConfig& config) {
  const float fly = path_length / config.v_max;
  const float turn = std::abs(wrap_angle(yaw_to - yaw_from)) / config.omega_max;
  const float t = config.time_model == TravelTimeModel::kMax ? std::max(fly, turn) : fly + turn;
  return std::max(t, config.min_travel_time);
}

}  // namespace semexp::pipeline
