// The fields of a Hugging Face Qwen3 config.json that the forward pass needs.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace cadmate::model {

struct Qwen3Config {
    std::string architecture = "Qwen3ForCausalLM";
    int hidden_size = 0;
    int intermediate_size = 0;
    int num_hidden_layers = 0;
    int num_attention_heads = 0;
    int num_key_value_heads = 0;
    int head_dim = 0;
    double rms_norm_eps = 1e-6;
    double rope_theta = 1000000.0;
    int vocab_size = 0;
    bool tie_word_embeddings = false;
    int max_position_embeddings = 32768;
    std::vector<int> eos_token_ids;  // config.json eos_token_id (int or list), may be empty
    // Qwen3-VL's interleaved MRoPE: the (t, h, w) frequency counts, summing to head_dim / 2.
    // Empty for Qwen3 (plain RoPE); only model/checkpoint/qwen3vl_config sets it.
    std::vector<int> mrope_section;
};

// What differs between a Qwen3 config.json and a Qwen3-VL text_config: the model_type
// wanted and the defaults transformers fills in for absent fields.
struct Qwen3ConfigRules {
    const char* model_type = "qwen3";
    int default_head_dim = 0;  // 0: hidden_size / num_attention_heads (Qwen3Config)
    double default_rope_theta = 1000000.0;
    int default_max_position_embeddings = 32768;
};

// Parses config.json text; `label` names the file in errors. Checks the shapes are
// positive and consistent (heads divisible by kv heads).
Qwen3Config parse_qwen3_config(const std::string& text, const std::string& label);
Qwen3Config load_qwen3_config(const std::string& path);
// The shared body: the fields and checks above on one JSON object (a Qwen3 config.json, or
// a Qwen3-VL config's text_config); `label` prefixes every error.
Qwen3Config parse_qwen3_config_object(const nlohmann::json& j, const std::string& label, const Qwen3ConfigRules& rules);

}  // namespace cadmate::model
