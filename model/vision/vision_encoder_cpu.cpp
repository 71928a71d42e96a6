#include "model/vision/vision_encoder_cpu.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/vision/vision_kernels.hpp"
#include "model/vision/vision_positions.hpp"

namespace cadmate::model {

namespace {
constexpr double kLnEps = 1e-6;  // every LayerNorm of the vision tower
}

int VisionOutput::tokens() const {
    int n = 0;
    for (int t : tokens_per_image) n += t;
    return n;
}

Qwen3VLVisionCpu::Qwen3VLVisionCpu(Qwen3VLVisionWeights weights) : w_(std::move(weights)) {
    check_vision_weights(w_);
    inv_freq_ = cpu::rope_inv_freq(w_.config.head_dim() / 2, w_.config.rope_theta);
}

std::vector<float> Qwen3VLVisionCpu::merge(const std::vector<float>& x, int n, const VisionMergerWeights& m) const {
    const auto& c = w_.config;
    const int h = c.hidden_size, merged = h * c.merge_unit(), groups = n / c.merge_unit();
    // Patches of one merge block are consecutive rows, so [n][h] is already [groups][merged].
    std::vector<float> normed(x.size());
    if (m.postshuffle_norm)
        cpu::layer_norm(x.data(), normed.data(), groups, merged, m.norm_w.data(), m.norm_b.data(), kLnEps);
    else
        cpu::layer_norm(x.data(), normed.data(), n, h, m.norm_w.data(), m.norm_b.data(), kLnEps);
    std::vector<float> hid(static_cast<std::size_t>(groups) * merged);
    cpu::linear(normed.data(), groups, merged, m.fc1_w.data(), merged, m.fc1_b.data(), hid.data());
    cpu::gelu_erf(hid.data(), hid.size());
    std::vector<float> out(static_cast<std::size_t>(groups) * c.out_hidden_size);
    cpu::linear(hid.data(), groups, merged, m.fc2_w.data(), c.out_hidden_size, m.fc2_b.data(), out.data());
    return out;
}

VisionOutput Qwen3VLVisionCpu::forward(std::span<const float> pixel_values, std::span<const GridThw> grids) const {
    const auto& c = w_.config;
    const int m = c.spatial_merge_size, H = c.hidden_size, D = c.head_dim(), NH = c.num_heads;
    const int I = c.intermediate_size, P = c.patch_dim();
    if (grids.empty()) throw ModelError("vision forward: no images");
    long long total = 0;
    VisionOutput out;
    out.out_hidden = c.out_hidden_size;
    std::vector<cpu::Segment> segments;  // HF's cu_seqlens: one per frame of each image
    for (std::size_t i = 0; i < grids.size(); ++i) {
        const GridThw& g = grids[i];
        if (g.t <= 0 || g.h <= 0 || g.w <= 0 || g.h % m != 0 || g.w % m != 0 || g.patches() > (1 << 24))
            throw ModelError("vision forward: image " + std::to_string(i) + " grid_thw (" + std::to_string(g.t) + ", " +
                             std::to_string(g.h) + ", " + std::to_string(g.w) +
                             ") must be positive with h and w multiples of spatial_merge_size " + std::to_string(m));
        for (int f = 0; f < g.t; ++f)
            segments.push_back({static_cast<int>(total + static_cast<long long>(f) * g.h * g.w), g.h * g.w});
        total += g.patches();
        out.tokens_per_image.push_back(static_cast<int>(g.patches() / c.merge_unit()));
    }
    if (total > (1 << 24) || pixel_values.size() != static_cast<std::size_t>(total) * P)
        throw ModelError("vision forward: pixel_values has " + std::to_string(pixel_values.size()) + " floats, want " +
                         std::to_string(total) + " patches x " + std::to_string(P) + " (the grids' t*h*w x C*tps*ps^2)");
    const int N = static_cast<int>(total);

    // Patch embedding, then the resampled learned positions (both [N][H]).
    std::vector<float> x(static_cast<std::size_t>(N) * H);
    cpu::linear(pixel_values.data(), N, P, w_.patch_w.data(), H, w_.patch_b.data(), x.data());
    std::vector<std::array<int, 2>> coords;
    std::vector<PosTaps> taps;
    for (const GridThw& g : grids) {
        const auto gc = vision_patch_coords(g, m);
        coords.insert(coords.end(), gc.begin(), gc.end());
        const auto gt = vision_pos_taps(g, c.grid_per_side(), m);
        taps.insert(taps.end(), gt.begin(), gt.end());
    }
    tbb::parallel_for(0, N, [&](int n) {
        const PosTaps& t = taps[static_cast<std::size_t>(n)];
        float* row = &x[static_cast<std::size_t>(n) * H];
        for (int j = 0; j < H; ++j) {
            float p = 0;
            for (int k = 0; k < 4; ++k) p += w_.pos_embed[static_cast<std::size_t>(t.row[k]) * H + j] * t.weight[k];
            row[j] += p;
        }
    });

    std::vector<float> normed(x.size()), qkv(static_cast<std::size_t>(N) * 3 * H), attn(x.size()), tmp(x.size());
    std::vector<float> mlp(static_cast<std::size_t>(N) * I);
    const float scale = 1.0f / std::sqrt(static_cast<float>(D));
    for (int l = 0; l < c.depth; ++l) {
        const VisionBlockWeights& b = w_.blocks[static_cast<std::size_t>(l)];
        cpu::layer_norm(x.data(), normed.data(), N, H, b.norm1_w.data(), b.norm1_b.data(), kLnEps);
        cpu::linear(normed.data(), N, H, b.qkv_w.data(), 3 * H, b.qkv_b.data(), qkv.data());
        tbb::parallel_for(0, N, [&](int n) {
            const auto [r, col] = coords[static_cast<std::size_t>(n)];
            float* row = &qkv[static_cast<std::size_t>(n) * 3 * H];
            for (int h = 0; h < 2 * NH; ++h) vision_rope(row + static_cast<std::size_t>(h) * D, D, r, col, inv_freq_);
        });
        cpu::segment_attention(qkv.data(), attn.data(), NH, D, segments, scale);
        cpu::linear(attn.data(), N, H, b.proj_w.data(), H, b.proj_b.data(), tmp.data());
        for (std::size_t i = 0; i < x.size(); ++i) x[i] += tmp[i];
        cpu::layer_norm(x.data(), normed.data(), N, H, b.norm2_w.data(), b.norm2_b.data(), kLnEps);
        cpu::linear(normed.data(), N, H, b.fc1_w.data(), I, b.fc1_b.data(), mlp.data());
        cpu::gelu_tanh(mlp.data(), mlp.size());
        cpu::linear(mlp.data(), N, I, b.fc2_w.data(), H, b.fc2_b.data(), tmp.data());
        for (std::size_t i = 0; i < x.size(); ++i) x[i] += tmp[i];
        // HF appends deepstack features in block order, each through the merger at the
        // block's position in deepstack_visual_indexes.
        const auto& ds = c.deepstack_visual_indexes;
        const auto it = std::find(ds.begin(), ds.end(), l);
        if (it != ds.end()) out.deepstack.push_back(merge(x, N, w_.deepstack[static_cast<std::size_t>(it - ds.begin())]));
    }
    out.embeds = merge(x, N, w_.merger);
    return out;
}

}  // namespace cadmate::model
