// Qwen3VLVisionModel's forward on one CUDA GPU: the twin of Qwen3VLVisionCpu
// (model/vision/vision_encoder_cpu.hpp), same inputs, same VisionOutput. Weights in bf16 (or
// fp32 for golden checks), GEMMs in cuBLAS with fp32 accumulation into fp32 outputs, the
// residual stream, LayerNorm statistics, rotary and softmax in fp32 (kernels in
// vision_kernels.hpp). The position-table taps and the rotary cos/sin come from the CPU code
// of model/vision/vision_positions.hpp and are uploaded per call. See docs/model.md
// ("Vision (CUDA)").
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "kernels/model/lm_kernels.hpp"
#include "model/vision/vision_encoder_cpu.hpp"
#include "model/vision/vision_weights.hpp"

namespace cadmate::gpu {

// The encoder's outputs left on the device (fp32, row-major), for a text model on the same
// GPU to read without a host round trip. The pointers belong to the encoder: valid until its
// next forward / forward_device call or its destruction. The work that wrote them is finished
// when forward_device returns (its stream is synchronized), so any stream may read them.
struct VisionDeviceOutput {
    int out_hidden = 0;
    std::vector<int> tokens_per_image;         // t * h * w / merge^2 each
    const float* embeds = nullptr;             // [tokens][out_hidden], images in order
    std::vector<const float*> deepstack;       // [k] -> [tokens][out_hidden], k in block order
    int tokens() const;
};

class Qwen3VLVisionGpu final : public model::VisionEncoder {
public:
    // ModelError for weights whose sizes do not match their config (the CPU encoder's checks)
    // or a head_dim the attention kernel does not take (a multiple of 4 up to 256);
    // std::runtime_error without a CUDA device.
    explicit Qwen3VLVisionGpu(const model::Qwen3VLVisionWeights& w, LmType dtype = LmType::bf16);
    // Random weights of a config's exact shape (uniform +-0.02, LayerNorms 1 / 0, biases 0):
    // speed measurements.
    static std::unique_ptr<Qwen3VLVisionGpu> random(const model::Qwen3VLVisionConfig& c, LmType dtype,
                                                    std::uint64_t seed);
    ~Qwen3VLVisionGpu();
    Qwen3VLVisionGpu(const Qwen3VLVisionGpu&) = delete;
    Qwen3VLVisionGpu& operator=(const Qwen3VLVisionGpu&) = delete;

    const model::Qwen3VLVisionConfig& config() const;
    LmType dtype() const;

    // As Qwen3VLVisionCpu::forward (same ModelErrors for bad grids or a pixel buffer of the
    // wrong length): pixel_values [sum of t*h*w][patch_dim] fp32, several images concatenated
    // in grid order. The outputs are copied back to the host.
    model::VisionOutput forward(std::span<const float> pixel_values, std::span<const model::GridThw> grids);
    const model::Qwen3VLVisionConfig& vision_config() const override { return config(); }
    model::VisionOutput encode(std::span<const float> pixel_values, std::span<const model::GridThw> grids) override {
        return forward(pixel_values, grids);
    }
    // The same forward, outputs left on the device (see VisionDeviceOutput).
    VisionDeviceOutput forward_device(std::span<const float> pixel_values, std::span<const model::GridThw> grids);

    std::size_t weight_bytes() const;  // bytes of the weights one forward reads
    // GPU time by kind of work, summed over the forwards run while profiling is on (events
    // between kernel groups). other: conversions, LayerNorms, bias/GELU/rotary/residual kernels.
    struct Profile {
        double gemm_ms = 0, attention_ms = 0, other_ms = 0;
        int forwards = 0;
    };
    void set_profiling(bool on);
    Profile profile() const;

    struct Impl;  // opaque (defined in vision_gpu.cu)

private:
    explicit Qwen3VLVisionGpu(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace cadmate::gpu
