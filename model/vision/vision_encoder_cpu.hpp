// Qwen3VLVisionModel's forward on the CPU, fp32, threaded (transformers'
// modeling_qwen3_vl.py): pixel_values + grid_thw of one or several images -> the merged
// visual tokens the text model splices in at its image placeholders, and the deepstack
// features it adds to its first hidden states.
//
//   patch embed (Conv3d with stride = kernel, i.e. a [hidden, patch_dim] GEMM)
//   + learned position table, bilinearly resampled to each grid (vision_positions.hpp)
//   blocks: x += proj(attn(LN1 x)) with 2-D rotary on q and k and full attention within
//           each frame of each image only; x += fc2(gelu_tanh(fc1(LN2 x)))
//   after block deepstack_visual_indexes[k]: deepstack[k] = merger_k(x), whose LayerNorm
//           runs over the merge^2 patches concatenated (use_postshuffle_norm)
//   embeds = merger(x): LayerNorm per patch, merge^2 consecutive patches concatenated,
//           fc1, exact (erf) GELU, fc2 -> out_hidden_size
#pragma once

#include <span>
#include <vector>

#include "model/vision/vision_encoder.hpp"
#include "model/vision/vision_weights.hpp"

namespace cadmate::model {

class Qwen3VLVisionCpu final : public VisionEncoder {
public:
    explicit Qwen3VLVisionCpu(Qwen3VLVisionWeights weights);

    const Qwen3VLVisionConfig& config() const { return w_.config; }
    const Qwen3VLVisionConfig& vision_config() const override { return w_.config; }
    VisionOutput encode(std::span<const float> pixel_values, std::span<const GridThw> grids) override {
        return forward(pixel_values, grids);
    }

    // pixel_values: [sum of t*h*w][patch_dim] as image_preprocess writes them (several
    // images concatenated in grid order). ModelError for a grid that is empty or not a
    // multiple of spatial_merge_size, or a pixel buffer whose length does not match.
    VisionOutput forward(std::span<const float> pixel_values, std::span<const GridThw> grids) const;

private:
    std::vector<float> merge(const std::vector<float>& x, int n, const VisionMergerWeights& m) const;

    Qwen3VLVisionWeights w_;
    std::vector<float> inv_freq_;  // head_dim / 4 rotary frequencies
};

}  // namespace cadmate::model
