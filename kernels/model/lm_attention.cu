// Causal grouped-query attention over a paged KV cache (decode and prefill rows alike).
//
// Grid (rows, NKV, splits), 4 warps a block. Block (r, kvh, s) serves the G = NH / NKV query
// heads of key/value head kvh for row r over positions [s * split_len, (s + 1) * split_len)
// of [0, len[r]) (split_len = len when splits = 1). Lane l holds the EPL contiguous elements
// [l EPL, l EPL + EPL) of each head (D <= 32 EPL), so a key or value row is one coalesced
// vector load per lane. Warp w walks groups of U positions (w U, w U + 4 U, ...): the U keys
// and values are loaded before any is used, U loads in flight per lane instead of one (a
// one-row decode is a chain of dependent loads otherwise). Each key is read once for all G
// heads (the GQA saving); scores q.k / sqrt(D) in fp32 and an online softmax per head; the
// four warps' partials merge through shared memory: acc = sum_w acc_w e^(m_w - M), l likewise.
// With one split the block writes out = acc / l; with several it writes (m, l, acc) to `work`
// and a second kernel merges the splits the same way. Splits exist because a decode step of a
// few rows has only rows x NKV blocks: one row of Qwen3-8B is 8 blocks on a 132-SM GPU.
// Position p of row r lives in slot pages[page_off[r] + p / page_size] * page_size + p % page_size.
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/lm_kv_load.cuh"
#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {
namespace {

constexpr int kWarps = 4;
constexpr int kUnroll = 4;

template <class T, int G, int EPL, bool VEC>
__global__ void __launch_bounds__(kWarps * 32) attention_kernel(
    const float* __restrict__ q, const T* __restrict__ k_cache, const T* __restrict__ v_cache,
    const int* __restrict__ pages, const int* __restrict__ page_off, const int* __restrict__ len, int page_size,
    int NH, int NKV, int D, int split_len, T* __restrict__ out, float* __restrict__ work) {
    extern __shared__ float sm[];  // m [kWarps][G], l [kWarps][G], acc [kWarps][G][D]
    float* sm_m = sm;
    float* sm_l = sm + kWarps * G;
    float* sm_acc = sm + 2 * kWarps * G;
    const int r = blockIdx.x, kvh = blockIdx.y, split = blockIdx.z, splits = gridDim.z;
    const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
    const float scale = 1.0f / sqrtf(static_cast<float>(D));
    const std::size_t kv_stride = static_cast<std::size_t>(NKV) * D;

    float qr[G][EPL], acc[G][EPL], m[G], l[G];
#pragma unroll
    for (int g = 0; g < G; ++g) {
        m[g] = -INFINITY;
        l[g] = 0.f;
#pragma unroll
        for (int j = 0; j < EPL; ++j) {
            const int d = lane * EPL + j;
            qr[g][j] = d < D ? q[static_cast<std::size_t>(r) * NH * D + static_cast<std::size_t>(kvh * G + g) * D + d] : 0.f;
            acc[g][j] = 0.f;
        }
    }
    const int n = len[r];
    const int p_begin = splits == 1 ? 0 : split * split_len;
    const int p_end = splits == 1 ? n : min(n, p_begin + split_len);
    const int* row_pages = pages + page_off[r];
    for (int p0 = p_begin + warp * kUnroll; p0 < p_end; p0 += kWarps * kUnroll) {
        float kr[kUnroll][EPL], vr[kUnroll][EPL];
#pragma unroll
        for (int u = 0; u < kUnroll; ++u) {
            const int p = p0 + u;
            if (p < p_end) {
                const std::size_t slot = static_cast<std::size_t>(row_pages[p / page_size]) * page_size + p % page_size;
                const std::size_t base = slot * kv_stride + static_cast<std::size_t>(kvh) * D;
                load_slice<T, EPL, VEC>(k_cache + base, lane, D, kr[u]);
                load_slice<T, EPL, VEC>(v_cache + base, lane, D, vr[u]);
            }
        }
#pragma unroll
        for (int u = 0; u < kUnroll; ++u) {
            if (p0 + u >= p_end) break;
#pragma unroll
            for (int g = 0; g < G; ++g) {
                float dot = 0.f;
#pragma unroll
                for (int j = 0; j < EPL; ++j) dot += qr[g][j] * kr[u][j];
#pragma unroll
                for (int o = 16; o > 0; o >>= 1) dot += __shfl_xor_sync(0xffffffffu, dot, o);
                const float s = dot * scale;
                const float m_new = fmaxf(m[g], s);
                const float corr = expf(m[g] - m_new), e = expf(s - m_new);
                l[g] = l[g] * corr + e;
#pragma unroll
                for (int j = 0; j < EPL; ++j) acc[g][j] = acc[g][j] * corr + e * vr[u][j];
                m[g] = m_new;
            }
        }
    }
#pragma unroll
    for (int g = 0; g < G; ++g) {
        if (lane == 0) {
            sm_m[warp * G + g] = m[g];
            sm_l[warp * G + g] = l[g];
        }
#pragma unroll
        for (int j = 0; j < EPL; ++j) {
            const int d = lane * EPL + j;
            if (d < D) sm_acc[(static_cast<std::size_t>(warp) * G + g) * D + d] = acc[g][j];
        }
    }
    __syncthreads();
    for (int idx = threadIdx.x; idx < G * D; idx += kWarps * 32) {
        const int g = idx / D, d = idx % D;
        float M = -INFINITY;
        for (int w = 0; w < kWarps; ++w) M = fmaxf(M, sm_m[w * G + g]);
        float L = 0.f, O = 0.f;
        for (int w = 0; w < kWarps; ++w) {
            if (sm_l[w * G + g] == 0.f) continue;  // a warp that saw no position
            const float f = expf(sm_m[w * G + g] - M);
            L += sm_l[w * G + g] * f;
            O += sm_acc[(static_cast<std::size_t>(w) * G + g) * D + d] * f;
        }
        const int h = kvh * G + g;
        if (splits == 1) {
            out[static_cast<std::size_t>(r) * NH * D + static_cast<std::size_t>(h) * D + d] = from_f32<T>(O / L);
        } else {
            // work [rows][NH][splits][D + 2]: acc..., m, l (l = 0: the split saw no position).
            float* wp = work + ((static_cast<std::size_t>(r) * NH + h) * splits + split) * (D + 2);
            wp[d] = O;
            if (d == 0) {
                wp[D] = M;
                wp[D + 1] = L;
            }
        }
    }
}

// Grid (rows, NH), D threads (rounded to a warp): out = sum_s acc_s e^(m_s - M) / sum_s l_s e^(m_s - M).
template <class T>
__global__ void merge_splits_kernel(const float* __restrict__ work, int NH, int D, int splits, T* __restrict__ out) {
    const int r = blockIdx.x, h = blockIdx.y, d = threadIdx.x;
    if (d >= D) return;
    const float* wp = work + (static_cast<std::size_t>(r) * NH + h) * splits * (D + 2);
    float M = -INFINITY;
    for (int s = 0; s < splits; ++s)
        if (wp[s * (D + 2) + D + 1] > 0.f) M = fmaxf(M, wp[s * (D + 2) + D]);
    float L = 0.f, O = 0.f;
    for (int s = 0; s < splits; ++s) {
        const float* ws = wp + static_cast<std::size_t>(s) * (D + 2);
        if (ws[D + 1] == 0.f) continue;
        const float f = expf(ws[D] - M);
        L += ws[D + 1] * f;
        O += ws[d] * f;
    }
    out[static_cast<std::size_t>(r) * NH * D + static_cast<std::size_t>(h) * D + d] = from_f32<T>(O / L);
}

template <class T, int G, int EPL>
void launch(const float* q, const void* k, const void* v, const int* pages, const int* page_off, const int* len,
            int page_size, int rows, int NH, int NKV, int D, const LmAttentionSplit& split, void* out, cudaStream_t s) {
    const std::size_t shm = (2 * kWarps * G + static_cast<std::size_t>(kWarps) * G * D) * sizeof(float);
    const bool vec = D % EPL == 0;
    auto kernel = vec ? attention_kernel<T, G, EPL, true> : attention_kernel<T, G, EPL, false>;
    if (shm > 48 * 1024)
        CADMATE_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(shm)));
    const int splits = split.splits > 1 ? split.splits : 1;
    const dim3 grid(static_cast<unsigned>(rows), static_cast<unsigned>(NKV), static_cast<unsigned>(splits));
    kernel<<<grid, kWarps * 32, shm, s>>>(q, static_cast<const T*>(k), static_cast<const T*>(v), pages, page_off, len,
                                         page_size, NH, NKV, D, split.split_len, static_cast<T*>(out), split.work);
    CADMATE_CUDA_CHECK_LAUNCH("attention_kernel");
    if (splits > 1) {
        const dim3 mgrid(static_cast<unsigned>(rows), static_cast<unsigned>(NH));
        merge_splits_kernel<T><<<mgrid, (D + 31) / 32 * 32, 0, s>>>(split.work, NH, D, splits, static_cast<T*>(out));
        CADMATE_CUDA_CHECK_LAUNCH("merge_splits_kernel");
    }
}

template <class T, int G>
void by_epl(int epl, const float* q, const void* k, const void* v, const int* pages, const int* page_off, const int* len,
            int page_size, int rows, int NH, int NKV, int D, const LmAttentionSplit& sp, void* out, cudaStream_t s) {
    switch (epl) {
        case 1: return launch<T, G, 1>(q, k, v, pages, page_off, len, page_size, rows, NH, NKV, D, sp, out, s);
        case 2: return launch<T, G, 2>(q, k, v, pages, page_off, len, page_size, rows, NH, NKV, D, sp, out, s);
        case 4: return launch<T, G, 4>(q, k, v, pages, page_off, len, page_size, rows, NH, NKV, D, sp, out, s);
        case 8: return launch<T, G, 8>(q, k, v, pages, page_off, len, page_size, rows, NH, NKV, D, sp, out, s);
    }
}

}  // namespace

LmAttentionSplit lm_attention_split(int rows, int NKV, int max_len, int sm_count, float* work, std::size_t work_floats,
                                    int NH, int D) {
    LmAttentionSplit sp;
    // Enough blocks for two per SM; below that, cut each row's positions into chunks of
    // kLmAttentionSplitChunk = 16 (the 4 warps x 4 unrolled positions: each warp one round of
    // loads, since a decode step's attention is a chain of memory latencies, not bandwidth),
    // their count a power of two so one captured graph serves a range of lengths; when the
    // workspace holds fewer splits, the chunks double instead.
    const long blocks = static_cast<long>(rows) * NKV;
    if (rows <= 0 || blocks >= 2L * sm_count || max_len <= kLmAttentionSplitChunk || work == nullptr) return sp;
    const std::size_t per_split = lm_attention_work_floats(rows, NH, D, 1);
    const std::size_t max_splits = per_split ? work_floats / per_split : 0;
    if (max_splits < 2) return sp;
    int splits = 1, split_len = kLmAttentionSplitChunk;
    while (static_cast<long>(splits) * split_len < max_len) splits *= 2;
    while (static_cast<std::size_t>(splits) > max_splits) {
        splits /= 2;
        split_len *= 2;
    }
    if (splits < 2) return sp;
    sp.splits = splits;
    sp.split_len = split_len;
    sp.work = work;
    return sp;
}

std::size_t lm_attention_work_floats(int rows, int NH, int D, int splits) {
    return static_cast<std::size_t>(rows) * NH * splits * (D + 2);
}

void lm_attention(const float* q, const void* k_cache, const void* v_cache, LmType t, const int* pages,
                  const int* page_off, const int* len, int page_size, int rows, int NH, int NKV, int D, void* out,
                  void* stream, const LmAttentionSplit& split) {
    if (rows == 0) return;
    const int G = NH / NKV;
    int epl = 1;
    while (32 * epl < D) epl *= 2;
    if (NH % NKV != 0 || epl > 8 || !(G == 1 || G == 2 || G == 4 || G == 8 || G == 16))
        throw std::runtime_error("CUDA attention: unsupported shape (heads " + std::to_string(NH) + ", kv heads " +
                                 std::to_string(NKV) + ", head_dim " + std::to_string(D) +
                                 "): needs NH / NKV in {1, 2, 4, 8, 16} and head_dim <= 256");
    if (split.splits > 1 && (split.work == nullptr || split.split_len <= 0))
        throw std::runtime_error("CUDA attention: a split launch needs a workspace and a split length");
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    CADMATE_LM_DISPATCH(t, {
        switch (G) {
            case 1: by_epl<T, 1>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, rows, NH, NKV, D, split, out, s); break;
            case 2: by_epl<T, 2>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, rows, NH, NKV, D, split, out, s); break;
            case 4: by_epl<T, 4>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, rows, NH, NKV, D, split, out, s); break;
            case 8: by_epl<T, 8>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, rows, NH, NKV, D, split, out, s); break;
            default: by_epl<T, 16>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, rows, NH, NKV, D, split, out, s); break;
        }
    });
}

}  // namespace cadmate::gpu
