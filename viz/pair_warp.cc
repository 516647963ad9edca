#include "viz/pair_warp.h"

#include <cmath>
#include <limits>

#include "core/geometry/image_ops.h"
#include "core/geometry/warp.h"
#include "core/util/check.h"

namespace regnet {

WarpedTarget WarpTargetIntoSource(const ImagePair& pair,
                                  const Rigid3d& cam1_from_cam0,
                                  const ImageF& depth0) {
  const ImageF& depth = depth0.empty() ? pair.v0.depth : depth0;
  const ImageRgb8& i1 = pair.v0.image;
  const ImageRgb8& i2 = pair.v1.image;
  REGNET_CHECK(!depth.empty())
      << "pair '" << pair.name << "': warping v1 into v0 needs v0's depth";
  REGNET_CHECK(depth.width() == i1.width() && depth.height() == i1.height())
      << "pair '" << pair.name << "': depth is " << depth.width() << "x"
      << depth.height() << " but v0's image is " << i1.width() << "x"
      << i1.height();
  REGNET_CHECK(i1.channels() == 3)
      << "pair '" << pair.name << "': v0's image has " << i1.channels()
      << " channels, expected 3";
  REGNET_CHECK(!i2.empty() && i2.channels() == 3)
      << "pair '" << pair.name << "': v1 has no RGB image";

  // Sample v1 as float (core's bilinear sampler works on ImageF).
  ImageF i2f(i2.width(), i2.height(), 3);
  for (size_t k = 0; k < i2.size(); ++k) i2f.vector()[k] = i2.vector()[k];
  const ImageF g1 = GreyImage(i1);

  WarpedTarget out;
  out.image = ImageRgb8(i1.width(), i1.height(), 3, 0);
  out.error = ImageF(i1.width(), i1.height(), 1,
                     std::numeric_limits<float>::quiet_NaN());
  double sum = 0.0;
  for (int y = 0; y < i1.height(); ++y) {
    for (int x = 0; x < i1.width(); ++x) {
      const float d = depth.at(x, y);
      if (!(d > 0.0f) || !std::isfinite(d)) continue;
      const WarpPoint w =
          WarpPixel(Eigen::Vector2d(x + 0.5, y + 0.5), d, cam1_from_cam0,
                    pair.v0.camera, pair.v1.camera);
      float rgb[3];
      if (!w.valid || !SampleBilinear(i2f, w.uv.x(), w.uv.y(), rgb)) continue;
      for (int c = 0; c < 3; ++c) {
        out.image.at(x, y, c) = static_cast<uint8_t>(
            std::lround(std::fmin(std::fmax(rgb[c], 0.f), 255.f)));
      }
      const double grey = Rec601Luma(rgb[0], rgb[1], rgb[2]) / 255.0;
      const float e = static_cast<float>(std::fabs(g1.at(x, y) - grey));
      out.error.at(x, y) = e;
      sum += e;
      ++out.num_valid;
    }
  }
  out.mean_error = out.num_valid > 0 ? sum / out.num_valid
                                     : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace regnet
