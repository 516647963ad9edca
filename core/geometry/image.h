#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/util/check.h"

namespace regnet {

// A dense, row-major, channel-interleaved image: pixel (x, y) channel c is at
// data()[(y * width + x) * channels + c]. x is the column, y the row. In
// continuous image coordinates the centre of pixel (x, y) is at (x + 0.5, y +
// 0.5) and the image spans [0, width] x [0, height] (DeMoN's and COLMAP's
// convention; see camera.h).
template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels, T fill = T())
      : width_(width),
        height_(height),
        channels_(channels),
        data_(static_cast<size_t>(width) * height * channels, fill) {
    REGNET_CHECK(width >= 0 && height >= 0 && channels > 0)
        << "invalid image shape " << width << "x" << height << "x" << channels;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& vector() { return data_; }
  const std::vector<T>& vector() const { return data_; }

  T& at(int x, int y, int c = 0) {
    return data_[(static_cast<size_t>(y) * width_ + x) * channels_ + c];
  }
  const T& at(int x, int y, int c = 0) const {
    return data_[(static_cast<size_t>(y) * width_ + x) * channels_ + c];
  }

  bool operator==(const Image& other) const {
    return width_ == other.width_ && height_ == other.height_ &&
           channels_ == other.channels_ && data_ == other.data_;
  }
  bool operator!=(const Image& other) const { return !(*this == other); }

 private:
  int width_ = 0;
  int height_ = 0;
  int channels_ = 1;
  std::vector<T> data_;
};

// RGB, 8 bits per channel, 3 channels.
using ImageRgb8 = Image<uint8_t>;
// Single-channel float image (grey levels, depth in camera z with 0 = invalid).
using ImageF = Image<float>;

}  // namespace regnet
