// Load/store of the model's storage type (fp32 or bf16) as fp32, for the LM kernels.
#pragma once

#include <cuda_bf16.h>

namespace cadmate::gpu {

template <class T>
__device__ __forceinline__ float to_f32(T v);
template <>
__device__ __forceinline__ float to_f32<float>(float v) { return v; }
template <>
__device__ __forceinline__ float to_f32<__nv_bfloat16>(__nv_bfloat16 v) { return __bfloat162float(v); }

template <class T>
__device__ __forceinline__ T from_f32(float v);
template <>
__device__ __forceinline__ float from_f32<float>(float v) { return v; }
template <>
__device__ __forceinline__ __nv_bfloat16 from_f32<__nv_bfloat16>(float v) { return __float2bfloat16_rn(v); }

// SwiGLU of one gate / up pair: silu(g) u, written once for lm_swiglu and lm_gemv_swiglu
// (which must agree bit for bit).
__device__ __forceinline__ float silu_mul(float g, float u) { return g / (1.0f + expf(-g)) * u; }

// Sum over the block (blockDim.x a multiple of 32, <= 1024); every thread gets the total.
__device__ __forceinline__ float block_sum_f32(float v, float* scratch32) {
    for (int o = 16; o > 0; o >>= 1) v += __shfl_xor_sync(0xffffffffu, v, o);
    const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5, warps = (blockDim.x + 31) >> 5;
    __syncthreads();  // scratch reuse across calls
    if (lane == 0) scratch32[warp] = v;
    __syncthreads();
    float s = 0.f;
    for (int w = 0; w < warps; ++w) s += scratch32[w];
    return s;
}

}  // namespace cadmate::gpu

// Dispatch on the storage type: body uses T.
#define CADMATE_LM_DISPATCH(t, ...)              \
    do {                                         \
        if ((t) == ::cadmate::gpu::LmType::f32) { \
            using T = float;                     \
            __VA_ARGS__;                         \
        } else {                                 \
            using T = __nv_bfloat16;             \
            __VA_ARGS__;                         \
        }                                        \
    } while (0)
