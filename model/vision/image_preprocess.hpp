// Qwen2-VL / Qwen3-VL image preprocessing, as transformers' Qwen2VLImageProcessor does it:
// smart_resize to multiples of patch * merge within [min_pixels, max_pixels], an
// antialiased bicubic resize of the 8-bit image (identity when the size is unchanged),
// rescale and normalise per channel, the frame repeated to temporal_patch_size, and the
// patches flattened in HF's merge-block order:
//   reshape(t, tps, C, gh/m, m, ps, gw/m, m, ps).permute(0, 3, 6, 4, 7, 2, 1, 5, 8)
// so row (t, bh, bw, mh, mw) holds patch (bh*m + mh, bw*m + mw), features (c, tp, y, x).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "model/vision/bicubic_resize.hpp"
#include "model/vision/vision_config.hpp"

namespace cadmate::model {

// transformers' smart_resize(height, width, factor, min_pixels, max_pixels) -> {h, w}:
// each side rounded to a multiple of factor (Python's round: half to even); when the area
// leaves [min_pixels, max_pixels] both sides are scaled by sqrt of the area ratio and
// floored (too large, at least factor) or ceiled (too small). ModelError, as HF's
// ValueError, for an aspect ratio over 200 or a non-positive side.
std::array<int, 2> smart_resize(int height, int width, int factor, long long min_pixels, long long max_pixels);

// Rescale + normalise one 8-bit value of channel c into the float the processor feeds the
// patch embedding. Torchvision fuses them ((x - mean/r) / (std/r) in fp32); Pillow
// rescales first (x * r, then (v - mean) / std in fp32): the two differ by an ulp or so.
float normalize_pixel(std::uint8_t x, int c, const ImageProcessorConfig& cfg,
                      BicubicFlavor flavor = BicubicFlavor::Torchvision);

struct RgbImageView {
    int width = 0, height = 0;
    std::span<const std::uint8_t> rgb;  // height * width * 3 bytes, row-major
};

// pixel_values of one or several images, concatenated in order.
struct PixelValues {
    std::vector<float> data;      // [rows][row_len]
    std::vector<GridThw> grids;   // one per image
    int row_len = 0;              // 3 * temporal_patch_size * patch_size^2
    long long rows() const;
};

// One still image -> grid (1, h/ps, w/ps) and its patches. ModelError for a size
// smart_resize refuses, a buffer of the wrong length, or (do_resize false) a size that is
// not a multiple of patch_size * merge_size.
PixelValues preprocess_image(const RgbImageView& image, const ImageProcessorConfig& cfg,
                             BicubicFlavor flavor = BicubicFlavor::Torchvision);
PixelValues preprocess_images(std::span<const RgbImageView> images, const ImageProcessorConfig& cfg,
                              BicubicFlavor flavor = BicubicFlavor::Torchvision);

}  // namespace cadmate::model
