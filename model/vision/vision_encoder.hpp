// What a Qwen3-VL prompt builder needs of a vision encoder, on whichever device it runs:
// pixel_values + grid_thw of one or several images -> VisionOutput (merged tokens and
// DeepStack features). Qwen3VLVisionCpu (model/vision) and Qwen3VLVisionGpu (kernels/vision)
// implement it; both compute transformers' Qwen3VLVisionModel.
#pragma once

#include <span>
#include <vector>

#include "model/vision/vision_config.hpp"

namespace cadmate::model {

struct VisionOutput {
    int out_hidden = 0;
    std::vector<float> embeds;                  // [tokens][out_hidden], images in order
    std::vector<std::vector<float>> deepstack;  // [k][tokens][out_hidden], k in block order
    std::vector<int> tokens_per_image;          // t * h * w / merge^2 each
    int tokens() const;
};

class VisionEncoder {
public:
    virtual ~VisionEncoder() = default;
    virtual const Qwen3VLVisionConfig& vision_config() const = 0;
    // pixel_values: [sum of t*h*w][patch_dim] as image_preprocess writes them (several
    // images concatenated in grid order).
    virtual VisionOutput encode(std::span<const float> pixel_values, std::span<const GridThw> grids) = 0;
};

}  // namespace cadmate::model
