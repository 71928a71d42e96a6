#include "model/vision/vision_weights.hpp"

#include "model/common/model_error.hpp"

#include <string>

namespace cadmate::model {

namespace {

using Shape = std::vector<std::int64_t>;

VisionMergerWeights load_merger(const Checkpoint& ckpt, const std::string& p, const Qwen3VLVisionConfig& c,
                                bool postshuffle) {
    const std::int64_t h = c.hidden_size, merged = static_cast<std::int64_t>(c.hidden_size) * c.merge_unit();
    VisionMergerWeights m;
    m.postshuffle_norm = postshuffle;
    const std::int64_t norm = postshuffle ? merged : h;
    m.norm_w = ckpt.load_f32(p + "norm.weight", {norm});
    m.norm_b = ckpt.load_f32(p + "norm.bias", {norm});
    m.fc1_w = ckpt.load_f32(p + "linear_fc1.weight", {merged, merged});
    m.fc1_b = ckpt.load_f32(p + "linear_fc1.bias", {merged});
    m.fc2_w = ckpt.load_f32(p + "linear_fc2.weight", {c.out_hidden_size, merged});
    m.fc2_b = ckpt.load_f32(p + "linear_fc2.bias", {c.out_hidden_size});
    return m;
}

// Weights may be built by hand (tests, converters): check every size against the config so
// the forward never reads past a vector.
void check_size(const std::vector<float>& v, std::size_t want, const std::string& what) {
    if (v.size() != want)
        throw ModelError("vision weights: " + what + " has " + std::to_string(v.size()) + " floats, want " +
                         std::to_string(want));
}

void check_merger(const VisionMergerWeights& m, const Qwen3VLVisionConfig& c, bool postshuffle, const std::string& what) {
    const std::size_t h = static_cast<std::size_t>(c.hidden_size), mg = h * static_cast<std::size_t>(c.merge_unit());
    const std::size_t out = static_cast<std::size_t>(c.out_hidden_size);
    if (m.postshuffle_norm != postshuffle) throw ModelError("vision weights: " + what + " has the wrong norm kind");
    check_size(m.norm_w, postshuffle ? mg : h, what + ".norm.weight");
    check_size(m.norm_b, postshuffle ? mg : h, what + ".norm.bias");
    check_size(m.fc1_w, mg * mg, what + ".linear_fc1.weight");
    check_size(m.fc1_b, mg, what + ".linear_fc1.bias");
    check_size(m.fc2_w, out * mg, what + ".linear_fc2.weight");
    check_size(m.fc2_b, out, what + ".linear_fc2.bias");
}

}  // namespace

std::string vision_prefix(const Checkpoint& ckpt) {
    for (const char* p : {"model.visual.", "visual."})
        if (ckpt.has(std::string(p) + "patch_embed.proj.weight")) return p;
    throw ModelError(ckpt.dir() +
                     ": checkpoint has no vision encoder (no 'model.visual.patch_embed.proj.weight' or "
                     "'visual.patch_embed.proj.weight')");
}

Qwen3VLVisionWeights load_vision_weights(const Checkpoint& ckpt, const Qwen3VLVisionConfig& c) {
    const std::string p = vision_prefix(ckpt);
    const std::int64_t h = c.hidden_size, inter = c.intermediate_size;
    Qwen3VLVisionWeights w;
    w.config = c;
    // Conv3d weight [hidden, C, tps, ps, ps]: flattened it is the [hidden, patch_dim] matrix
    // whose columns are in pixel_values' (c, t, y, x) order.
    w.patch_w = ckpt.load_f32(p + "patch_embed.proj.weight",
                              {h, c.in_channels, c.temporal_patch_size, c.patch_size, c.patch_size});
    w.patch_b = ckpt.load_f32(p + "patch_embed.proj.bias", {h});
    w.pos_embed = ckpt.load_f32(p + "pos_embed.weight", {c.num_position_embeddings, h});
    for (int i = 0; i < c.depth; ++i) {
        const std::string b = p + "blocks." + std::to_string(i) + ".";
        VisionBlockWeights bw;
        bw.norm1_w = ckpt.load_f32(b + "norm1.weight", {h});
        bw.norm1_b = ckpt.load_f32(b + "norm1.bias", {h});
        bw.norm2_w = ckpt.load_f32(b + "norm2.weight", {h});
        bw.norm2_b = ckpt.load_f32(b + "norm2.bias", {h});
        bw.qkv_w = ckpt.load_f32(b + "attn.qkv.weight", {3 * h, h});
        bw.qkv_b = ckpt.load_f32(b + "attn.qkv.bias", {3 * h});
        bw.proj_w = ckpt.load_f32(b + "attn.proj.weight", {h, h});
        bw.proj_b = ckpt.load_f32(b + "attn.proj.bias", {h});
        bw.fc1_w = ckpt.load_f32(b + "mlp.linear_fc1.weight", {inter, h});
        bw.fc1_b = ckpt.load_f32(b + "mlp.linear_fc1.bias", {inter});
        bw.fc2_w = ckpt.load_f32(b + "mlp.linear_fc2.weight", {h, inter});
        bw.fc2_b = ckpt.load_f32(b + "mlp.linear_fc2.bias", {h});
        w.blocks.push_back(std::move(bw));
    }
    // A checkpoint with more blocks than the config says is a config/checkpoint mismatch.
    if (ckpt.has(p + "blocks." + std::to_string(c.depth) + ".norm1.weight"))
        throw ModelError(ckpt.dir() + ": tensor '" + p + "blocks." + std::to_string(c.depth) +
                         ".norm1.weight' exists but vision_config.depth is " + std::to_string(c.depth));
    w.merger = load_merger(ckpt, p + "merger.", c, false);
    for (std::size_t k = 0; k < c.deepstack_visual_indexes.size(); ++k)
        w.deepstack.push_back(load_merger(ckpt, p + "deepstack_merger_list." + std::to_string(k) + ".", c, true));
    const std::string extra = p + "deepstack_merger_list." + std::to_string(c.deepstack_visual_indexes.size()) +
                              ".norm.weight";
    if (ckpt.has(extra))
        throw ModelError(ckpt.dir() + ": tensor '" + extra + "' exists but vision_config.deepstack_visual_indexes has " +
                         std::to_string(c.deepstack_visual_indexes.size()) + " entries");
    return w;
}

void check_vision_weights(const Qwen3VLVisionWeights& w) {
    const auto& c = w.config;
    const std::size_t h = static_cast<std::size_t>(c.hidden_size), in = static_cast<std::size_t>(c.intermediate_size);
    check_size(w.patch_w, h * static_cast<std::size_t>(c.patch_dim()), "patch_embed.proj.weight");
    check_size(w.patch_b, h, "patch_embed.proj.bias");
    check_size(w.pos_embed, static_cast<std::size_t>(c.num_position_embeddings) * h, "pos_embed.weight");
    if (w.blocks.size() != static_cast<std::size_t>(c.depth))
        throw ModelError("vision weights: " + std::to_string(w.blocks.size()) + " blocks, config depth " +
                         std::to_string(c.depth));
    for (std::size_t i = 0; i < w.blocks.size(); ++i) {
        const auto& b = w.blocks[i];
        const std::string p = "blocks." + std::to_string(i) + ".";
        check_size(b.norm1_w, h, p + "norm1.weight");
        check_size(b.norm1_b, h, p + "norm1.bias");
        check_size(b.norm2_w, h, p + "norm2.weight");
        check_size(b.norm2_b, h, p + "norm2.bias");
        check_size(b.proj_b, h, p + "attn.proj.bias");
        check_size(b.fc2_b, h, p + "mlp.linear_fc2.bias");
        check_size(b.qkv_w, 3 * h * h, p + "attn.qkv.weight");
        check_size(b.qkv_b, 3 * h, p + "attn.qkv.bias");
        check_size(b.proj_w, h * h, p + "attn.proj.weight");
        check_size(b.fc1_w, in * h, p + "mlp.linear_fc1.weight");
        check_size(b.fc1_b, in, p + "mlp.linear_fc1.bias");
        check_size(b.fc2_w, h * in, p + "mlp.linear_fc2.weight");
    }
    check_merger(w.merger, c, false, "merger");
    if (w.deepstack.size() != c.deepstack_visual_indexes.size())
        throw ModelError("vision weights: " + std::to_string(w.deepstack.size()) + " deepstack mergers, config lists " +
                         std::to_string(c.deepstack_visual_indexes.size()));
    for (std::size_t k = 0; k < w.deepstack.size(); ++k)
        check_merger(w.deepstack[k], c, true, "deepstack_merger_list." + std::to_string(k));
}

}  // namespace cadmate::model
