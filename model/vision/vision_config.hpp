// The Qwen3-VL vision side's two configs: the encoder's `vision_config` object of
// config.json (transformers' Qwen3VLVisionConfig) and preprocessor_config.json (the
// Qwen2VLImageProcessor fields that decide resizing, normalisation and patching).
#pragma once

#include <array>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace cadmate::model {

// One image's (or video's) patch grid, as image_grid_thw: frames / temporal_patch_size,
// rows and columns of patch_size patches.
struct GridThw {
    int t = 1, h = 0, w = 0;
    long long patches() const { return static_cast<long long>(t) * h * w; }
};

struct Qwen3VLVisionConfig {
    // Absent fields take transformers' Qwen3VLVisionConfig defaults (Qwen3-VL's own shape).
    int depth = 27;
    int hidden_size = 1152;
    int intermediate_size = 4304;
    int num_heads = 16;
    int in_channels = 3;
    int patch_size = 16;
    int temporal_patch_size = 2;
    int spatial_merge_size = 2;
    int out_hidden_size = 3584;
    int num_position_embeddings = 2304;  // a square grid of learned embeddings
    std::vector<int> deepstack_visual_indexes{8, 16, 24};
    std::string hidden_act = "gelu_pytorch_tanh";  // the only one supported (ViT MLP)
    double rope_theta = 10000.0;                   // the 2-D rotary's base

    int head_dim() const { return hidden_size / num_heads; }
    int merge_unit() const { return spatial_merge_size * spatial_merge_size; }
    int patch_dim() const { return in_channels * temporal_patch_size * patch_size * patch_size; }
    int grid_per_side() const;  // sqrt(num_position_embeddings)
};

// `obj` is config.json's "vision_config" object; `label` names the file in errors
// (ModelError "LABEL: vision_config.FIELD ..."). Refuses hidden_act other than
// gelu_pytorch_tanh, a non-square position table, head_dim not a multiple of 4 (the 2-D
// rotary splits it into row and column quarters), deepstack indexes outside [0, depth).
Qwen3VLVisionConfig parse_vision_config(const nlohmann::json& obj, const std::string& label);

struct ImageProcessorConfig {
    // Absent fields take Qwen2VLImageProcessor's defaults.
    int patch_size = 14;
    int temporal_patch_size = 2;
    int merge_size = 2;
    long long min_pixels = 56 * 56;
    long long max_pixels = 28 * 28 * 1280;
    std::array<double, 3> image_mean{0.48145466, 0.4578275, 0.40821073};
    std::array<double, 3> image_std{0.26862954, 0.26130258, 0.27577711};
    double rescale_factor = 1.0 / 255.0;
    bool do_resize = true, do_rescale = true, do_normalize = true;

    int factor() const { return patch_size * merge_size; }
};

// preprocessor_config.json text. min/max pixels from "size": {"shortest_edge" (= min
// pixels), "longest_edge" (= max pixels)} or from "min_pixels" / "max_pixels", which win
// (transformers' backward-compatible override). resample must be 3 (bicubic) when given.
ImageProcessorConfig parse_image_processor_config(const std::string& text, const std::string& label);
ImageProcessorConfig load_image_processor_config(const std::string& path);

}  // namespace cadmate::model
