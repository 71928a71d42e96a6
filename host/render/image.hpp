// An 8-bit RGB image, rows top to bottom: what the renderer returns and PNGs hold.
#pragma once

#include <cstdint>
#include <vector>

#include "render/palette.hpp"

namespace cadmate {

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  // 3 bytes per pixel, row-major from the top-left corner

    Image() = default;
    Image(int w, int h, Rgb fill = kBackground) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3) {
        for (size_t i = 0; i < rgb.size(); i += 3) rgb[i] = fill.r, rgb[i + 1] = fill.g, rgb[i + 2] = fill.b;
    }
    Rgb at(int x, int y) const {
        const size_t i = (size_t(y) * size_t(width) + size_t(x)) * 3;
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
    void set(int x, int y, Rgb c) {
        const size_t i = (size_t(y) * size_t(width) + size_t(x)) * 3;
        rgb[i] = c.r, rgb[i + 1] = c.g, rgb[i + 2] = c.b;
    }
};

}  // namespace cadmate
