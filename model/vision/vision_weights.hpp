// Qwen3VLVisionModel weights as fp32 (F16/BF16 widened on load), every tensor's shape
// checked against the vision config so a mismatched checkpoint fails naming the tensor.
// Names as Qwen3-VL checkpoints store them under `model.visual.` (transformers >= 4.57),
// or under `visual.` (older exports); the prefix is picked by which one holds the patch
// embedding.
#pragma once

#include <string>
#include <vector>

#include "model/checkpoint/checkpoint.hpp"
#include "model/vision/vision_config.hpp"

namespace cadmate::model {

struct VisionBlockWeights {
    std::vector<float> norm1_w, norm1_b, norm2_w, norm2_b;  // [hidden] LayerNorms
    std::vector<float> qkv_w, qkv_b;                        // [3 * hidden, hidden], [3 * hidden]
    std::vector<float> proj_w, proj_b;                      // [hidden, hidden], [hidden]
    std::vector<float> fc1_w, fc1_b;                        // [intermediate, hidden], [intermediate]
    std::vector<float> fc2_w, fc2_b;                        // [hidden, intermediate], [hidden]
};

// Qwen3VLVisionPatchMerger: LayerNorm over hidden (main merger) or over hidden * merge^2
// (deepstack mergers: use_postshuffle_norm), then fc1 [4h, 4h], GELU, fc2 [out, 4h].
struct VisionMergerWeights {
    bool postshuffle_norm = false;
    std::vector<float> norm_w, norm_b;
    std::vector<float> fc1_w, fc1_b;
    std::vector<float> fc2_w, fc2_b;
};

struct Qwen3VLVisionWeights {
    Qwen3VLVisionConfig config;
    std::vector<float> patch_w;    // [hidden, C * tps * ps * ps]: the Conv3d kernel, flattened
    std::vector<float> patch_b;    // [hidden]
    std::vector<float> pos_embed;  // [num_position_embeddings, hidden]
    std::vector<VisionBlockWeights> blocks;
    VisionMergerWeights merger;
    std::vector<VisionMergerWeights> deepstack;  // one per config.deepstack_visual_indexes entry
};

// The prefix ("model.visual." or "visual.") the checkpoint uses; ModelError when neither
// holds patch_embed.proj.weight.
std::string vision_prefix(const Checkpoint& ckpt);
Qwen3VLVisionWeights load_vision_weights(const Checkpoint& ckpt, const Qwen3VLVisionConfig& config);

// Every weight's size against its config (ModelError naming the tensor): weights may be built
// by hand (tests, converters, random), and the CPU and CUDA encoders read each vector whole.
void check_vision_weights(const Qwen3VLVisionWeights& w);

}  // namespace cadmate::model
