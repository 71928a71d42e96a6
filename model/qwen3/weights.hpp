// Qwen3ForCausalLM weights as fp32 (bf16/f16 checkpoints are widened on load), each tensor's
// shape checked against config.json so a mismatched checkpoint fails naming the tensor.
#pragma once

#include <vector>

#include "model/checkpoint/checkpoint.hpp"

namespace cadmate::model {

struct Qwen3LayerWeights {
    std::vector<float> input_norm, post_norm;          // [hidden]
    std::vector<float> q_proj, k_proj, v_proj, o_proj;  // [out, in], row-major as HF stores them
    std::vector<float> q_bias, k_bias, v_bias, o_bias;  // empty unless the checkpoint has them
    std::vector<float> q_norm, k_norm;                  // [head_dim]
    std::vector<float> gate_proj, up_proj, down_proj;
};

struct Qwen3Weights {
    Qwen3Config config;
    std::vector<float> embed;       // [vocab, hidden]
    std::vector<float> final_norm;  // [hidden]
    std::vector<float> lm_head;     // [vocab, hidden]; empty when tied to embed
    bool tied = false;
    std::vector<Qwen3LayerWeights> layers;

    const float* lm_head_data() const { return tied ? embed.data() : lm_head.data(); }
};

// lm_head comes from embed_tokens when config.tie_word_embeddings is set or lm_head.weight
// is absent (what transformers does for a tied save_pretrained). `prefix` names the text
// model's tensors (embed_tokens, layers.N..., norm): "model." for Qwen3ForCausalLM,
// "model.language_model." for Qwen3VLForConditionalGeneration; lm_head.weight is top-level.
Qwen3Weights load_qwen3_weights(const Checkpoint& ckpt, const std::string& prefix = "model.");

}  // namespace cadmate::model
