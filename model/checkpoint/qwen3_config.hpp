// The fields of a Hugging Face Qwen3 config.json that the forward pass needs.
#pragma once

#include <string>
#include <vector>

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
};

// Parses config.json text; `label` names the file in errors. Checks the shapes are
// positive and consistent (heads divisible by kv heads).
Qwen3Config parse_qwen3_config(const std::string& text, const std::string& label);
Qwen3Config load_qwen3_config(const std::string& path);

}  // namespace cadmate::model
