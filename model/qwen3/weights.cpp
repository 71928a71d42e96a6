#include "model/qwen3/weights.hpp"

#include <spdlog/spdlog.h>

namespace cadmate::model {

Qwen3Weights load_qwen3_weights(const Checkpoint& ckpt, const std::string& prefix) {
    const Qwen3Config& c = ckpt.config();
    Qwen3Weights w;
    w.config = c;
    const std::int64_t H = c.hidden_size, I = c.intermediate_size, V = c.vocab_size, D = c.head_dim;
    const std::int64_t QD = static_cast<std::int64_t>(c.num_attention_heads) * D;
    const std::int64_t KD = static_cast<std::int64_t>(c.num_key_value_heads) * D;
    w.embed = ckpt.load_f32(prefix + "embed_tokens.weight", {V, H});
    w.final_norm = ckpt.load_f32(prefix + "norm.weight", {H});
    const bool has_head = ckpt.has("lm_head.weight");
    w.tied = c.tie_word_embeddings || !has_head;
    if (!c.tie_word_embeddings && !has_head)
        spdlog::warn("{}: no lm_head.weight although tie_word_embeddings is false; using the embedding", ckpt.dir());
    if (!w.tied) w.lm_head = ckpt.load_f32("lm_head.weight", {V, H});
    auto optional_bias = [&](const std::string& name, std::int64_t n) {
        return ckpt.has(name) ? ckpt.load_f32(name, {n}) : std::vector<float>{};
    };
    for (int l = 0; l < c.num_hidden_layers; ++l) {
        const std::string p = prefix + "layers." + std::to_string(l) + ".";
        Qwen3LayerWeights L;
        L.input_norm = ckpt.load_f32(p + "input_layernorm.weight", {H});
        L.post_norm = ckpt.load_f32(p + "post_attention_layernorm.weight", {H});
        L.q_proj = ckpt.load_f32(p + "self_attn.q_proj.weight", {QD, H});
        L.k_proj = ckpt.load_f32(p + "self_attn.k_proj.weight", {KD, H});
        L.v_proj = ckpt.load_f32(p + "self_attn.v_proj.weight", {KD, H});
        L.o_proj = ckpt.load_f32(p + "self_attn.o_proj.weight", {H, QD});
        L.q_bias = optional_bias(p + "self_attn.q_proj.bias", QD);
        L.k_bias = optional_bias(p + "self_attn.k_proj.bias", KD);
        L.v_bias = optional_bias(p + "self_attn.v_proj.bias", KD);
        L.o_bias = optional_bias(p + "self_attn.o_proj.bias", H);
        L.q_norm = ckpt.load_f32(p + "self_attn.q_norm.weight", {D});
        L.k_norm = ckpt.load_f32(p + "self_attn.k_norm.weight", {D});
        L.gate_proj = ckpt.load_f32(p + "mlp.gate_proj.weight", {I, H});
        L.up_proj = ckpt.load_f32(p + "mlp.up_proj.weight", {I, H});
        L.down_proj = ckpt.load_f32(p + "mlp.down_proj.weight", {H, I});
        w.layers.push_back(std::move(L));
    }
    return w;
}

}  // namespace cadmate::model
