#pragma once
/// @file Reading and writing images (PNG/JPEG through OpenCV), with the checks a depth
/// pipeline needs: bit depth, size, invalid values.

#include "core/image.h"

#include <array>
#include <string>

namespace semfuse::io {

/// Reads a single-channel 16-bit depth PNG and converts it to metres: depth = value / scale
/// (scale = 1000 for millimetres, 5000 for TUM). Values 0 and 65535 are invalid (stored as 0).
/// Throws core::IoError naming the file if it is missing, unreadable, not 16-bit
/// single-channel, or (when expected_width > 0) not expected_width × expected_height.
core::DepthImage readDepthPng(const std::string& path, double scale, int expected_width = 0,
                              int expected_height = 0);
/// Reads a single-channel 32-bit float depth image (TIFF) in metres; 0 is invalid. Throws
/// core::IoError naming the file (and the first offending pixel) if any value is NaN, infinite
/// or negative, besides the errors of readDepthPng.
core::DepthImage readDepthFloat(const std::string& path, int expected_width = 0,
                                int expected_height = 0);
/// Writes metres as a 32-bit float TIFF (exact depth, for simulated perfect sensors).
void writeDepthFloat(const std::string& path, const core::DepthImage& depth_m);

/// Writes metres as 16-bit PNG (value = round(depth·scale), saturated to 65534; 0 stays invalid).
void writeDepthPng(const std::string& path, const core::DepthImage& depth_m, double scale);

/// Reads an 8-bit colour image (PNG/JPEG) as RGB. Same errors as readDepthPng.
core::ColorImage readColorImage(const std::string& path, int expected_width = 0,
                                int expected_height = 0);
/// Reads an 8-bit image as single-channel intensity (colour converted to luma).
core::GrayImage readGrayImage(const std::string& path, int expected_width = 0,
                              int expected_height = 0);
/// Reads an 8- or 16-bit single-channel label PNG; 8-bit 255 and 16-bit 65535 map to kNoLabel.
core::LabelImage readLabelPng(const std::string& path, int expected_width = 0,
                              int expected_height = 0);

/// Writes 8-bit 1- or 3-channel (RGB) images and 16-bit label images as PNG, atomically.
void writePng(const std::string& path, const core::Image<uint8_t>& image);
void writeLabelPng(const std::string& path, const core::LabelImage& labels);

/// Luma of an RGB image (ITU-R BT.601).
core::GrayImage toGray(const core::ColorImage& rgb);
/// Nearest-neighbour resize of a colour image to the given size (for unregistered colour).
core::ColorImage resizeNearest(const core::ColorImage& rgb, int width, int height);
/// Draws `text` (OpenCV's Hershey sans-serif, anti-aliased) into an RGB image with its baseline
/// at row `baseline` starting at column `left`, `height_px` tall capitals. Text leaving the
/// image is clipped. Returns the text's width in pixels.
int drawText(core::ColorImage& rgb, const std::string& text, int left, int baseline, double height_px,
             const std::array<uint8_t, 3>& colour);
/// The width in pixels drawText would draw `text` with.
int textWidth(const std::string& text, double height_px);

}  // namespace semfuse::io
