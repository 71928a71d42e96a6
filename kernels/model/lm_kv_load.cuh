// Loads of key/value cache rows for the attention kernels (lm_attention.cu,
// lm_attention_shared.cu): a lane's slice of a row as fp32.
#pragma once

#include <cstdint>

#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {

// EPL contiguous values at p (lane's slice of a row of D), as fp32; zeros past D.
template <class T, int EPL, bool VEC>
__device__ __forceinline__ void load_slice(const T* __restrict__ p, int lane, int D, float (&out)[EPL]) {
    const int d0 = lane * EPL;
    if constexpr (VEC) {
        if (d0 < D) {  // D % EPL == 0: the whole slice is in range
            if constexpr (sizeof(T) * EPL == 16) {
                const uint4 u = __ldg(reinterpret_cast<const uint4*>(p + d0));
                const T* t = reinterpret_cast<const T*>(&u);
#pragma unroll
                for (int j = 0; j < EPL; ++j) out[j] = to_f32(t[j]);
            } else if constexpr (sizeof(T) * EPL == 8) {
                const uint2 u = __ldg(reinterpret_cast<const uint2*>(p + d0));
                const T* t = reinterpret_cast<const T*>(&u);
#pragma unroll
                for (int j = 0; j < EPL; ++j) out[j] = to_f32(t[j]);
            } else if constexpr (sizeof(T) * EPL == 4) {
                const unsigned u = __ldg(reinterpret_cast<const unsigned*>(p + d0));
                const T* t = reinterpret_cast<const T*>(&u);
#pragma unroll
                for (int j = 0; j < EPL; ++j) out[j] = to_f32(t[j]);
            } else {
#pragma unroll
                for (int j = 0; j < EPL; ++j) out[j] = to_f32(p[d0 + j]);
            }
            return;
        }
#pragma unroll
        for (int j = 0; j < EPL; ++j) out[j] = 0.f;
    } else {
#pragma unroll
        for (int j = 0; j < EPL; ++j) out[j] = d0 + j < D ? to_f32(p[d0 + j]) : 0.f;
    }
}

// Eight contiguous values at p (16-byte aligned for bf16, 32-byte for fp32) as fp32.
template <class T>
__device__ __forceinline__ void load8(const T* __restrict__ p, float (&out)[8]) {
    if constexpr (sizeof(T) == 2) {
        const uint4 u = __ldg(reinterpret_cast<const uint4*>(p));
        const T* t = reinterpret_cast<const T*>(&u);
#pragma unroll
        for (int j = 0; j < 8; ++j) out[j] = to_f32(t[j]);
    } else {
        const float4 a = __ldg(reinterpret_cast<const float4*>(p)), b = __ldg(reinterpret_cast<const float4*>(p) + 1);
        out[0] = a.x, out[1] = a.y, out[2] = a.z, out[3] = a.w, out[4] = b.x, out[5] = b.y, out[6] = b.z, out[7] = b.w;
    }
}

}  // namespace cadmate::gpu
