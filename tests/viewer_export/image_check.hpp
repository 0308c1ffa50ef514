#pragma once
// "Not blank" for rendered images: enough pixels differ from the background (the corner
// colour) and the grey levels vary.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace semexp::viewer_export::test {

struct ImageStats {
  int width = 0, height = 0;
  double grey_stddev = 0.0;
  double foreground_fraction = 0.0;  // pixels further than 24 (L1 over BGR) from the corner
  int distinct_colours = 0;          // of colours quantised to 4 bits a channel
};

inline ImageStats image_stats(const std::string& png) {
  ImageStats s;
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  if (img.empty()) {
    ADD_FAILURE() << png << ": not a readable image";
    return s;
  }
  s.width = img.cols;
  s.height = img.rows;
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  s.grey_stddev = stddev[0];
  const cv::Vec3b bg = img.at<cv::Vec3b>(img.rows - 1, img.cols - 1);
  size_t fg = 0;
  std::vector<bool> seen(4096, false);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      const int d = std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]);
      if (d > 24) ++fg;
      const int q = (p[0] >> 4) << 8 | (p[1] >> 4) << 4 | (p[2] >> 4);
      if (!seen[size_t(q)]) {
        seen[size_t(q)] = true;
        ++s.distinct_colours;
      }
    }
  }
  s.foreground_fraction = double(fg) / double(img.rows * img.cols);
  return s;
}

}  // namespace semexp::viewer_export::test
