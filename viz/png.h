#pragma once

#include <string>

#include "core/geometry/image.h"

namespace regnet {

// Writes an RGB8 (3-channel) or grey (1-channel) image as PNG, atomically (the
// file appears complete or not at all). Throws regnet::Error naming the path on
// failure. Needs no display.
void WritePng(const ImageRgb8& image, const std::string& path);

// Reads a PNG as RGB8 (grey and RGBA files are converted). Throws regnet::Error
// naming the path when it is missing or not a PNG.
ImageRgb8 ReadPng(const std::string& path);

}  // namespace regnet
