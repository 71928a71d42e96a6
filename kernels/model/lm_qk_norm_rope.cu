// Qwen3's per-head q/k RMSNorm + NeoX RoPE, fused with the KV-cache write.
//
// Grid (rows, NH + NKV), one block per (row, head) with D threads rounded up to a warp:
// heads [0, NH) are query heads (normed with qn, rotated, written to q [rows, NH D] fp32);
// heads [NH, NH + NKV) are key heads (normed with kn, rotated, written to k_cache[slot[r]])
// whose value head is copied to v_cache[slot[r]] unchanged. The caches are [slots][NKV D] in
// the storage type T. RoPE as transformers' rotate_half: x_i cos - x_{i+D/2} sin for the first
// half, x_i cos + x_{i-D/2} sin for the second, angle = float(p) * inv_freq[j], j = i mod D/2,
// p = pos[r * pos_stride + axis[j]] (Qwen3-VL's interleaved MRoPE: axis[j] picks the t, h or
// w position of frequency j) or pos[r * pos_stride] without an axis table (plain RoPE).
#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {
namespace {

template <class T>
__global__ void qk_norm_rope_kernel(const float* __restrict__ qkv, const float* __restrict__ bias, int NH, int NKV, int D,
                                    const float* __restrict__ qn, const float* __restrict__ kn, float eps,
                                    const int* __restrict__ pos, int pos_stride, const int* __restrict__ axis,
                                    const float* __restrict__ inv_freq,
                                    const int* __restrict__ slot, T* __restrict__ k_cache, T* __restrict__ v_cache,
                                    float* __restrict__ q) {
    extern __shared__ float xs[];  // D normed values
    __shared__ float scratch[32];
    const int r = blockIdx.x, h = blockIdx.y, i = threadIdx.x;
    const bool is_q = h < NH;
    const std::size_t width = static_cast<std::size_t>(NH + 2 * NKV) * D;
    const std::size_t col = static_cast<std::size_t>(h) * D + i;  // q heads then k heads
    float x = 0.f;
    if (i < D) {
        x = qkv[r * width + col];
        if (bias) x += bias[col];
    }
    const float ss = block_sum_f32(x * x, scratch);
    const float inv = 1.0f / sqrtf(ss / static_cast<float>(D) + eps);
    if (i < D) xs[i] = (is_q ? qn : kn)[i] * (x * inv);
    __syncthreads();
    if (i >= D) return;
    const int half = D / 2, j = i < half ? i : i - half;
    const int p = pos[static_cast<std::size_t>(r) * pos_stride + (axis ? axis[j] : 0)];
    const float a = static_cast<float>(p) * inv_freq[j];
    const float c = cosf(a), s = sinf(a);
    const float y = i < half ? xs[i] * c - xs[i + half] * s : xs[i] * c + xs[i - half] * s;
    if (is_q) {
        q[static_cast<std::size_t>(r) * NH * D + col] = y;
        return;
    }
    const int kvh = h - NH;
    const std::size_t dst = static_cast<std::size_t>(slot[r]) * NKV * D + static_cast<std::size_t>(kvh) * D + i;
    k_cache[dst] = from_f32<T>(y);
    float v = qkv[r * width + static_cast<std::size_t>(NH + NKV + kvh) * D + i];
    if (bias) v += bias[static_cast<std::size_t>(NH + NKV + kvh) * D + i];
    v_cache[dst] = from_f32<T>(v);
}

}  // namespace

void lm_qk_norm_rope(const float* qkv, const float* bias, int rows, int NH, int NKV, int D, const float* qn,
                     const float* kn, float eps, const int* pos, int pos_stride, const int* axis, const float* inv_freq,
                     const int* slot, void* k_cache, void* v_cache, LmType t, float* q, void* stream) {
    if (rows == 0) return;
    const int threads = (D + 31) / 32 * 32;
    const dim3 grid(static_cast<unsigned>(rows), static_cast<unsigned>(NH + NKV));
    const std::size_t shm = static_cast<std::size_t>(D) * sizeof(float);
    CADMATE_LM_DISPATCH(t, qk_norm_rope_kernel<T><<<grid, threads, shm, static_cast<cudaStream_t>(stream)>>>(
                               qkv, bias, NH, NKV, D, qn, kn, eps, pos, pos_stride, axis, inv_freq, slot, static_cast<T*>(k_cache),
                               static_cast<T*>(v_cache), q));
    CADMATE_CUDA_CHECK_LAUNCH("qk_norm_rope_kernel");
}

}  // namespace cadmate::gpu
