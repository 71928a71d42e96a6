// Qwen3ForCausalLM forward on the CPU (fp32, threaded). One entry point runs any set of
// (sequence, position, token) rows through all layers at once, so a prompt's prefill and a
// batched decode step over many sequences share the same code.
#pragma once

#include <span>
#include <vector>

#include "model/qwen3/kv_cache.hpp"
#include "model/qwen3/weights.hpp"

namespace cadmate::model {

class Qwen3Cpu {
public:
    explicit Qwen3Cpu(Qwen3Weights weights);

    const Qwen3Config& config() const { return w_.config; }
    KVCache new_cache() const { return KVCache(w_.config); }

    // Appends `tokens` to one sequence; logits [vocab] of the last token, or [n][vocab] of
    // every token when all_logits.
    std::vector<float> prefill(KVCache& cache, std::span<const int> tokens, bool all_logits = false) const;
    // One new token for each of several distinct sequences; logits [B][vocab].
    std::vector<float> decode(std::span<KVCache* const> caches, std::span<const int> tokens) const;

private:
    struct Row {
        KVCache* cache;
        int pos;
        int token;
    };
    // Runs rows (positions already validated); logits for the rows listed in `out_rows`.
    std::vector<float> run(const std::vector<Row>& rows, const std::vector<int>& out_rows) const;

    Qwen3Weights w_;
    std::vector<float> inv_freq_;
};

}  // namespace cadmate::model
