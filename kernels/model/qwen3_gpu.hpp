// Qwen3ForCausalLM on one CUDA GPU, behind the same CausalLm interface as the CPU forward.
// Weights in bf16 (or fp32 for golden checks), GEMMs in cuBLAS with fp32 accumulation (our
// own weight-streaming GEMV for decode steps of <= 8 rows, replayed as a CUDA graph), the
// residual stream and every norm/softmax in fp32, and a paged KV cache (PagedKvBook) whose
// forks share the prompt's pages. See docs/model.md ("CUDA path").
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "kernels/model/lm_kernels.hpp"
#include "model/qwen3/causal_lm.hpp"
#include "model/qwen3/weights.hpp"

namespace cadmate::gpu {

struct Qwen3GpuOptions {
    LmType dtype = LmType::bf16;
    int page_size = 16;       // tokens per KV page
    std::int64_t kv_tokens = 0;  // KV capacity in tokens; 0 = 60% of the free memory after weights (<= 4M)
    int max_rows = 2048;      // rows per forward chunk (a longer prefill runs in chunks, in order)
    int gemv_max_rows = kLmGemvMaxRows;  // chunks of at most this many rows use lm_gemv, not cuBLAS (0: never)
    bool graphs = true;       // replay a captured CUDA graph for chunks that use lm_gemv (decode steps)
    bool shared_prefix = true;  // larger chunks: read prompt pages shared by forked rows once (lm_attention_shared)
    int shared_prefix_min_blocks = 0;  // ... when the plan has this many blocks x kv heads (0: the GPU's SM count)
};

class Qwen3Gpu final : public model::CausalLm {
public:
    Qwen3Gpu(const model::Qwen3Weights& w, const Qwen3GpuOptions& opt);
    // Random weights of a config's exact shape (uniform +-0.02, norms 1): speed measurements.
    static std::unique_ptr<Qwen3Gpu> random(const model::Qwen3Config& c, const Qwen3GpuOptions& opt, std::uint64_t seed);
    ~Qwen3Gpu() override;

    const model::Qwen3Config& config() const override;
    const char* device() const override { return "cuda"; }
    int new_sequence() override;
    int fork(int seq) override;
    void release(int seq) override;
    int length(int seq) const override;
    std::vector<float> forward(std::span<const model::LmStep> steps, std::span<const int> out_rows) override;
    // Greedy (argmax) or sampled (lm_sample) picks on the device; out_rows increasing.
    bool picks_on_device() const override { return true; }
    bool forward_pick(std::span<const model::LmStep> steps, std::span<const int> out_rows, const model::SamplingParams& p,
                      std::span<const double> uniforms, std::vector<model::SampledToken>* picked) override;

    // What Qwen3-VL's text model adds to a step (model/qwen3/qwen3_cpu.hpp ForwardRow and
    // DeepstackInput are the CPU side): per step a rope position (t, h, w) (empty: the
    // sequence position, all three equal); steps whose input is an embedding instead of the
    // token's (host [embed_steps][H] fp32); DeepStack features added to those rows after
    // each of the first deepstack_layers layers (host [layers][embed_steps][H]).
    struct RowInputs {
        std::span<const std::array<int, 3>> pos;
        std::span<const int> embed_steps;  // increasing step indices
        const float* embeds = nullptr;
        int deepstack_layers = 0;
        const float* deepstack = nullptr;
    };
    std::vector<float> forward_rows(std::span<const model::LmStep> steps, std::span<const int> out_rows,
                                    const RowInputs& in);
    bool forward_pick_rows(std::span<const model::LmStep> steps, std::span<const int> out_rows,
                           const model::SamplingParams& p, std::span<const double> uniforms,
                           std::vector<model::SampledToken>* picked, const RowInputs& in);

    std::size_t weight_bytes() const;  // bytes of every weight tensor read by one forward
    // Switches the small-chunk path at run time (benchmarks compare it with cuBLAS launches).
    void set_decode_path(int gemv_max_rows, bool graphs);
    void set_shared_prefix(bool on);  // Qwen3GpuOptions::shared_prefix at run time (benchmarks compare both)
    // GPU time by kind of work, summed over the chunks run while profiling is on (events
    // between kernel groups; graphs are not used meanwhile, so the split is of plain launches).
    struct Profile {
        double gemm_ms = 0, attention_ms = 0, other_ms = 0;  // other: embed, norms, q/k norm + RoPE, SwiGLU, lm_head norm
        int chunks = 0;
    };
    void set_profiling(bool on);
    Profile profile() const;
    std::int64_t kv_capacity_tokens() const;
    std::int64_t shared_prefix_chunks() const;  // chunks run so far with shared-prefix attention
    int free_kv_pages() const;

    struct Impl;  // opaque (defined in qwen3_gpu.cu)

private:
    explicit Qwen3Gpu(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace cadmate::gpu
