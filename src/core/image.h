#pragma once
/// @file A minimal dense image: row-major, interleaved channels. Core stays free of OpenCV;
/// io converts at the file boundary.

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <vector>

namespace semfuse::core {

template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels = 1, T fill = T{})
      : width_(width), height_(height), channels_(channels),
        data_(static_cast<size_t>(width) * height * channels, fill) {}

  /// The image whose element i (row-major, channels interleaved) is value(i), each written
  /// once: the sized constructor first fills every element, a megabyte of fresh pages for each
  /// decoded depth frame.
  template <typename F>
  static Image generated(int width, int height, int channels, F&& value) {
    Image im;
    im.width_ = width;
    im.height_ = height;
    im.channels_ = channels;
    const size_t n = static_cast<size_t>(width) * height * channels;
    im.data_ = std::vector<T>(Generator<F>{0, &value}, Generator<F>{n, &value});
    return im;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  bool empty() const { return data_.empty(); }
  size_t size() const { return data_.size(); }

  T& operator()(int u, int v, int c = 0) { return data_[index(u, v, c)]; }
  const T& operator()(int u, int v, int c = 0) const { return data_[index(u, v, c)]; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  const T* row(int v) const { return data_.data() + static_cast<size_t>(v) * width_ * channels_; }
  T* row(int v) { return data_.data() + static_cast<size_t>(v) * width_ * channels_; }
  std::vector<T>& storage() { return data_; }
  const std::vector<T>& storage() const { return data_; }

 private:
  /// The values of generated() as the random-access range that std::vector copies in one pass.
  template <typename F>
  struct Generator {
    using iterator_category = std::random_access_iterator_tag;
    using value_type = T;
    using difference_type = std::ptrdiff_t;
    using pointer = const T*;
    using reference = T;
    size_t i;
    F* value;
    T operator*() const { return (*value)(i); }
    T operator[](difference_type d) const { return (*value)(i + d); }
    Generator& operator++() { ++i; return *this; }
    Generator operator++(int) { Generator g = *this; ++i; return g; }
    Generator& operator--() { --i; return *this; }
    Generator operator--(int) { Generator g = *this; --i; return g; }
    Generator& operator+=(difference_type d) { i += d; return *this; }
    Generator& operator-=(difference_type d) { i -= d; return *this; }
    Generator operator+(difference_type d) const { return {i + d, value}; }
    Generator operator-(difference_type d) const { return {i - d, value}; }
    difference_type operator-(const Generator& o) const { return difference_type(i) - difference_type(o.i); }
    bool operator==(const Generator& o) const { return i == o.i; }
    bool operator!=(const Generator& o) const { return i != o.i; }
    bool operator<(const Generator& o) const { return i < o.i; }
    bool operator>(const Generator& o) const { return i > o.i; }
    bool operator<=(const Generator& o) const { return i <= o.i; }
    bool operator>=(const Generator& o) const { return i >= o.i; }
  };

  size_t index(int u, int v, int c) const {
    return (static_cast<size_t>(v) * width_ + u) * channels_ + c;
  }
  int width_ = 0;
  int height_ = 0;
  int channels_ = 0;
  std::vector<T> data_;
};

using DepthImage = Image<float>;     ///< metres; 0 = invalid (NaN/inf never stored)
using GrayImage = Image<uint8_t>;    ///< 8-bit intensity
using ColorImage = Image<uint8_t>;   ///< 8-bit RGB, 3 channels
using LabelImage = Image<uint16_t>;  ///< class index per pixel, kNoLabel where unknown

}  // namespace semfuse::core
