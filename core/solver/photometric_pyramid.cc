#include "core/solver/photometric_pyramid.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/image_ops.h"
#include "core/util/check.h"

namespace regnet {

ImageF SanitizedDepth(const ImageF& depth, int width, int height) {
  REGNET_CHECK(depth.channels() == 1) << "depth must have one channel";
  REGNET_CHECK(width > 0 && height > 0)
      << "invalid depth size " << width << "x" << height;
  // Nearest-neighbour resizing copies values, so sanitising after it is the
  // same as before it (and touches fewer pixels).
  ImageF out(width, height, 1);
  if (width == depth.width() && height == depth.height()) {
    std::copy_n(depth.data(), depth.size(), out.data());
  } else {
    cv::Mat src(depth.height(), depth.width(), CV_32F,
                const_cast<float*>(depth.data()));
    cv::Mat dst(height, width, CV_32F, out.data());
    cv::resize(src, dst, cv::Size(width, height), 0, 0, cv::INTER_NEAREST);
    REGNET_CHECK(dst.data == reinterpret_cast<uchar*>(out.data()))
        << "SanitizedDepth: OpenCV reallocated the output";
  }
  float* d = out.data();
  for (size_t i = 0; i < out.size(); ++i) {
    // NaN fails the comparison; +inf is not finite.
    if (!(d[i] > 0.0f && std::isfinite(d[i]))) d[i] = 0.0f;
  }
  return out;
}

namespace {

ImageF Downsample2x2(const ImageF& in) {
  const int w = in.width() / 2, h = in.height() / 2;
  ImageF out(w, h, 1);
  for (int y = 0; y < h; ++y) {
    const float* r0 = in.data() + static_cast<size_t>(2 * y) * in.width();
    const float* r1 = r0 + in.width();
    float* o = out.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      o[x] =
          ((r0[2 * x] + r0[2 * x + 1]) + (r1[2 * x] + r1[2 * x + 1])) * 0.25f;
    }
  }
  return out;
}

ImageF DownsampleDepth2x2(const ImageF& in) {
  const int w = in.width() / 2, h = in.height() / 2;
  ImageF out(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float sum = 0.0f;
      int count = 0;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const float d = in.at(2 * x + dx, 2 * y + dy);
          if (d > 0.0f) {
            sum += d;
            ++count;
          }
        }
      }
      out.at(x, y) = count > 0 ? sum / static_cast<float>(count) : 0.0f;
    }
  }
  return out;
}

}  // namespace

PhotometricLevel DownsamplePhotometricLevel(const PhotometricLevel& level) {
  PhotometricLevel out;
  out.image0 = Downsample2x2(level.image0);
  out.image1 = Downsample2x2(level.image1);
  out.depth0 = DownsampleDepth2x2(level.depth0);
  out.camera0 = level.camera0.Scaled(0.5, 0.5);
  out.camera1 = level.camera1.Scaled(0.5, 0.5);
  return out;
}

std::vector<PhotometricLevel> BuildPhotometricPyramid(const ImagePair& pair,
                                                      int num_levels, int width,
                                                      int height) {
  REGNET_CHECK(num_levels >= 1)
      << "num_levels must be >= 1, got " << num_levels;
  REGNET_CHECK(width >= 0 && height >= 0 && (width == 0) == (height == 0))
      << "working size must be both 0 or both positive, got " << width << "x"
      << height;
  const Frame& v0 = pair.v0;
  const Frame& v1 = pair.v1;
  REGNET_CHECK(!v0.depth.empty())
      << "pair '" << pair.name << "': the conventional method needs v0's depth";
  REGNET_CHECK(v0.depth.width() == v0.image.width() &&
               v0.depth.height() == v0.image.height())
      << "pair '" << pair.name << "': v0 depth " << v0.depth.width() << "x"
      << v0.depth.height() << " differs from its image " << v0.image.width()
      << "x" << v0.image.height();
  REGNET_CHECK(!v1.image.empty())
      << "pair '" << pair.name << "': v1 has no image";

  const int w0 = width > 0 ? width : v0.image.width();
  const int h0 = height > 0 ? height : v0.image.height();
  const int w1 = width > 0 ? width : v1.image.width();
  const int h1 = height > 0 ? height : v1.image.height();
  PhotometricLevel fine;
  fine.camera0 = v0.camera.Scaled(static_cast<double>(w0) / v0.image.width(),
                                  static_cast<double>(h0) / v0.image.height());
  fine.camera1 = v1.camera.Scaled(static_cast<double>(w1) / v1.image.width(),
                                  static_cast<double>(h1) / v1.image.height());
  fine.image0 = GreyImage(v0.image, w0, h0);
  fine.image1 = GreyImage(v1.image, w1, h1);
  fine.depth0 = SanitizedDepth(v0.depth, w0, h0);

  std::vector<PhotometricLevel> fine_first;
  fine_first.push_back(std::move(fine));
  for (int l = 1; l < num_levels; ++l) {
    const PhotometricLevel& last = fine_first.back();
    if (std::min({last.image0.width(), last.image0.height(),
                  last.image1.width(), last.image1.height()}) < 16)
      break;
    fine_first.push_back(DownsamplePhotometricLevel(last));
  }
  return std::vector<PhotometricLevel>(
      std::make_move_iterator(fine_first.rbegin()),
      std::make_move_iterator(fine_first.rend()));
}

}  // namespace regnet
