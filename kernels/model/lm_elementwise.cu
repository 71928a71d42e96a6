// Row-wise and element-wise kernels of the Qwen3 forward (see lm_kernels.hpp for shapes):
// embedding gather, row overwrite/add (Qwen3-VL's image rows and DeepStack), RMSNorm,
// SwiGLU, bias add, random/constant fills and fp32 -> T
// conversion. One block per row for the row kernels; grid-stride loops elsewhere.
#include <cstdint>

#include "kernels/common/cuda_check.cuh"
#include "kernels/common/launch_shape.cuh"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {
namespace {

constexpr int kRowThreads = 256;

template <class T>
__global__ void embed_kernel(const T* __restrict__ embed, const int* __restrict__ tokens, int H, float* __restrict__ h) {
    const int r = blockIdx.x;
    const T* src = embed + static_cast<std::size_t>(tokens[r]) * H;
    for (int i = threadIdx.x; i < H; i += blockDim.x) h[static_cast<std::size_t>(r) * H + i] = to_f32(src[i]);
}

template <class T>
__global__ void rms_norm_kernel(const float* __restrict__ x, const int* __restrict__ rows_idx, int H,
                                const float* __restrict__ w, float eps, T* __restrict__ y) {
    __shared__ float scratch[32];
    const int r = blockIdx.x;
    const float* xr = x + static_cast<std::size_t>(rows_idx ? rows_idx[r] : r) * H;
    float ss = 0.f;
    for (int i = threadIdx.x; i < H; i += blockDim.x) ss += xr[i] * xr[i];
    ss = block_sum_f32(ss, scratch);
    const float inv = 1.0f / sqrtf(ss / static_cast<float>(H) + eps);
    for (int i = threadIdx.x; i < H; i += blockDim.x)
        y[static_cast<std::size_t>(r) * H + i] = from_f32<T>(w[i] * (xr[i] * inv));
}

template <class T>
__global__ void swiglu_kernel(const float* __restrict__ gu, int rows, int I, T* __restrict__ out) {
    const std::size_t n = static_cast<std::size_t>(rows) * I;
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < n; k += std::size_t(gridDim.x) * blockDim.x) {
        const std::size_t r = k / I, i = k % I;
        const float g = gu[r * 2 * I + i], u = gu[r * 2 * I + I + i];
        out[k] = from_f32<T>(silu_mul(g, u));
    }
}

__global__ void set_rows_kernel(float* __restrict__ h, const int* __restrict__ rows_idx, const float* __restrict__ src,
                                int H, bool add) {
    const int i = blockIdx.x;
    float* dst = h + static_cast<std::size_t>(rows_idx[i]) * H;
    const float* s = src + static_cast<std::size_t>(i) * H;
    for (int k = threadIdx.x; k < H; k += blockDim.x) dst[k] = add ? dst[k] + s[k] : s[k];
}

__global__ void add_bias_kernel(float* __restrict__ h, const float* __restrict__ b, int rows, int H) {
    const std::size_t n = static_cast<std::size_t>(rows) * H;
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < n; k += std::size_t(gridDim.x) * blockDim.x)
        h[k] += b[k % H];
}

__device__ __forceinline__ std::uint64_t mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

template <class T>
__global__ void fill_random_kernel(T* dst, std::size_t n, float scale, std::uint64_t seed) {
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < n; k += std::size_t(gridDim.x) * blockDim.x) {
        const float u = static_cast<float>(mix64(seed * 0x9e3779b97f4a7c15ull + k) >> 40) * (1.0f / 16777216.0f);
        dst[k] = from_f32<T>((2.0f * u - 1.0f) * scale);
    }
}

__global__ void fill_const_kernel(float* dst, std::size_t n, float v) {
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < n; k += std::size_t(gridDim.x) * blockDim.x)
        dst[k] = v;
}

template <class T>
__global__ void convert_kernel(const float* src, T* dst, std::size_t n) {
    for (std::size_t k = blockIdx.x * std::size_t(blockDim.x) + threadIdx.x; k < n; k += std::size_t(gridDim.x) * blockDim.x)
        dst[k] = from_f32<T>(src[k]);
}

}  // namespace

void lm_embed(const void* embed, LmType t, const int* tokens, int rows, int H, float* h, void* stream) {
    if (rows == 0) return;
    CADMATE_LM_DISPATCH(t, embed_kernel<T><<<rows, kRowThreads, 0, as_stream(stream)>>>(static_cast<const T*>(embed), tokens, H, h));
    CADMATE_CUDA_CHECK_LAUNCH("embed_kernel");
}

void lm_rms_norm(const float* x, const int* rows_idx, int rows, int H, const float* w, float eps, void* y, LmType t,
                 void* stream) {
    if (rows == 0) return;
    CADMATE_LM_DISPATCH(t, rms_norm_kernel<T><<<rows, kRowThreads, 0, as_stream(stream)>>>(x, rows_idx, H, w, eps, static_cast<T*>(y)));
    CADMATE_CUDA_CHECK_LAUNCH("rms_norm_kernel");
}

void lm_swiglu(const float* gu, int rows, int I, void* out, LmType t, void* stream) {
    const std::size_t n = static_cast<std::size_t>(rows) * I;
    if (n == 0) return;
    CADMATE_LM_DISPATCH(t, swiglu_kernel<T><<<grid_for(n, 256), 256, 0, as_stream(stream)>>>(gu, rows, I, static_cast<T*>(out)));
    CADMATE_CUDA_CHECK_LAUNCH("swiglu_kernel");
}

void lm_add_bias(float* h, const float* b, int rows, int H, void* stream) {
    const std::size_t n = static_cast<std::size_t>(rows) * H;
    if (n == 0) return;
    add_bias_kernel<<<grid_for(n, 256), 256, 0, as_stream(stream)>>>(h, b, rows, H);
    CADMATE_CUDA_CHECK_LAUNCH("add_bias_kernel");
}

void lm_set_rows(float* h, const int* rows_idx, const float* src, int n, int H, bool add, void* stream) {
    if (n == 0) return;
    set_rows_kernel<<<static_cast<unsigned>(n), kRowThreads, 0, as_stream(stream)>>>(h, rows_idx, src, H, add);
    CADMATE_CUDA_CHECK_LAUNCH("set_rows_kernel");
}

void lm_fill_random(void* dst, LmType t, std::size_t n, float scale, std::uint64_t seed, void* stream) {
    if (n == 0) return;
    CADMATE_LM_DISPATCH(t, fill_random_kernel<T><<<grid_for(n, 256), 256, 0, as_stream(stream)>>>(static_cast<T*>(dst), n, scale, seed));
    CADMATE_CUDA_CHECK_LAUNCH("fill_random_kernel");
}

void lm_fill_const(float* dst, std::size_t n, float value, void* stream) {
    if (n == 0) return;
    fill_const_kernel<<<grid_for(n, 256), 256, 0, as_stream(stream)>>>(dst, n, value);
    CADMATE_CUDA_CHECK_LAUNCH("fill_const_kernel");
}

void lm_convert_from_f32(const float* src_device, void* dst, LmType t, std::size_t n, void* stream) {
    if (n == 0) return;
    CADMATE_LM_DISPATCH(t, convert_kernel<T><<<grid_for(n, 256), 256, 0, as_stream(stream)>>>(src_device, static_cast<T*>(dst), n));
    CADMATE_CUDA_CHECK_LAUNCH("convert_kernel");
}

}  // namespace cadmate::gpu
