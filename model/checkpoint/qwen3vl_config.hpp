// A Qwen3VLForConditionalGeneration config.json: the text decoder (text_config, parsed with
// Qwen3's rules plus interleaved MRoPE), the vision encoder (vision_config) and the special
// token ids that mark images in a prompt.
#pragma once

#include <string>

#include "model/checkpoint/qwen3_config.hpp"
#include "model/vision/vision_config.hpp"

namespace cadmate::model {

struct Qwen3VLConfig {
    std::string architecture = "Qwen3VLForConditionalGeneration";
    Qwen3Config text;  // text.mrope_section is always set (3 ints summing to head_dim / 2)
    Qwen3VLVisionConfig vision;
    // transformers' Qwen3VLConfig defaults (Qwen3-VL's tokenizer) when absent.
    int image_token_id = 151655;
    int video_token_id = 151656;
    int vision_start_token_id = 151652;
    int vision_end_token_id = 151653;
};

// `label` names the file in errors ("LABEL: text_config: missing 'hidden_size'"). Refuses
// model_type other than qwen3_vl (top) / qwen3_vl_text (text_config), rope types other than
// default, mrope_interleaved false (Qwen2-VL's sectioned MRoPE), a mrope_section that is not
// 3 non-negative ints summing to head_dim / 2, special token ids outside the vocab or equal
// to each other, and tie_word_embeddings given differently at the top and in text_config.
// rope_theta comes from text_config.rope_theta or rope_parameters.rope_theta (transformers
// 5), mrope_section / mrope_interleaved from rope_scaling (4.x) or rope_parameters (5.x);
// an absent mrope_section is transformers' default [24, 20, 20].
Qwen3VLConfig parse_qwen3vl_config(const std::string& text, const std::string& label);
Qwen3VLConfig load_qwen3vl_config(const std::string& path);

}  // namespace cadmate::model
