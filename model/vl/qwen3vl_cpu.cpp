#include "model/vl/qwen3vl_cpu.hpp"

#include <algorithm>
#include <map>
#include <string>

#include "model/common/model_error.hpp"
#include "model/vl/vl_row_plan.hpp"

namespace cadmate::model {

std::string qwen3vl_text_prefix(const Checkpoint& ckpt) {
    const bool nested = ckpt.has("model.language_model.embed_tokens.weight") || !ckpt.has("model.embed_tokens.weight");
    return nested ? "model.language_model." : "model.";
}

Qwen3Weights load_qwen3vl_text_weights(const std::string& dir, const Qwen3VLConfig& c) {
    const Checkpoint ckpt(dir, c.text);
    return load_qwen3_weights(ckpt, qwen3vl_text_prefix(ckpt));
}

std::vector<ImageFeatures> split_vision_output(const VisionOutput& out, std::span<const GridThw> grids, int merge) {
    const std::size_t H = static_cast<std::size_t>(out.out_hidden);
    std::size_t total = 0;
    std::vector<std::size_t> first;
    for (const GridThw& g : grids) {
        first.push_back(total);
        total += static_cast<std::size_t>(image_token_count(g, merge));
    }
    if (out.embeds.size() != total * H)
        throw ModelError("vision output: " + std::to_string(out.embeds.size()) + " embedding floats for " +
                         std::to_string(total) + " tokens x " + std::to_string(H) + " of the grids");
    for (const auto& d : out.deepstack)
        if (d.size() != total * H) throw ModelError("vision output: a deepstack level does not match the grids");
    std::vector<ImageFeatures> images;
    for (std::size_t k = 0; k < grids.size(); ++k) {
        const std::size_t n = static_cast<std::size_t>(image_token_count(grids[k], merge));
        const auto slice = [&](const std::vector<float>& v) {
            const auto b = v.begin() + static_cast<std::ptrdiff_t>(first[k] * H);
            return std::vector<float>(b, b + static_cast<std::ptrdiff_t>(n * H));
        };
        ImageFeatures im;
        im.grid = grids[k];
        im.embeds = slice(out.embeds);
        for (const auto& d : out.deepstack) im.deepstack.push_back(slice(d));
        images.push_back(std::move(im));
    }
    return images;
}

std::vector<float> forward_vl_rows(const Qwen3Cpu& text, const VlRowPlan& plan, std::span<const int> out_rows,
                                   const std::function<KVCache&(int)>& cache_of) {
    std::vector<ForwardRow> rows;
    rows.reserve(plan.rows.size());
    for (const VlRowPlan::Row& r : plan.rows) rows.push_back({&cache_of(r.seq), r.slot, r.pos, r.token, r.embed});
    const DeepstackInput ds{plan.deepstack_rows, plan.deepstack_levels, plan.deepstack.data()};
    return text.forward(rows, out_rows, plan.deepstack_levels > 0 ? &ds : nullptr);
}

Qwen3VLCpu::Qwen3VLCpu(Qwen3VLConfig config, Qwen3Weights text) : config_(std::move(config)), text_(std::move(text)) {
    if (text_.config().mrope_section != config_.text.mrope_section)
        throw ModelError("Qwen3VLCpu: the text weights' config has no (or another) mrope_section");
}

Qwen3VLCpu::Qwen3VLCpu(const std::string& dir) : Qwen3VLCpu(dir, load_qwen3vl_config(dir + "/config.json")) {}

Qwen3VLCpu::Qwen3VLCpu(const std::string& dir, Qwen3VLConfig config)
    : config_(std::move(config)), text_(load_qwen3vl_text_weights(dir, config_)) {}

VisionTokenIds Qwen3VLCpu::vision_tokens() const { return vision_token_ids(config_); }

std::vector<float> Qwen3VLCpu::forward(std::span<const Chunk> chunks, std::span<const int> out_rows) const {
    // Each distinct sequence gets a key for the plan; rows then run on its KV cache.
    std::map<VlSequence*, int> key;
    std::vector<VlSequence*> seq_of;
    std::map<int, VlSeqState> before;
    std::vector<VlPlanChunk> plan_chunks;
    for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
        const Chunk& ch = chunks[ci];
        if (!ch.seq) throw ModelError("forward: chunk " + std::to_string(ci) + " has no sequence");
        const auto [it, fresh] = key.try_emplace(ch.seq, static_cast<int>(seq_of.size()));
        if (fresh) {
            seq_of.push_back(ch.seq);
            before[it->second] = {ch.seq->cache.length(), ch.seq->rope_delta};
        }
        plan_chunks.push_back({it->second, ch.ids, ch.images});
    }
    const VlRowPlan plan = plan_vl_rows(plan_chunks, before, vision_tokens(), config_.text.hidden_size);
    std::vector<float> logits = forward_vl_rows(text_, plan, out_rows, [&](int k) -> KVCache& {
        return seq_of[static_cast<std::size_t>(k)]->cache;
    });
    for (const auto& [k, st] : plan.after) seq_of[static_cast<std::size_t>(k)]->rope_delta = st.rope_delta;
    return logits;
}

std::vector<float> Qwen3VLCpu::prefill(VlSequence& seq, std::span<const int> ids, std::span<const ImageFeatures> images,
                                       bool all_logits) const {
    if (ids.empty()) throw ModelError("prefill: no tokens");
    Chunk ch{&seq, ids, {}};
    for (const ImageFeatures& im : images) ch.images.push_back(&im);
    std::vector<int> out;
    for (std::size_t i = all_logits ? 0 : ids.size() - 1; i < ids.size(); ++i) out.push_back(static_cast<int>(i));
    return forward(std::span<const Chunk>(&ch, 1), out);
}

std::vector<float> Qwen3VLCpu::decode(std::span<VlSequence* const> seqs, std::span<const int> tokens) const {
    if (seqs.size() != tokens.size()) throw ModelError("decode: one token per sequence");
    std::vector<Chunk> chunks;
    std::vector<int> out;
    for (std::size_t i = 0; i < seqs.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j)
            if (seqs[j] == seqs[i]) throw ModelError("decode: a sequence appears twice in one step");
        chunks.push_back({seqs[i], tokens.subspan(i, 1), {}});
        out.push_back(static_cast<int>(i));
    }
    return forward(chunks, out);
}

}  // namespace cadmate::model
