#include "recorder/tum_import.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "common/read_file.hpp"
#include "recorder/recorder.hpp"
#include "sim/mav.hpp"

namespace semexp::recorder {

namespace {

using pipeline::Image;

Result<cv::Mat> read_png(const std::string& path, int flags, const char* what) {
  // Read here, decoded from memory: a missing file is named as such, and OpenCV prints no
  // warning of its own.
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  if (bytes->empty())
    return error(ErrorCode::kBadInput, path + ": empty, not a " + what + " image");
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, int(bytes->size()), CV_8U, bytes->data()), flags);
  } catch (const cv::Exception& e) {
    return error(ErrorCode::kBadInput,
                 path + ": cannot decode the " + what + " image: " + e.what());
  }
  if (m.empty()) return error(ErrorCode::kBadInput, path + ": cannot read the " + what + " image");
  return m;
}

// An image's error, with the list entry that named the image.
Status listed_at(const Status& s, const std::string& entry) {
  return Status(s.code(), s.message() + " (listed at " + entry + ")");
}

}  // namespace

Result<TumImportResult> import_tum(const std::string& dir, const std::string& output,
                                   const TumImportOptions& options) {
  auto seq = read_tum_sequence(dir, options.sequence);
  if (!seq) return seq.status();
  if (Status s = options.pipeline.validate(); !s) return s;
  const auto& cam = options.pipeline.camera;

  RecorderOptions ro;
  ro.header.source = "tum:" + dir;
  ro.header.method = "import";
  ro.header.config_yaml = "source: tum\nsequence: \"" + dir +
                          "\"\ndepth_scale: " + std::to_string(options.sequence.depth_scale) + "\n";
  auto rec_or = Recorder::open(output, ro, options.pipeline, options.seed);
  if (!rec_or) return rec_or.status();
  Recorder& rec = **rec_or;

  TumImportResult result;
  result.dropped_without_pose = seq->dropped_without_pose;
  const double t0 = seq->frames.front().timestamp;
  const Eigen::Isometry3f T_CB = sim::default_T_BC().inverse();
  uint64_t prev_t_ns = 0;
  for (size_t k = 0; k < seq->frames.size(); ++k) {
    const TumFrame& tf = seq->frames[k];
    // Unchanged: IMREAD_ANYDEPTH would turn a 16-bit colour PNG into grey without a word.
    auto depth = read_png(tf.depth_path, cv::IMREAD_UNCHANGED, "depth");
    if (!depth) return listed_at(depth.status(), tf.depth_entry);
    if (depth->type() != CV_16UC1) {
      return listed_at(error(ErrorCode::kBadInput,
                             tf.depth_path + ": a depth image must be 16-bit single channel"),
                       tf.depth_entry);
    }
    if (depth->cols != cam.width || depth->rows != cam.height) {
      return listed_at(error(ErrorCode::kBadInput,
                             tf.depth_path + ": " + std::to_string(depth->cols) + " x " +
                                 std::to_string(depth->rows) + " differs from the camera's " +
                                 std::to_string(cam.width) + " x " + std::to_string(cam.height)),
                       tf.depth_entry);
    }
    pipeline::FrameInput in;
    in.frame_index = k;
    in.frame.camera = cam;
    in.frame.T_WC = tf.T_WC.cast<float>();
    in.frame.depth = Image<float>(cam.width, cam.height);
    for (int y = 0; y < cam.height; ++y) {
      const uint16_t* row = depth->ptr<uint16_t>(y);
      for (int x = 0; x < cam.width; ++x) {
        in.frame.depth.at(x, y) = float(double(row[x]) / options.sequence.depth_scale);
      }
    }
    if (!tf.rgb_path.empty()) {
      auto bgr = read_png(tf.rgb_path, cv::IMREAD_COLOR, "colour");
      if (!bgr) return listed_at(bgr.status(), tf.rgb_entry);
      if (bgr->cols != cam.width || bgr->rows != cam.height) {
        return listed_at(
            error(ErrorCode::kBadInput, tf.rgb_path + ": size differs from the depth image's"),
            tf.rgb_entry);
      }
      in.frame.rgb = Image<pipeline::Rgb8>(cam.width, cam.height);
      for (int y = 0; y < cam.height; ++y) {
        const cv::Vec3b* row = bgr->ptr<cv::Vec3b>(y);
        for (int x = 0; x < cam.width; ++x)
          in.frame.rgb.at(x, y) = {row[x][2], row[x][1], row[x][0]};
      }
    }
    std::vector<uint32_t> ids;
    if (!tf.mask_path.empty()) {
      auto mask = read_png(tf.mask_path, cv::IMREAD_UNCHANGED, "instance mask");
      if (!mask) return mask.status();
      if (mask->cols != cam.width || mask->rows != cam.height ||
          (mask->type() != CV_16UC1 && mask->type() != CV_8UC1)) {
        return listed_at(
            error(ErrorCode::kBadInput,
                  tf.mask_path + ": an instance mask must be 8- or 16-bit single channel of "
                                 "the depth image's size"),
            tf.depth_entry);
      }
      cv::Mat ids16;
      mask->convertTo(ids16, CV_16UC1);
      std::map<uint32_t, Image<uint8_t>> per_id;
      for (int y = 0; y < cam.height; ++y) {
        const uint16_t* row = ids16.ptr<uint16_t>(y);
        for (int x = 0; x < cam.width; ++x) {
          const uint32_t id = row[x];
          if (id == 0 || !options.mask_classes.count(id)) continue;
          auto [it, fresh] = per_id.try_emplace(id, cam.width, cam.height);
          it->second.at(x, y) = 1;
        }
      }
      for (auto& [id, m] : per_id) {
        in.detections.push_back({options.mask_classes.at(id), 1.0f, std::move(m)});
        ids.push_back(id);
      }
      result.detections += per_id.size();
    }
    const uint64_t t_ns = uint64_t(std::llround((tf.timestamp - t0) * 1e9));
    if (k > 0 && t_ns <= prev_t_ns) {
      return listed_at(
          error(ErrorCode::kBadInput, tf.depth_path + ": within a nanosecond of the frame before"),
          tf.depth_entry);
    }
    prev_t_ns = t_ns;
    const Eigen::Isometry3f T_WB = in.frame.T_WC * T_CB;
    auto out = rec.add_frame(t_ns, std::move(in), T_WB, ids);
    if (!out) {
      return listed_at(Status(out.status().code(), tf.depth_path + ": " + out.status().message()),
                       tf.depth_entry);
    }
    ++result.frames;
  }
  if (Status s = rec.close(); !s) return s;
  return result;
}

}  // namespace semexp::recorder
