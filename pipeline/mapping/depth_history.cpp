#include "pipeline/mapping/depth_history.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/varint.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/object_delta.hpp"

namespace semexp::pipeline {

Status DepthHistoryConfig::validate() const {
  auto bad = [](const std::string& m) {
    return error(ErrorCode::kInvalidArgument, "DepthHistoryConfig: " + m);
  };
  if (!std::isfinite(cell_size) || cell_size < 0.01f || cell_size > 1000.0f)
    return bad("cell_size must be in [0.01, 1000] m");
  if (width < 1 || width > 1024) return bad("width must be in [1, 1024]");
  if (height < 1 || height > 1024) return bad("height must be in [1, 1024]");
  if (!std::isfinite(vertical_fov) || vertical_fov <= 0.0f ||
      vertical_fov > float(std::numbers::pi))
    return bad("vertical_fov must be in (0, pi] rad");
  if (!std::isfinite(min_invalid_fraction) || min_invalid_fraction <= 0.0f ||
      min_invalid_fraction > 1.0f)
    return bad("min_invalid_fraction must be in (0, 1]");
  if (pixel_stride < 1 || pixel_stride > 64) return bad("pixel_stride must be in [1, 64]");
  return Status::ok();
}

namespace {
bool get_varint(const std::vector<uint8_t>& b, size_t* pos, uint64_t* out) {
  uint64_t v = 0;
  for (int shift = 0; shift < 64 && *pos < b.size(); shift += 7) {
    const uint8_t x = b[(*pos)++];
    v |= uint64_t(x & 0x7F) << shift;
    if (!(x & 0x80)) {
      *out = v;
      return true;
    }
  }
  return false;
}
}  // namespace

// Format: varint cell count; per cell: zigzag varint x, y, z, varint pixel count, pixel
// indices as varint gaps from the previous (first from 0).
std::vector<uint8_t> DepthHistoryDelta::encode() const {
  std::vector<uint8_t> o;
  put_varint(o, cells.size());
  for (const Cell& c : cells) {
    for (int a = 0; a < 3; ++a) put_varint(o, zigzag(c.cell[a]));
    put_varint(o, c.pixels.size());
    uint32_t prev = 0;
    for (uint32_t p : c.pixels) {
      put_varint(o, p - prev);
      prev = p;
    }
  }
  return o;
}

Result<DepthHistoryDelta> DepthHistoryDelta::decode(const std::vector<uint8_t>& bytes) {
  DepthHistoryDelta d;
  size_t pos = 0;
  uint64_t n = 0;
  auto bad = [](const std::string& m) {
    return error(ErrorCode::kCorrupt, "depth history delta: " + m);
  };
  if (!get_varint(bytes, &pos, &n) || n > bytes.size()) return bad("bad cell count");
  for (uint64_t i = 0; i < n; ++i) {
    Cell c;
    for (int a = 0; a < 3; ++a) {
      uint64_t v;
      if (!get_varint(bytes, &pos, &v)) return bad("cell " + std::to_string(i) + " truncated");
      const int64_t s = unzigzag(v);
      if (s < INT32_MIN || s > INT32_MAX) return bad("cell " + std::to_string(i) + " out of range");
      c.cell[a] = int(s);
    }
    uint64_t k;
    if (!get_varint(bytes, &pos, &k) || k > bytes.size())
      return bad("cell " + std::to_string(i) + " bad pixel count");
    uint64_t prev = 0;
    for (uint64_t j = 0; j < k; ++j) {
      uint64_t gap;
      if (!get_varint(bytes, &pos, &gap)) return bad("cell " + std::to_string(i) + " truncated");
      prev += gap;
      if (prev > UINT32_MAX || (j > 0 && gap == 0))
        return bad("cell " + std::to_string(i) + " pixel indices not ascending");
      c.pixels.push_back(uint32_t(prev));
    }
    d.cells.push_back(std::move(c));
  }
  if (pos != bytes.size()) return bad("trailing bytes");
  d.digest = fnv1a64(bytes.data(), bytes.size());
  return d;
}

DepthHistory::DepthHistory(const DepthHistoryConfig& config)
    : config_(config), config_status_(config.validate()) {}

Eigen::Vector3i DepthHistory::cell_of(const Eigen::Vector3f& p_W) const {
  return (p_W / config_.cell_size).array().floor().cast<int>();
}

const Image<uint8_t>* DepthHistory::image_at(const Eigen::Vector3f& p_W) const {
  const Eigen::Vector3i c = cell_of(p_W);
  auto it = cells_.find({c.x(), c.y(), c.z()});
  return it == cells_.end() ? nullptr : &it->second;
}

float DepthHistory::invalid_share(const Eigen::Vector3f& p_W) const {
  const Image<uint8_t>* img = image_at(p_W);
  if (!img || img->data.empty()) return 0.0f;
  size_t zeros = 0;
  for (uint8_t v : img->data) zeros += v == 0;
  return float(zeros) / float(img->data.size());
}

namespace {

// atan2 in plain single-precision arithmetic (no libm call, the same on every machine): the
// arctangent of min / max in [0, 1] by the odd polynomial of Abramowitz and Stegun 4.4.49
// (error 2e-8 rad in exact arithmetic, about 1e-7 in single precision), then the octant. The
// bins it feeds are 0.086 rad (rows) and 0.17 rad (columns) wide by default. Branch-free (the
// octant by selects), so that a loop over many directions vectorises; 0 at the origin.
inline float atan2_poly(float y, float x) {
  const float pi = std::numbers::pi_v<float>;
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  const float z = lo / hi, z2 = z * z;
  float a = -0.0040540580f;
  a = a * z2 + 0.0218612288f;
  a = a * z2 - 0.0559098861f;
  a = a * z2 + 0.0964200441f;
  a = a * z2 - 0.1390853351f;
  a = a * z2 + 0.1994653599f;
  a = a * z2 - 0.3332985605f;
  a = a * z2 + 0.9999993329f;
  a *= z;
  a = ay > ax ? 0.5f * pi - a : a;
  a = x < 0.0f ? pi - a : a;
  a = y < 0.0f ? -a : a;
  return hi == 0.0f ? 0.0f : a;
}

// Yaw and pitch of the directions (x[i], y[i], z[i]), i < n.
void yaw_pitch(const float* __restrict x, const float* __restrict y, const float* __restrict z,
               size_t n, float* __restrict yaw, float* __restrict pitch) {
  for (size_t i = 0; i < n; ++i) {
    yaw[i] = atan2_poly(y[i], x[i]);
    pitch[i] = atan2_poly(z[i], std::sqrt(x[i] * x[i] + y[i] * y[i]));
  }
}

}  // namespace

std::optional<std::pair<int, int>> DepthHistory::pixel_of(const Eigen::Vector3f& d) const {
  if (!d.allFinite() || d.isZero(0.0f)) return std::nullopt;
  float yaw, pitch;
  yaw_pitch(&d.x(), &d.y(), &d.z(), 1, &yaw, &pitch);
  int32_t k;
  pixels_of_angles(&yaw, &pitch, 1, &k);
  if (k < 0) return std::nullopt;
  return std::make_pair(int(k % config_.width), int(k / config_.width));
}

void DepthHistory::pixels_of_angles(const float* __restrict yaw, const float* __restrict pitch,
                                    size_t n, int32_t* __restrict k) const {
  const float pi = std::numbers::pi_v<float>;
  const float half = 0.5f * config_.vertical_fov;
  const int w = config_.width, h = config_.height;
  for (size_t i = 0; i < n; ++i) {
    const bool inside = pitch[i] >= -half && pitch[i] <= half;
    // Both quotients are >= 0 (yaw is in [-pi, pi], the pitch inside the field), so truncation
    // is the floor.
    int col = int((yaw[i] + pi) / (2 * pi) * float(w));
    // yaw = pi wraps to column 0 (yaw is in [-pi, pi], so one step is enough).
    col = col >= w ? col - w : col;
    int row = int((half - pitch[i]) / config_.vertical_fov * float(h));
    row = row > h - 1 ? h - 1 : row;
    k[i] = inside ? row * w + col : -1;
  }
}

Eigen::Vector3f DepthHistory::direction_of(int col, int row) const {
  const float pi = std::numbers::pi_v<float>;
  const float yaw = -pi + (float(col) + 0.5f) * 2 * pi / float(config_.width);
  const float pitch = 0.5f * config_.vertical_fov -
                      (float(row) + 0.5f) * config_.vertical_fov / float(config_.height);
  return {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)};
}

Result<DepthHistoryDelta> DepthHistory::integrate(const DepthFrame& frame) {
  if (!config_status_) return config_status_;
  const PinholeCamera& cam = frame.camera;
  if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0))
    return error(ErrorCode::kBadInput, "depth history: bad camera intrinsics");
  if (!frame.depth.same_size(cam.width, cam.height) ||
      frame.depth.data.size() != size_t(cam.width) * size_t(cam.height))
    return error(ErrorCode::kBadInput,
                 "depth history: depth image is " + std::to_string(frame.depth.width) + "x" +
                     std::to_string(frame.depth.height) + ", the camera " +
                     std::to_string(cam.width) + "x" + std::to_string(cam.height));
  const Eigen::Matrix3f R = frame.T_WC.linear();
  if (!frame.T_WC.matrix().allFinite() ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3f::Identity(), 1e-3f))
    return error(ErrorCode::kBadInput, "depth history: pose is not finite and orthonormal");
  const int n = config_.width * config_.height;
  std::vector<uint32_t> total(size_t(n), 0), invalid(size_t(n), 0);
  const int stride = config_.pixel_stride;
  if (const size_t i = first_bad_depth(frame.depth.data.data(), frame.depth.data.size());
      i < frame.depth.data.size())
    return error(ErrorCode::kBadInput,
                 "depth history: depth at pixel (" + std::to_string(i % size_t(cam.width)) + ", " +
                     std::to_string(i / size_t(cam.width)) + ") is not finite and >= 0");
  // Whether a looked-at pixel is invalid: without one, no direction gets marked and the pixels'
  // directions need not be computed.
  bool any_invalid = false;
  for (int y = 0; y < cam.height && !any_invalid; y += stride)
    for (int x = 0; x < cam.width; x += stride)
      any_invalid =
          any_invalid || frame.depth.data[size_t(y) * size_t(cam.width) + size_t(x)] == 0.0f;
  std::vector<float> ray_x;  // ray_C's x per looked-at column
  for (int x = 0; x < cam.width; x += stride) ray_x.push_back((float(x) - cam.cx) / cam.fx);
  // A row of looked-at pixels at a time: directions, then their angles in one loop.
  const size_t cols = ray_x.size();
  std::vector<float> dirs(3 * cols), angles(2 * cols);
  float *dx = dirs.data(), *dy = dx + cols, *dz = dy + cols;
  float *yaw = angles.data(), *pitch = yaw + cols;
  std::vector<int32_t> bins(cols);  // history pixel index of each, or -1
  for (int y = 0; any_invalid && y < cam.height; y += stride) {
    const float ray_y = (float(y) - cam.cy) / cam.fy;
    for (size_t i = 0; i < cols; ++i) {
      const Eigen::Vector3f d = R * Eigen::Vector3f(ray_x[i], ray_y, 1.0f);
      dx[i] = d.x();
      dy[i] = d.y();
      dz[i] = d.z();
    }
    yaw_pitch(dx, dy, dz, cols, yaw, pitch);
    pixels_of_angles(yaw, pitch, cols, bins.data());
    for (size_t i = 0; i < cols; ++i) {
      if (bins[i] < 0) continue;
      const int x = int(i) * stride;
      const float d = frame.depth.data[size_t(y) * size_t(cam.width) + size_t(x)];
      ++total[size_t(bins[i])];
      if (d == 0.0f) ++invalid[size_t(bins[i])];
    }
  }
  DepthHistoryDelta delta;
  DepthHistoryDelta::Cell cell;
  cell.cell = cell_of(frame.T_WC.translation());
  const Key key{cell.cell.x(), cell.cell.y(), cell.cell.z()};
  auto it = cells_.find(key);
  for (int k = 0; k < n; ++k) {
    if (invalid[size_t(k)] == 0 ||
        float(invalid[size_t(k)]) < config_.min_invalid_fraction * float(total[size_t(k)]))
      continue;
    if (it != cells_.end() && it->second.data[size_t(k)] == 0) continue;
    cell.pixels.push_back(uint32_t(k));
  }
  if (!cell.pixels.empty()) delta.cells.push_back(std::move(cell));
  const std::vector<uint8_t> bytes = delta.encode();
  delta.digest = fnv1a64(bytes.data(), bytes.size());
  if (Status s = apply_delta(delta); !s) return s;
  return delta;
}

Status DepthHistory::apply_delta(const DepthHistoryDelta& delta) {
  if (!config_status_) return config_status_;
  const uint32_t n = uint32_t(config_.width * config_.height);
  for (const auto& c : delta.cells) {
    for (uint32_t p : c.pixels) {
      if (p >= n)
        return error(ErrorCode::kCorrupt, "depth history delta: pixel " + std::to_string(p) +
                                              " outside the " + std::to_string(config_.width) +
                                              "x" + std::to_string(config_.height) + " image");
    }
  }
  for (const auto& c : delta.cells) {
    auto [it, fresh] = cells_.try_emplace({c.cell.x(), c.cell.y(), c.cell.z()});
    if (fresh) it->second = Image<uint8_t>(config_.width, config_.height, 1);
    for (uint32_t p : c.pixels) it->second.data[p] = 0;
  }
  return Status::ok();
}

uint64_t DepthHistory::digest() const {
  uint64_t h = kFnv1a64Offset;
  for (const auto& [k, img] : cells_) {
    const int32_t xyz[3] = {std::get<0>(k), std::get<1>(k), std::get<2>(k)};
    h = fnv1a64(reinterpret_cast<const uint8_t*>(xyz), sizeof xyz, h);
    h = fnv1a64(img.data.data(), img.data.size(), h);
  }
  return h;
}

}  // namespace semexp::pipeline
