// Host code only (it lives with the CUDA library that defines Qwen3Gpu).
#include "kernels/model/qwen3vl_gpu_backend.hpp"

#include <array>
#include <vector>

#include "model/common/model_error.hpp"

namespace cadmate::gpu {
namespace {

// The plan as Qwen3Gpu steps and row inputs; the vectors own what the spans point to.
struct Steps {
    std::vector<model::LmStep> steps;
    std::vector<std::array<int, 3>> pos;
    std::vector<int> embed_steps;
    std::vector<float> embeds;
    Qwen3Gpu::RowInputs in;
};

Steps to_steps(const model::VlRowPlan& plan, int hidden) {
    Steps s;
    const std::size_t H = static_cast<std::size_t>(hidden);
    for (std::size_t i = 0; i < plan.rows.size(); ++i) {
        const model::VlRowPlan::Row& r = plan.rows[i];
        s.steps.push_back({r.seq, r.token});
        s.pos.push_back(r.pos);
        if (r.embed) {
            s.embed_steps.push_back(static_cast<int>(i));
            s.embeds.insert(s.embeds.end(), r.embed, r.embed + H);
        }
    }
    // Qwen3Gpu adds DeepStack to the embedding rows: in Qwen3-VL they are the same rows.
    if (plan.deepstack_levels > 0 && plan.deepstack_rows != s.embed_steps)
        throw model::ModelError("CUDA Qwen3-VL: DeepStack rows differ from the image rows");
    s.in.pos = s.pos;
    s.in.embed_steps = s.embed_steps;
    s.in.embeds = s.embeds.empty() ? nullptr : s.embeds.data();
    s.in.deepstack_layers = plan.deepstack_levels;
    s.in.deepstack = plan.deepstack.empty() ? nullptr : plan.deepstack.data();
    return s;
}

}  // namespace

std::vector<float> Qwen3GpuVlBackend::forward(const model::VlRowPlan& plan, std::span<const int> out_rows) {
    const Steps s = to_steps(plan, text_.config().hidden_size);
    return text_.forward_rows(s.steps, out_rows, s.in);
}

bool Qwen3GpuVlBackend::forward_pick(const model::VlRowPlan& plan, std::span<const int> out_rows,
                                     const model::SamplingParams& p, std::span<const double> uniforms,
                                     std::vector<model::SampledToken>* picked) {
    const Steps s = to_steps(plan, text_.config().hidden_size);
    return text_.forward_pick_rows(s.steps, out_rows, p, uniforms, picked, s.in);
}

}  // namespace cadmate::gpu
