#include "core/geometry/image_ops.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/check.h"

namespace regnet {
namespace {

void CheckColourImage(const ImageRgb8& image) {
  REGNET_CHECK(!image.empty()) << "empty image";
  REGNET_CHECK(image.channels() == 3 || image.channels() == 1)
      << "expected an RGB or grey image, got " << image.channels()
      << " channels";
}

}  // namespace

ImageRgb8 GreyImage8(const ImageRgb8& image) {
  CheckColourImage(image);
  if (image.channels() == 1) return image;
  ImageRgb8 grey(image.width(), image.height(), 1);
  const cv::Mat src(image.height(), image.width(), CV_8UC3,
                    const_cast<uint8_t*>(image.data()));
  cv::Mat dst(grey.height(), grey.width(), CV_8UC1, grey.data());
  cv::cvtColor(src, dst, cv::COLOR_RGB2GRAY);
  REGNET_CHECK(dst.data == grey.data())
      << "GreyImage8: OpenCV reallocated the output";
  return grey;
}

ImageF GreyImage(const ImageRgb8& image) {
  return GreyImage(image, image.width(), image.height());
}

ImageF GreyImage(const ImageRgb8& image, int width, int height) {
  CheckColourImage(image);
  REGNET_CHECK(width > 0 && height > 0)
      << "invalid grey image size " << width << "x" << height;
  const ImageRgb8 grey8 = GreyImage8(image);
  const cv::Mat grey(grey8.height(), grey8.width(), CV_8UC1,
                     const_cast<uint8_t*>(grey8.data()));
  ImageF out(width, height, 1);
  cv::Mat dst(height, width, CV_32F, out.data());
  if (grey.cols == width && grey.rows == height) {
    grey.convertTo(dst, CV_32F, 1.0 / 255.0);
  } else {
    cv::Mat f;
    grey.convertTo(f, CV_32F, 1.0 / 255.0);
    cv::resize(f, dst, cv::Size(width, height), 0, 0,
               (width < f.cols ? cv::INTER_AREA : cv::INTER_LINEAR));
  }
  REGNET_CHECK(dst.data == reinterpret_cast<uchar*>(out.data()))
      << "GreyImage: OpenCV reallocated the output";
  return out;
}

}  // namespace regnet
