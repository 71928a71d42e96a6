// Row-wise and element-wise kernels of the Qwen3-VL vision encoder (shapes in
// vision_kernels.hpp): LayerNorm with bias [rows, n] -> T, bias + GELU (tanh or erf) on a
// GEMM's fp32 output [rows, n] -> T, bias + residual add [rows, n] fp32, the patch bias +
// interpolated position add [rows, H] fp32, bias + 2-D rotary on the fused qkv [rows, 3 NH D]
// fp32 -> T, and the host-side rotary tables. One block per row for the row kernels,
// grid-stride loops for the element-wise ones. The attention is in vision_attention.cu.
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/common/launch_shape.cuh"
#include "kernels/model/lm_type.cuh"
#include "kernels/vision/vision_kernels.hpp"

namespace cadmate::gpu {
namespace {

constexpr int kRowThreads = 256;

template <class T>
__global__ void layer_norm_kernel(const float* __restrict__ x, int n, const float* __restrict__ w,
                                  const float* __restrict__ b, float eps, T* __restrict__ y) {
    __shared__ float scratch[32];
    const std::size_t r = blockIdx.x;
    const float* xr = x + r * n;
    float s = 0.f;
    for (int i = threadIdx.x; i < n; i += blockDim.x) s += xr[i];
    const float mean = block_sum_f32(s, scratch) / static_cast<float>(n);
    float v = 0.f;
    for (int i = threadIdx.x; i < n; i += blockDim.x) {
        const float d = xr[i] - mean;
        v += d * d;
    }
    const float rstd = 1.0f / sqrtf(block_sum_f32(v, scratch) / static_cast<float>(n) + eps);
    for (int i = threadIdx.x; i < n; i += blockDim.x) y[r * n + i] = from_f32<T>((xr[i] - mean) * rstd * w[i] + b[i]);
}

template <class T, bool kErf>
__global__ void bias_gelu_kernel(const float* __restrict__ y, const float* __restrict__ b, std::size_t total, int n,
                                 T* __restrict__ out) {
    // The CPU's constants and evaluation order (model/vision/vision_kernels.cpp).
    const float beta = 0.7978845608028654f, kappa = 0.044715f, inv_sqrt2 = 0.7071067811865476f;
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < total; k += std::size_t(gridDim.x) * blockDim.x) {
        const float v = y[k] + b[k % n];
        float g;
        if constexpr (kErf) g = 0.5f * v * (1.0f + erff(v * inv_sqrt2));
        else g = 0.5f * v * (1.0f + tanhf(beta * (v + kappa * v * v * v)));
        out[k] = from_f32<T>(g);
    }
}

__global__ void bias_residual_kernel(float* __restrict__ x, const float* __restrict__ y, const float* __restrict__ b,
                                     std::size_t total, int n) {
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < total; k += std::size_t(gridDim.x) * blockDim.x)
        x[k] += y[k] + b[k % n];
}

__global__ void add_bias_pos_kernel(float* __restrict__ x, const float* __restrict__ b, const float* __restrict__ table,
                                    const int* __restrict__ tap_row, const float* __restrict__ tap_w, int H) {
    const std::size_t r = blockIdx.x;
    const int r0 = tap_row[4 * r], r1 = tap_row[4 * r + 1], r2 = tap_row[4 * r + 2], r3 = tap_row[4 * r + 3];
    const float w0 = tap_w[4 * r], w1 = tap_w[4 * r + 1], w2 = tap_w[4 * r + 2], w3 = tap_w[4 * r + 3];
    float* xr = x + r * H;
    for (int j = threadIdx.x; j < H; j += blockDim.x) {
        float p = 0.f;
        p += table[std::size_t(r0) * H + j] * w0;
        p += table[std::size_t(r1) * H + j] * w1;
        p += table[std::size_t(r2) * H + j] * w2;
        p += table[std::size_t(r3) * H + j] * w3;
        xr[j] = (xr[j] + b[j]) + p;
    }
}

template <class T>
__global__ void bias_rope_kernel(const float* __restrict__ qkv, const float* __restrict__ bias, int NH, int D,
                                 const int* __restrict__ coords, const float* __restrict__ cos_tab,
                                 const float* __restrict__ sin_tab, T* __restrict__ out) {
    const std::size_t r = blockIdx.x;
    const int H = NH * D, W = 3 * H, half = D / 2, quarter = D / 4;
    const float* src = qkv + r * W;
    T* dst = out + r * W;
    const int row = coords[2 * r], col = coords[2 * r + 1];
    for (int k = threadIdx.x; k < W; k += blockDim.x) {
        float v;
        if (k < 2 * H) {  // a q or k head: element i of the head at `base`
            const int i = k % D, base = k - i;
            const int j = i < half ? i : i - half;  // the pair (j, j + half) this element belongs to
            const int pos = j < quarter ? row : col, f = j % quarter;
            const float cs = cos_tab[std::size_t(pos) * quarter + f], sn = sin_tab[std::size_t(pos) * quarter + f];
            const float x1 = src[base + j] + bias[base + j], x2 = src[base + j + half] + bias[base + j + half];
            v = i < half ? x1 * cs - x2 * sn : x2 * cs + x1 * sn;
        } else {
            v = src[k] + bias[k];
        }
        dst[k] = from_f32<T>(v);
    }
}

void check_rows(int rows, int n, const char* what) {
    if (rows < 0 || n <= 0)
        throw std::runtime_error(std::string(what) + ": bad shape " + std::to_string(rows) + " x " + std::to_string(n));
}

}  // namespace

void vision_layer_norm(const float* x, int rows, int n, const float* w, const float* b, float eps, void* y, LmType t,
                       void* stream) {
    check_rows(rows, n, "vision_layer_norm");
    if (rows == 0) return;
    CADMATE_LM_DISPATCH(t, layer_norm_kernel<T><<<rows, kRowThreads, 0, as_stream(stream)>>>(x, n, w, b, eps, static_cast<T*>(y)));
    CADMATE_CUDA_CHECK_LAUNCH("layer_norm_kernel");
}

void vision_bias_gelu(const float* y, const float* b, int rows, int n, VisionGelu kind, void* out, LmType t,
                      void* stream) {
    check_rows(rows, n, "vision_bias_gelu");
    const std::size_t total = static_cast<std::size_t>(rows) * n;
    if (total == 0) return;
    const unsigned g = grid_for(total, 256);
    if (kind == VisionGelu::erf)
        CADMATE_LM_DISPATCH(t, bias_gelu_kernel<T, true><<<g, 256, 0, as_stream(stream)>>>(y, b, total, n, static_cast<T*>(out)));
    else
        CADMATE_LM_DISPATCH(t, bias_gelu_kernel<T, false><<<g, 256, 0, as_stream(stream)>>>(y, b, total, n, static_cast<T*>(out)));
    CADMATE_CUDA_CHECK_LAUNCH("bias_gelu_kernel");
}

void vision_bias_residual(float* x, const float* y, const float* b, int rows, int n, void* stream) {
    check_rows(rows, n, "vision_bias_residual");
    const std::size_t total = static_cast<std::size_t>(rows) * n;
    if (total == 0) return;
    bias_residual_kernel<<<grid_for(total, 256), 256, 0, as_stream(stream)>>>(x, y, b, total, n);
    CADMATE_CUDA_CHECK_LAUNCH("bias_residual_kernel");
}

void vision_add_bias_pos(float* x, const float* b, const float* table, const int* tap_row, const float* tap_w, int rows,
                         int H, void* stream) {
    check_rows(rows, H, "vision_add_bias_pos");
    if (rows == 0) return;
    add_bias_pos_kernel<<<rows, kRowThreads, 0, as_stream(stream)>>>(x, b, table, tap_row, tap_w, H);
    CADMATE_CUDA_CHECK_LAUNCH("add_bias_pos_kernel");
}

VisionRopeTables vision_rope_tables(int positions, const std::vector<float>& inv_freq) {
    VisionRopeTables t;
    t.positions = positions;
    t.quarter = static_cast<int>(inv_freq.size());
    t.cos.resize(static_cast<std::size_t>(positions) * inv_freq.size());
    t.sin.resize(t.cos.size());
    for (int p = 0; p < positions; ++p)
        for (std::size_t f = 0; f < inv_freq.size(); ++f) {
            const float a = static_cast<float>(p) * inv_freq[f];  // as vision_rope: fp32 angle, fp32 cos/sin
            t.cos[static_cast<std::size_t>(p) * inv_freq.size() + f] = std::cos(a);
            t.sin[static_cast<std::size_t>(p) * inv_freq.size() + f] = std::sin(a);
        }
    return t;
}

void vision_bias_rope(const float* qkv, const float* bias, int rows, int NH, int D, const int* coords,
                      const float* cos_tab, const float* sin_tab, void* out, LmType t, void* stream) {
    if (rows < 0 || NH <= 0 || D <= 0 || D % 4 != 0)
        throw std::runtime_error("vision_bias_rope: bad shape (rows " + std::to_string(rows) + ", heads " +
                                 std::to_string(NH) + ", head_dim " + std::to_string(D) + " must be a multiple of 4)");
    if (rows == 0) return;
    CADMATE_LM_DISPATCH(t, bias_rope_kernel<T><<<rows, kRowThreads, 0, as_stream(stream)>>>(
                               qkv, bias, NH, D, coords, cos_tab, sin_tab, static_cast<T*>(out)));
    CADMATE_CUDA_CHECK_LAUNCH("bias_rope_kernel");
}

}  // namespace cadmate::gpu
