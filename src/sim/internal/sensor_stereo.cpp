// Stereo sensors (docs/method.md §8): the real OpenCV block matchers on a rendered, rectified pair,
// so that their failure modes (textureless regions, occlusions, repetitive texture, the
// unmatched left band) are the genuine ones.

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>

#include "sim/internal/sensor_noise.h"

namespace semfuse::sim::internal {

int stereoNumDisparities(double fx, double baseline_m, double min_depth_m) {
  const double max_disparity = fx * baseline_m / min_depth_m;
  return std::max(16, 16 * static_cast<int>(std::ceil(max_disparity / 16.0)));
}

core::DepthImage stereoDepth(const core::GrayImage& left, const core::GrayImage& right, double fx,
                             double baseline_m, StereoAlgorithm algorithm) {
  if (left.empty() || left.width() != right.width() || left.height() != right.height()) {
    throw std::invalid_argument(
        "stereoDepth: left " + std::to_string(left.width()) + "x" + std::to_string(left.height()) +
        " and right " + std::to_string(right.width()) + "x" + std::to_string(right.height()) +
        " images must be non-empty and of equal size");
  }
  const int w = left.width(), h = left.height();
  // Block sizes grow with the resolution so that a block covers a similar patch of the scene.
  const int block = algorithm == StereoAlgorithm::kBM ? (w > 400 ? 15 : 9) : (w > 400 ? 7 : 5);
  int num_disparities = stereoNumDisparities(fx, baseline_m);
  // OpenCV needs the search range (plus the block) inside the image; tiny images search less.
  num_disparities = std::min(num_disparities, 16 * ((w - block) / 16));
  if (num_disparities < 16) {
    throw std::invalid_argument("stereoDepth: image width " + std::to_string(w) +
                                " too small for a 16-disparity search");
  }
  const cv::Mat l(h, w, CV_8UC1, const_cast<uint8_t*>(left.data()));
  const cv::Mat r(h, w, CV_8UC1, const_cast<uint8_t*>(right.data()));
  cv::Mat disparity;  // CV_16S, 4 fractional bits
  if (algorithm == StereoAlgorithm::kBM) {
    cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(num_disparities, block);
    bm->setPreFilterCap(31);
    bm->setTextureThreshold(10);
    bm->setUniquenessRatio(15);
    bm->setSpeckleWindowSize(100);
    bm->setSpeckleRange(32);  // BM compares in 1/16 px: 2 px
    bm->setDisp12MaxDiff(1);
    bm->compute(l, r, disparity);
  } else {
    const int area = block * block;
    cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
        /*minDisparity=*/0, num_disparities, block, /*P1=*/8 * area, /*P2=*/32 * area,
        /*disp12MaxDiff=*/1, /*preFilterCap=*/63, /*uniquenessRatio=*/10,
        /*speckleWindowSize=*/100, /*speckleRange=*/2,  // SGBM scales this by 16 itself
        cv::StereoSGBM::MODE_SGBM_3WAY);
    sgbm->compute(l, r, disparity);
  }
  core::DepthImage depth(w, h, 1, 0.f);
  const double fb = fx * baseline_m;
  for (int v = 0; v < h; ++v) {
    const int16_t* row = disparity.ptr<int16_t>(v);
    for (int u = 0; u < w; ++u) {
      if (row[u] <= 0) continue;  // invalid ((minDisparity − 1)·16) or at infinity
      depth(u, v) = static_cast<float>(fb * 16.0 / row[u]);
    }
  }
  return depth;
}

}  // namespace semfuse::sim::internal
