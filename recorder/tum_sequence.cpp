#include "recorder/tum_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace semexp::recorder {

namespace fs = std::filesystem;

Status TumOptions::validate() const {
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale))
    return error(ErrorCode::kInvalidArgument, "depth_scale must be positive");
  if (!(max_rgb_offset_s >= 0.0)) return error(ErrorCode::kInvalidArgument, "max_rgb_offset_s < 0");
  if (!(max_pose_gap_s > 0.0)) return error(ErrorCode::kInvalidArgument, "max_pose_gap_s <= 0");
  return Status::ok();
}

namespace {

struct Line {
  int number;
  std::vector<std::string> fields;
};

Result<std::vector<Line>> read_table(const fs::path& path, size_t columns) {
  std::ifstream in(path);
  if (!in) return error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::vector<Line> lines;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    const auto first = text.find_first_not_of(" \t");
    if (first == std::string::npos || text[first] == '#') continue;
    std::istringstream fields(text);
    Line line{number, {}};
    for (std::string f; fields >> f;) line.fields.push_back(f);
    if (line.fields.size() != columns) {
      return error(ErrorCode::kBadInput, path.string() + ":" + std::to_string(number) +
                                             ": expected " + std::to_string(columns) +
                                             " columns, got " + std::to_string(line.fields.size()));
    }
    lines.push_back(std::move(line));
  }
  return lines;
}

Result<double> parse_number(const std::string& s, const fs::path& file, int line) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  return error(ErrorCode::kBadInput,
               file.string() + ":" + std::to_string(line) + ": '" + s + "' is not a finite number");
}

struct Stamped {
  double t;
  std::string file;
  std::string entry;  // "FILE:LINE" of the list entry
};

// `strict`: each timestamp later than the one before (depth frames: each is one pipeline call,
// and two calls at one log time could not be told apart in the log).
Result<std::vector<Stamped>> read_list(const fs::path& path, bool strict) {
  auto lines = read_table(path, 2);
  if (!lines) return lines.status();
  std::vector<Stamped> out;
  for (const auto& l : *lines) {
    auto t = parse_number(l.fields[0], path, l.number);
    if (!t) return t.status();
    if (!out.empty() && *t < out.back().t) {
      return error(ErrorCode::kBadInput,
                   path.string() + ":" + std::to_string(l.number) + ": timestamps go backwards");
    }
    if (strict && !out.empty() && *t == out.back().t) {
      return error(ErrorCode::kBadInput, path.string() + ":" + std::to_string(l.number) +
                                             ": the same timestamp as " + out.back().entry);
    }
    // Log times are nanoseconds since the first frame in 63 bits: about 292 years.
    if (!out.empty() && *t - out.front().t > 1e9) {
      return error(ErrorCode::kBadInput, path.string() + ":" + std::to_string(l.number) +
                                             ": more than 1e9 s after the first timestamp");
    }
    out.push_back({*t, l.fields[1], path.string() + ":" + std::to_string(l.number)});
  }
  return out;
}

}  // namespace

std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<StampedPose>& poses, double t,
                                                  double max_gap_s) {
  if (poses.empty() || t < poses.front().t || t > poses.back().t) return std::nullopt;
  auto hi = std::lower_bound(poses.begin(), poses.end(), t,
                             [](const StampedPose& p, double v) { return p.t < v; });
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (hi->t == t) {
    T.linear() = hi->q.toRotationMatrix();
    T.translation() = hi->p;
    return T;
  }
  const auto lo = hi - 1;
  const double gap = hi->t - lo->t;
  if (gap > max_gap_s) return std::nullopt;
  const double a = (t - lo->t) / gap;
  T.linear() = lo->q.slerp(a, hi->q).toRotationMatrix();
  T.translation() = (1.0 - a) * lo->p + a * hi->p;
  return T;
}

Result<TumSequence> read_tum_sequence(const std::string& dir, const TumOptions& options) {
  if (Status s = options.validate(); !s) return s;
  const fs::path root(dir);
  if (!fs::is_directory(root)) return error(ErrorCode::kNotFound, dir + ": not a folder");

  auto depth = read_list(root / "depth.txt", true);
  if (!depth) return depth.status();
  std::vector<Stamped> rgb;
  if (fs::exists(root / "rgb.txt")) {
    auto r = read_list(root / "rgb.txt", false);
    if (!r) return r.status();
    rgb = std::move(*r);
  }
  const fs::path gt_path = root / "groundtruth.txt";
  auto gt = read_table(gt_path, 8);
  if (!gt) return gt.status();
  std::vector<StampedPose> poses;
  for (const auto& l : *gt) {
    double v[8];
    for (int i = 0; i < 8; ++i) {
      auto x = parse_number(l.fields[size_t(i)], gt_path, l.number);
      if (!x) return x.status();
      v[i] = *x;
    }
    if (std::abs(v[1]) > 1e5 || std::abs(v[2]) > 1e5 || std::abs(v[3]) > 1e5) {
      return error(ErrorCode::kBadInput, gt_path.string() + ":" + std::to_string(l.number) +
                                             ": a position beyond 100 km");
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      return error(ErrorCode::kBadInput, gt_path.string() + ":" + std::to_string(l.number) +
                                             ": quaternion norm " + std::to_string(norm) +
                                             " is not 1");
    }
    q.normalize();
    if (!poses.empty() && v[0] <= poses.back().t) {
      return error(ErrorCode::kBadInput, gt_path.string() + ":" + std::to_string(l.number) +
                                             ": timestamps not increasing");
    }
    // Keep the hemisphere continuous so that slerp takes the short way.
    if (!poses.empty() && poses.back().q.dot(q) < 0.0) q.coeffs() *= -1.0;
    poses.push_back({v[0], {v[1], v[2], v[3]}, q});
  }
  if (poses.empty()) return error(ErrorCode::kBadInput, gt_path.string() + ": no poses");

  TumSequence seq;
  seq.dir = dir;
  for (const auto& d : *depth) {
    auto T = interpolate_pose(poses, d.t, options.max_pose_gap_s);
    if (!T) {
      ++seq.dropped_without_pose;
      continue;
    }
    TumFrame f;
    f.timestamp = d.t;
    f.depth_path = (root / d.file).string();
    f.depth_entry = d.entry;
    f.T_WC = *T;
    if (!rgb.empty()) {
      auto it = std::lower_bound(rgb.begin(), rgb.end(), d.t,
                                 [](const Stamped& s, double v) { return s.t < v; });
      const Stamped* best = nullptr;
      if (it != rgb.end()) best = &*it;
      if (it != rgb.begin() && (!best || d.t - (it - 1)->t < best->t - d.t)) best = &*(it - 1);
      if (best && std::abs(best->t - d.t) <= options.max_rgb_offset_s) {
        f.rgb_path = (root / best->file).string();
        f.rgb_entry = best->entry;
      }
    }
    if (!options.masks_dir.empty()) {
      const fs::path m = fs::path(options.masks_dir) / fs::path(d.file).filename();
      if (fs::exists(m)) f.mask_path = m.string();
    }
    seq.frames.push_back(std::move(f));
  }
  if (seq.frames.empty()) {
    return error(ErrorCode::kBadInput,
                 dir + ": no depth frame lies within the ground truth's span");
  }
  return seq;
}

}  // namespace semexp::recorder
