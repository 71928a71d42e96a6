// PNG files through libpng: 8-bit RGB, no time or text chunks and a fixed zlib level and
// filter, so the same image is the same bytes on every run.
#pragma once

#include <string>

#include "render/image.hpp"

namespace cadmate {

// Throws std::runtime_error naming the path when it cannot be written.
void write_png(const std::string& path, const Image& image);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped). Throws std::runtime_error naming the path.
Image read_png(const std::string& path);

}  // namespace cadmate
