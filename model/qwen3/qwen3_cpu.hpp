// Qwen3ForCausalLM forward on the CPU (fp32, threaded). One entry point runs any set of
// rows through all layers at once, so a prompt's prefill and a batched decode step over many
// sequences share the same code. A row may also carry what Qwen3-VL's text model needs: a
// 3-D rope position apart from its KV-cache slot (interleaved MRoPE, when the config has an
// mrope_section), an input embedding instead of a token (the image rows), and DeepStack
// additions after the first decoder layers.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "model/qwen3/kv_cache.hpp"
#include "model/qwen3/weights.hpp"

namespace cadmate::model {

struct ForwardRow {
    KVCache* cache = nullptr;
    int slot = 0;              // KV-cache slot: a cache's rows take its next free slots, in order
    std::array<int, 3> pos{};  // rope position (t, h, w); plain RoPE (no mrope_section) reads pos[0]
    int token = 0;             // ignored when embed is set
    const float* embed = nullptr;  // [hidden]: the row's input instead of the token's embedding
};

// transformers' _deepstack_process: after decoder layer l < layers, row rows[i] of the
// forward gets data[l][i][:] added to its hidden state.
struct DeepstackInput {
    std::vector<int> rows;
    int layers = 0;
    const float* data = nullptr;  // [layers][rows.size()][hidden]
};

class Qwen3Cpu {
public:
    explicit Qwen3Cpu(Qwen3Weights weights);

    const Qwen3Config& config() const { return w_.config; }
    KVCache new_cache() const { return KVCache(w_.config); }

    // Appends `tokens` to one sequence; logits [vocab] of the last token, or [n][vocab] of
    // every token when all_logits. Rope positions are the slots.
    std::vector<float> prefill(KVCache& cache, std::span<const int> tokens, bool all_logits = false) const;
    // One new token for each of several distinct sequences; logits [B][vocab].
    std::vector<float> decode(std::span<KVCache* const> caches, std::span<const int> tokens) const;
    // The general step: validates the rows (slots, tokens, deepstack rows) and returns logits
    // [out_rows.size()][vocab] of the listed rows.
    std::vector<float> forward(std::span<const ForwardRow> rows, std::span<const int> out_rows,
                               const DeepstackInput* deepstack = nullptr) const;

private:
    // Runs rows (already validated); logits for the rows listed in `out_rows`.
    std::vector<float> run(std::span<const ForwardRow> rows, std::span<const int> out_rows,
                           const DeepstackInput* deepstack) const;

    Qwen3Weights w_;
    std::vector<float> inv_freq_;
    bool mrope_ = false;
    std::array<int, 3> mrope_section_{};
};

}  // namespace cadmate::model
