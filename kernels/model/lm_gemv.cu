// Skinny GEMM of decode steps: Y[r, o] = sum_i X[r, i] W[o, i] + beta Y[r, o] for r < R <= 8.
// Shapes: W [out, in] row-major (as HF stores a Linear) of T = bf16 or fp32, X [R, in] of T,
// Y [R, out] fp32; fp32 accumulation. CPU twin: model/qwen3/kernels.hpp linear().
//
// Why a kernel of our own: at R <= 8 rows the product is a stream of the weights (each read
// once, used R times) and the time is HBM bandwidth; cuBLAS's bf16 GEMMs at these shapes left
// about half of it unused (bench/RESULTS.md, issue 8). Layout: one warp per output row o, 8
// warps a block; each lane reads 16 bytes of W's row per load (8 bf16 / 4 fp32) with the
// streaming hint (a weight is not reused within a step, so it should not evict activations
// or KV from L2), kUnroll loads in flight before any is used; X (a few KB) comes through the
// read-only cache; lane partial sums meet by shuffles. Rows whose length is not a multiple of
// 16 bytes take the scalar path.
#include <cuda_bf16.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {
namespace {

constexpr int kWarpsPerBlock = 8;
constexpr int kUnroll = 4;

// Sum over the 16 bytes w and x (8 bf16 or 4 fp32 each), fp32.
__device__ __forceinline__ float dot16(const uint4& w, const uint4& x, const __nv_bfloat16*) {
    const __nv_bfloat162* wp = reinterpret_cast<const __nv_bfloat162*>(&w);
    const __nv_bfloat162* xp = reinterpret_cast<const __nv_bfloat162*>(&x);
    float s = 0.f;
#pragma unroll
    for (int j = 0; j < 4; ++j) {
        const float2 a = __bfloat1622float2(wp[j]), b = __bfloat1622float2(xp[j]);
        s = fmaf(a.x, b.x, s);
        s = fmaf(a.y, b.y, s);
    }
    return s;
}
__device__ __forceinline__ float dot16(const uint4& w, const uint4& x, const float*) {
    const float* a = reinterpret_cast<const float*>(&w);
    const float* b = reinterpret_cast<const float*>(&x);
    float s = 0.f;
#pragma unroll
    for (int j = 0; j < 4; ++j) s = fmaf(a[j], b[j], s);
    return s;
}

// acc[r] = this lane's share of sum_i X[r, i] wrow[i] (the warp's lanes sum them).
template <class T, int R, bool VEC>
__device__ __forceinline__ void row_dot(const T* __restrict__ wrow, const T* __restrict__ X, int in, int lane,
                                        float (&acc)[R]) {
#pragma unroll
    for (int r = 0; r < R; ++r) acc[r] = 0.f;
    int done = 0;
    if constexpr (VEC) {
        constexpr int V = 16 / sizeof(T);
        const int nvec = in / V;
        const uint4* w4 = reinterpret_cast<const uint4*>(wrow);
        for (int c = lane; c < nvec; c += 32 * kUnroll) {
            uint4 w[kUnroll];
#pragma unroll
            for (int u = 0; u < kUnroll; ++u)
                if (c + 32 * u < nvec) w[u] = __ldcs(w4 + c + 32 * u);
#pragma unroll
            for (int u = 0; u < kUnroll; ++u) {
                const int idx = c + 32 * u;
                if (idx >= nvec) break;
#pragma unroll
                for (int r = 0; r < R; ++r) {
                    const uint4 x = __ldg(reinterpret_cast<const uint4*>(X + static_cast<std::size_t>(r) * in) + idx);
                    acc[r] += dot16(w[u], x, static_cast<const T*>(nullptr));
                }
            }
        }
        done = nvec * V;
    }
    for (int i = done + lane; i < in; i += 32) {
        const float w = to_f32(wrow[i]);
#pragma unroll
        for (int r = 0; r < R; ++r) acc[r] = fmaf(w, to_f32(X[static_cast<std::size_t>(r) * in + i]), acc[r]);
    }
#pragma unroll
    for (int r = 0; r < R; ++r)
#pragma unroll
        for (int off = 16; off > 0; off >>= 1) acc[r] += __shfl_xor_sync(0xffffffffu, acc[r], off);
}

template <class T, int R, bool VEC>
__global__ void __launch_bounds__(kWarpsPerBlock * 32)
    gemv_kernel(const T* __restrict__ W, const T* __restrict__ X, int out, int in, float beta, float* __restrict__ Y) {
    const int lane = threadIdx.x & 31;
    const int o = blockIdx.x * kWarpsPerBlock + (threadIdx.x >> 5);
    if (o >= out) return;
    float acc[R];
    row_dot<T, R, VEC>(W + static_cast<std::size_t>(o) * in, X, in, lane, acc);
    if (lane == 0)
#pragma unroll
        for (int r = 0; r < R; ++r) {
            float* y = Y + static_cast<std::size_t>(r) * out + o;
            *y = beta != 0.f ? acc[r] + beta * *y : acc[r];
        }
}

// act[r, i] = T(silu(g) u) for g = X[r] . W[i], u = X[r] . W[I + i]: the gate|up product and
// SwiGLU in one pass (a warp per i, both weight rows), the same arithmetic as lm_gemv then
// lm_swiglu (lm_elementwise.cu), without the fp32 [rows, 2I] round trip and one launch.
template <class T, int R, bool VEC>
__global__ void __launch_bounds__(kWarpsPerBlock * 32)
    gemv_swiglu_kernel(const T* __restrict__ W, const T* __restrict__ X, int I, int in, T* __restrict__ act) {
    const int lane = threadIdx.x & 31;
    const int i = blockIdx.x * kWarpsPerBlock + (threadIdx.x >> 5);
    if (i >= I) return;
    float g[R], u[R];
    row_dot<T, R, VEC>(W + static_cast<std::size_t>(i) * in, X, in, lane, g);
    row_dot<T, R, VEC>(W + (static_cast<std::size_t>(I) + i) * in, X, in, lane, u);
    if (lane == 0)
#pragma unroll
        for (int r = 0; r < R; ++r)
            act[static_cast<std::size_t>(r) * I + i] = from_f32<T>(silu_mul(g[r], u[r]));
}

template <class T>
bool vector_path(const void* W, const void* X, int in) {
    return (static_cast<std::size_t>(in) * sizeof(T)) % 16 == 0 && reinterpret_cast<std::uintptr_t>(W) % 16 == 0 &&
           reinterpret_cast<std::uintptr_t>(X) % 16 == 0;
}

template <class T, int R>
void launch(const void* W, const void* X, int out, int in, float beta, float* Y, cudaStream_t s) {
    const unsigned blocks = static_cast<unsigned>((out + kWarpsPerBlock - 1) / kWarpsPerBlock);
    const bool vec = vector_path<T>(W, X, in);
    if (vec)
        gemv_kernel<T, R, true><<<blocks, kWarpsPerBlock * 32, 0, s>>>(static_cast<const T*>(W), static_cast<const T*>(X),
                                                                       out, in, beta, Y);
    else
        gemv_kernel<T, R, false><<<blocks, kWarpsPerBlock * 32, 0, s>>>(static_cast<const T*>(W),
                                                                        static_cast<const T*>(X), out, in, beta, Y);
    CADMATE_CUDA_CHECK_LAUNCH("gemv_kernel");
}

template <class T, int R>
void launch_swiglu(const void* W, const void* X, int I, int in, void* act, cudaStream_t s) {
    const unsigned blocks = static_cast<unsigned>((I + kWarpsPerBlock - 1) / kWarpsPerBlock);
    if (vector_path<T>(W, X, in))
        gemv_swiglu_kernel<T, R, true><<<blocks, kWarpsPerBlock * 32, 0, s>>>(
            static_cast<const T*>(W), static_cast<const T*>(X), I, in, static_cast<T*>(act));
    else
        gemv_swiglu_kernel<T, R, false><<<blocks, kWarpsPerBlock * 32, 0, s>>>(
            static_cast<const T*>(W), static_cast<const T*>(X), I, in, static_cast<T*>(act));
    CADMATE_CUDA_CHECK_LAUNCH("gemv_swiglu_kernel");
}

}  // namespace

void lm_gemv_swiglu(const void* W, const void* X, LmType t, int rows, int I, int in, void* act, void* stream) {
    if (rows == 0 || I == 0) return;
    if (rows < 0 || rows > kLmGemvMaxRows || I < 0 || in < 0)
        throw std::runtime_error("lm_gemv_swiglu: rows must be in [1, " + std::to_string(kLmGemvMaxRows) + "], got " +
                                 std::to_string(rows));
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    CADMATE_LM_DISPATCH(t, {
        switch (rows) {
            case 1: launch_swiglu<T, 1>(W, X, I, in, act, s); break;
            case 2: launch_swiglu<T, 2>(W, X, I, in, act, s); break;
            case 3: launch_swiglu<T, 3>(W, X, I, in, act, s); break;
            case 4: launch_swiglu<T, 4>(W, X, I, in, act, s); break;
            case 5: launch_swiglu<T, 5>(W, X, I, in, act, s); break;
            case 6: launch_swiglu<T, 6>(W, X, I, in, act, s); break;
            case 7: launch_swiglu<T, 7>(W, X, I, in, act, s); break;
            default: launch_swiglu<T, 8>(W, X, I, in, act, s); break;
        }
    });
}

void lm_gemv(const void* W, const void* X, LmType t, int rows, int out, int in, float beta, float* Y, void* stream) {
    if (rows == 0 || out == 0) return;
    if (rows < 0 || rows > kLmGemvMaxRows || out < 0 || in < 0)
        throw std::runtime_error("lm_gemv: rows must be in [1, " + std::to_string(kLmGemvMaxRows) + "], got " +
                                 std::to_string(rows));
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    CADMATE_LM_DISPATCH(t, {
        switch (rows) {
            case 1: launch<T, 1>(W, X, out, in, beta, Y, s); break;
            case 2: launch<T, 2>(W, X, out, in, beta, Y, s); break;
            case 3: launch<T, 3>(W, X, out, in, beta, Y, s); break;
            case 4: launch<T, 4>(W, X, out, in, beta, Y, s); break;
            case 5: launch<T, 5>(W, X, out, in, beta, Y, s); break;
            case 6: launch<T, 6>(W, X, out, in, beta, Y, s); break;
            case 7: launch<T, 7>(W, X, out, in, beta, Y, s); break;
            default: launch<T, 8>(W, X, out, in, beta, Y, s); break;
        }
    });
}

}  // namespace cadmate::gpu
