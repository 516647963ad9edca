#include "core/geometry/warp.h"

#include <algorithm>
#include <cmath>

#include "core/geometry/se3.h"

namespace regnet {

WarpPoint WarpPixel(const Eigen::Vector2d& x0, double depth,
                    const Rigid3d& cam1_from_cam0, const PinholeCamera& cam0,
                    const PinholeCamera& cam1, double min_z) {
  WarpPoint w;
  if (!(depth > 0.0) || !std::isfinite(depth)) return w;
  const Eigen::Vector3d ray = cam0.Unproject(x0, 1.0);  // X = D * ray
  const Eigen::Vector3d p = cam1_from_cam0 * (depth * ray);
  w.point_in_cam1 = p;
  if (!(p.z() > min_z)) return w;
  w.valid = true;
  w.uv = cam1.Project(p);
  // d(u, v)/dp of u = fx x/z + skew y/z + cx, v = fy y/z + cy.
  const double iz = 1.0 / p.z();
  Eigen::Matrix<double, 2, 3> dproj;
  dproj << cam1.fx * iz, cam1.skew * iz,
      -(cam1.fx * p.x() + cam1.skew * p.y()) * iz * iz, 0.0, cam1.fy * iz,
      -cam1.fy * p.y() * iz * iz;
  w.duv_ddelta = dproj * DPerturbedPointDDelta(p);
  w.duv_ddepth = dproj * (cam1_from_cam0.rotation * ray);
  return w;
}

bool BilinearInside(double u, double v, int width, int height) {
  return u >= 0.5 && u <= width - 0.5 && v >= 0.5 && v <= height - 0.5;
}

namespace {

struct Taps {
  int x0, y0, x1, y1;
  double ax, ay;
};

bool ComputeTaps(const ImageF& image, double u, double v, Taps* t) {
  if (!BilinearInside(u, v, image.width(), image.height())) return false;
  const double px = u - 0.5;
  const double py = v - 0.5;
  t->x0 = static_cast<int>(std::floor(px));
  t->y0 = static_cast<int>(std::floor(py));
  // At the last pixel centre the far tap has weight 0: clamp it into the image.
  t->x1 = std::min(t->x0 + 1, image.width() - 1);
  t->y1 = std::min(t->y0 + 1, image.height() - 1);
  t->ax = px - t->x0;
  t->ay = py - t->y0;
  return true;
}

}  // namespace

bool SampleBilinear(const ImageF& image, double u, double v, float* values) {
  Taps t;
  if (!ComputeTaps(image, u, v, &t)) {
    for (int c = 0; c < image.channels(); ++c) values[c] = 0.0f;
    return false;
  }
  for (int c = 0; c < image.channels(); ++c) {
    const double i00 = image.at(t.x0, t.y0, c);
    const double i10 = image.at(t.x1, t.y0, c);
    const double i01 = image.at(t.x0, t.y1, c);
    const double i11 = image.at(t.x1, t.y1, c);
    values[c] =
        static_cast<float>((1.0 - t.ay) * ((1.0 - t.ax) * i00 + t.ax * i10) +
                           t.ay * ((1.0 - t.ax) * i01 + t.ax * i11));
  }
  return true;
}

bool SampleBilinearWithGradient(const ImageF& image, double u, double v, int c,
                                double* value, Eigen::Vector2d* gradient) {
  Taps t;
  if (!ComputeTaps(image, u, v, &t)) {
    *value = 0.0;
    gradient->setZero();
    return false;
  }
  const double i00 = image.at(t.x0, t.y0, c);
  const double i10 = image.at(t.x1, t.y0, c);
  const double i01 = image.at(t.x0, t.y1, c);
  const double i11 = image.at(t.x1, t.y1, c);
  *value = (1.0 - t.ay) * ((1.0 - t.ax) * i00 + t.ax * i10) +
           t.ay * ((1.0 - t.ax) * i01 + t.ax * i11);
  gradient->x() = (1.0 - t.ay) * (i10 - i00) + t.ay * (i11 - i01);
  gradient->y() = (1.0 - t.ax) * (i01 - i00) + t.ax * (i11 - i10);
  return true;
}

}  // namespace regnet
