// Qwen3Gpu as the text decoder of Qwen3-VL (model/vl/qwen3vl_lm.hpp VlTextBackend): a
// planned row becomes a step with its (t, h, w) position, image rows carry their vision
// embeddings and DeepStack features (Qwen3Gpu::RowInputs). Picks (greedy / sampled) stay on
// the device. Wrap it as Qwen3VLLm(config, backend) to get the CausalLm.
#pragma once

#include "kernels/model/qwen3_gpu.hpp"
#include "model/vl/qwen3vl_lm.hpp"

namespace cadmate::gpu {

class Qwen3GpuVlBackend final : public model::VlTextBackend {
public:
    explicit Qwen3GpuVlBackend(Qwen3Gpu& text) : text_(text) {}
    const char* device() const override { return "cuda"; }
    int new_sequence() override { return text_.new_sequence(); }
    int fork(int seq) override { return text_.fork(seq); }
    void release(int seq) override { text_.release(seq); }
    int length(int seq) const override { return text_.length(seq); }
    std::vector<float> forward(const model::VlRowPlan& plan, std::span<const int> out_rows) override;
    bool picks_on_device() const override { return true; }
    bool forward_pick(const model::VlRowPlan& plan, std::span<const int> out_rows, const model::SamplingParams& p,
                      std::span<const double> uniforms, std::vector<model::SampledToken>* picked) override;

private:
    Qwen3Gpu& text_;
};

}  // namespace cadmate::gpu
