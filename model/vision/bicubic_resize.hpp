// The antialiased bicubic resize of 8-bit RGB images that Qwen2-VL's image processor
// applies, reproduced in its fixed-point arithmetic so the bytes match the library's.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace cadmate::model {

// Which library's fixed-point bicubic to reproduce bit for bit. Both are the same
// separable antialiased filter (Keys a = -0.5, support 2 * max(1, in/out), horizontal
// pass then vertical, 8-bit result after each pass); they differ only in how the weights
// are quantised: torchvision (transformers 5's Qwen2VLImageProcessor, torch's uint8
// _upsample_bicubic2d_aa) uses int16 weights with as many fraction bits as fit; Pillow
// (transformers 4's processor, 5's Qwen2VLImageProcessorPil) uses 22 fraction bits.
enum class BicubicFlavor { Torchvision, Pillow };

// rgb: height rows of width RGB8 pixels. Returns out_height x out_width RGB8; an unchanged
// size returns the input bytes unchanged.
std::vector<std::uint8_t> resize_bicubic_rgb8(std::span<const std::uint8_t> rgb, int width, int height,
                                              int out_width, int out_height,
                                              BicubicFlavor flavor = BicubicFlavor::Torchvision);

}  // namespace cadmate::model
