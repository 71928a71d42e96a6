// Causal GQA attention for a batch of rows that share prompt pages (G samples of a prompt),
// reading each block's common prefix ONCE for all its rows (the plan: model/qwen3/
// shared_prefix_plan.hpp). Same result as lm_attention (lm_attention.cu) to fp32 rounding.
//
// Grid (blocks of the plan, NKV), 4 warps a block. A block has 32 query slots, slot s being
// head kvh * G + s % G of the block's row s / G (so 32 / G rows a block); warp w owns slots
// [8w, 8w + 8). The block's queries, times 1/sqrt(D), sit in shared memory (32 x D fp32).
// A warp walks keys in tiles of 32 positions, lane j holding key j of the tile:
//   scores: lane j computes q_s . k_j for its 8 slots (k_j from global memory in registers,
//           the queries read as shared-memory broadcasts): no shuffles in the dot products;
//   softmax: online, per slot, one warp max per tile; lane j's p_sj goes to shared memory;
//   values: lane l holds dims [l EPL, l EPL + EPL) of the 8 slots' accumulators and adds
//           p_sj v_j[l EPL ..] over the tile's keys (v_j a coalesced row load, kVUnroll in flight).
// Each warp first walks the block's shared prefix [0, prefix) with all its slots (the four
// warps read the same keys: one read from memory, the rest from L1), then each of its rows'
// own positions [prefix, len[r]) with that row's slots only.
// Position p of row r lives in slot pages[page_off[r] + p / page_size] * page_size + p % page_size;
// the prefix is read through the block's first row's pages (the plan checked they are equal).
// Needs D % 8 == 0 and D <= 32 EPL (EPL <= 8).
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_attention_shared_mma.hpp"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/lm_kv_load.cuh"
#include "kernels/model/lm_type.cuh"

namespace cadmate::gpu {
namespace {

constexpr int kWarps = 4;
constexpr int kSlots = 8;              // query slots a warp
constexpr int kBlockSlots = kWarps * kSlots;  // 32
constexpr int kTile = 32;              // keys a tile: one a lane
constexpr int kVUnroll = 4;            // value rows in flight a lane
constexpr int kKChunk = 2;             // key dims in flight a lane, in eights

// One warp's running softmax over its 8 slots: m (max so far), l (this lane's share of
// the sum of e^(s - m)), acc (this lane's dims of sum p v).
template <int EPL>
struct Running {
    float m[kSlots], l[kSlots], acc[kSlots][EPL];
};

// Keys [begin, end) of the page list rp into the warp's running state, for the slots in
// `active` (bit i: slot i of the warp). qs: the warp's 8 scaled queries [8][D]; ps: the
// warp's [8][kTile] probabilities scratch.
template <class T, int EPL>
__device__ __forceinline__ void walk(const T* __restrict__ k_cache, const T* __restrict__ v_cache,
                                     const int* __restrict__ rp, int page_size, std::size_t kv_stride, int kvh, int D,
                                     int begin, int end, unsigned active, const float* __restrict__ qs,
                                     float* __restrict__ ps, Running<EPL>& st) {
    const int lane = threadIdx.x & 31;
    for (int t0 = begin; t0 < end; t0 += kTile) {
        const int p = t0 + lane, n = min(kTile, end - t0);
        const bool valid = lane < n;
        const std::size_t base =
            valid ? (static_cast<std::size_t>(rp[p / page_size]) * page_size + p % page_size) * kv_stride +
                        static_cast<std::size_t>(kvh) * D
                  : 0;
        // Scores of key `lane` for the 8 slots.
        float s[kSlots];
#pragma unroll
        for (int i = 0; i < kSlots; ++i) s[i] = 0.f;
        if (valid) {
            const T* kp = k_cache + base;
#pragma unroll 4
            for (int d0 = 0; d0 < D; d0 += 8 * kKChunk) {
                float kf[kKChunk][8];
#pragma unroll
                for (int c = 0; c < kKChunk; ++c)
                    if (d0 + 8 * c < D) load8<T>(kp + d0 + 8 * c, kf[c]);
#pragma unroll
                for (int c = 0; c < kKChunk; ++c) {
                    if (d0 + 8 * c >= D) break;
#pragma unroll
                    for (int i = 0; i < kSlots; ++i) {
                        const float4 a = *reinterpret_cast<const float4*>(qs + i * D + d0 + 8 * c);
                        const float4 b = *reinterpret_cast<const float4*>(qs + i * D + d0 + 8 * c + 4);
                        s[i] += a.x * kf[c][0] + a.y * kf[c][1] + a.z * kf[c][2] + a.w * kf[c][3] + b.x * kf[c][4] +
                                b.y * kf[c][5] + b.z * kf[c][6] + b.w * kf[c][7];
                    }
                }
            }
        }
        // Online softmax, one tile at a time.
#pragma unroll
        for (int i = 0; i < kSlots; ++i) {
            const bool on = (active >> i) & 1u;
            const float si = on && valid ? s[i] : -INFINITY;
            float tmax = si;
#pragma unroll
            for (int o = 16; o > 0; o >>= 1) tmax = fmaxf(tmax, __shfl_xor_sync(0xffffffffu, tmax, o));
            const float m_new = fmaxf(st.m[i], tmax);
            float pi = 0.f, corr = 1.f;
            if (m_new != -INFINITY) {  // an inactive slot keeps m = -inf, l = 0, acc = 0
                corr = expf(st.m[i] - m_new);
                pi = expf(si - m_new);
            }
            st.m[i] = m_new;
            st.l[i] = st.l[i] * corr + pi;
#pragma unroll
            for (int e = 0; e < EPL; ++e) st.acc[i][e] *= corr;
            ps[i * kTile + lane] = pi;
        }
        __syncwarp();
        // Values: acc[i] += sum_j p_ij v_j over the tile's n keys.
        for (int j0 = 0; j0 < n; j0 += kVUnroll) {
            float v[kVUnroll][EPL];
#pragma unroll
            for (int u = 0; u < kVUnroll; ++u) {
                const std::size_t bj = __shfl_sync(0xffffffffu, base, j0 + u < n ? j0 + u : 0);
                if (j0 + u < n)
                    load_slice<T, EPL, true>(v_cache + bj, lane, D, v[u]);
                else
#pragma unroll
                    for (int e = 0; e < EPL; ++e) v[u][e] = 0.f;
            }
#pragma unroll
            for (int i = 0; i < kSlots; ++i) {
                const float4 pa = *reinterpret_cast<const float4*>(ps + i * kTile + j0);
                const float pj[kVUnroll] = {pa.x, pa.y, pa.z, pa.w};
#pragma unroll
                for (int u = 0; u < kVUnroll; ++u)
#pragma unroll
                    for (int e = 0; e < EPL; ++e) st.acc[i][e] += pj[u] * v[u][e];
            }
        }
        __syncwarp();  // ps is rewritten by the next tile
    }
}

template <class T, int G, int EPL>
__global__ void __launch_bounds__(kWarps * 32, 4) shared_prefix_attention_kernel(
    const float* __restrict__ q, const T* __restrict__ k_cache, const T* __restrict__ v_cache,
    const int* __restrict__ pages, const int* __restrict__ page_off, const int* __restrict__ len, int page_size,
    int NH, int NKV, int D, const int* __restrict__ block_rows, const int* __restrict__ block_prefix,
    T* __restrict__ out) {
    constexpr int RB = kBlockSlots / G;  // rows a block
    extern __shared__ float sm[];        // qs [32][D], ps [kWarps][8][kTile]
    float* qs = sm;
    float* ps_all = sm + kBlockSlots * D;
    const int b = blockIdx.x, kvh = blockIdx.y;
    const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
    const int* rows = block_rows + static_cast<std::size_t>(b) * RB;
    const float scale = 1.0f / sqrtf(static_cast<float>(D));
    for (int idx = threadIdx.x; idx < kBlockSlots * D; idx += kWarps * 32) {
        const int s = idx / D, d = idx % D, r = rows[s / G];
        qs[idx] = r >= 0 ? q[static_cast<std::size_t>(r) * NH * D + static_cast<std::size_t>(kvh * G + s % G) * D + d] * scale
                         : 0.f;
    }
    __syncthreads();

    const int slot0 = warp * kSlots;
    unsigned mine = 0;  // the warp's slots that belong to a row
#pragma unroll
    for (int i = 0; i < kSlots; ++i)
        if (rows[(slot0 + i) / G] >= 0) mine |= 1u << i;
    if (mine == 0) return;  // no warp-wide sync follows

    Running<EPL> st;
#pragma unroll
    for (int i = 0; i < kSlots; ++i) {
        st.m[i] = -INFINITY;
        st.l[i] = 0.f;
#pragma unroll
        for (int e = 0; e < EPL; ++e) st.acc[i][e] = 0.f;
    }
    const std::size_t kv_stride = static_cast<std::size_t>(NKV) * D;
    const float* wq = qs + static_cast<std::size_t>(slot0) * D;
    float* ps = ps_all + warp * kSlots * kTile;
    const int prefix = block_prefix[b];
    if (prefix > 0)
        walk<T, EPL>(k_cache, v_cache, pages + page_off[rows[0]], page_size, kv_stride, kvh, D, 0, prefix, mine, wq,
                     ps, st);
    // Each row of the warp: its own positions, its slots only. With G >= 8 a warp holds
    // (part of) one row; with G < 8 it holds 8 / G rows.
    const int rs_first = slot0 / G, rs_last = (slot0 + kSlots - 1) / G;
    for (int rs = rs_first; rs <= rs_last; ++rs) {
        const int r = rows[rs];
        if (r < 0) continue;
        unsigned act = 0;
#pragma unroll
        for (int i = 0; i < kSlots; ++i)
            if ((slot0 + i) / G == rs) act |= 1u << i;
        walk<T, EPL>(k_cache, v_cache, pages + page_off[r], page_size, kv_stride, kvh, D, prefix, len[r], act, wq, ps,
                     st);
    }
    // out = acc / l, l summed over the lanes.
#pragma unroll
    for (int i = 0; i < kSlots; ++i) {
        float L = st.l[i];
#pragma unroll
        for (int o = 16; o > 0; o >>= 1) L += __shfl_xor_sync(0xffffffffu, L, o);
        if (!((mine >> i) & 1u)) continue;
        const int s = slot0 + i, r = rows[s / G], h = kvh * G + s % G;
        T* op = out + static_cast<std::size_t>(r) * NH * D + static_cast<std::size_t>(h) * D;
#pragma unroll
        for (int e = 0; e < EPL; ++e) {
            const int d = lane * EPL + e;
            if (d < D) op[d] = from_f32<T>(st.acc[i][e] / L);
        }
    }
}

template <class T, int G, int EPL>
void launch(const float* q, const void* k, const void* v, const int* pages, const int* page_off, const int* len,
            int page_size, int NH, int NKV, int D, const int* block_rows, const int* block_prefix, int blocks, void* out,
            cudaStream_t s) {
    const std::size_t shm = (static_cast<std::size_t>(kBlockSlots) * D + kWarps * kSlots * kTile) * sizeof(float);
    auto kernel = shared_prefix_attention_kernel<T, G, EPL>;
    if (shm > 48 * 1024)
        CADMATE_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(shm)));
    const dim3 grid(static_cast<unsigned>(blocks), static_cast<unsigned>(NKV));
    kernel<<<grid, kWarps * 32, shm, s>>>(q, static_cast<const T*>(k), static_cast<const T*>(v), pages, page_off, len,
                                         page_size, NH, NKV, D, block_rows, block_prefix, static_cast<T*>(out));
    CADMATE_CUDA_CHECK_LAUNCH("shared_prefix_attention_kernel");
}

template <class T, int G>
void by_epl(int epl, const float* q, const void* k, const void* v, const int* pages, const int* page_off,
            const int* len, int page_size, int NH, int NKV, int D, const int* br, const int* bp, int blocks, void* out,
            cudaStream_t s) {
    switch (epl) {
        case 1: return launch<T, G, 1>(q, k, v, pages, page_off, len, page_size, NH, NKV, D, br, bp, blocks, out, s);
        case 2: return launch<T, G, 2>(q, k, v, pages, page_off, len, page_size, NH, NKV, D, br, bp, blocks, out, s);
        case 4: return launch<T, G, 4>(q, k, v, pages, page_off, len, page_size, NH, NKV, D, br, bp, blocks, out, s);
        case 8: return launch<T, G, 8>(q, k, v, pages, page_off, len, page_size, NH, NKV, D, br, bp, blocks, out, s);
    }
}

}  // namespace

int lm_shared_attention_rows_per_block(int NH, int NKV) {
    if (NKV <= 0 || NH % NKV != 0) return 0;
    const int G = NH / NKV;
    return (G == 1 || G == 2 || G == 4 || G == 8 || G == 16) ? kBlockSlots / G : 0;
}

bool& lm_shared_attention_tensor_cores() {
    static bool on = true;
    return on;
}

bool lm_shared_attention_supports(int NH, int NKV, int D) {
    return lm_shared_attention_rows_per_block(NH, NKV) > 0 && D % 8 == 0 && D > 0 && D <= 256;
}

void lm_attention_shared(const float* q, const void* k_cache, const void* v_cache, LmType t, const int* pages,
                         const int* page_off, const int* len, int page_size, int NH, int NKV, int D,
                         const int* block_rows, const int* block_prefix, int blocks, void* out, void* stream) {
    if (blocks == 0) return;
    if (!lm_shared_attention_supports(NH, NKV, D))
        throw std::runtime_error("CUDA shared-prefix attention: unsupported shape (heads " + std::to_string(NH) +
                                 ", kv heads " + std::to_string(NKV) + ", head_dim " + std::to_string(D) +
                                 "): needs NH / NKV in {1, 2, 4, 8, 16} and head_dim a multiple of 8, <= 256");
    if (t == LmType::bf16 && lm_shared_attention_mma_supports(D) && lm_shared_attention_tensor_cores()) {
        lm_attention_shared_mma(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix,
                                blocks, out, stream);
        return;
    }
    int epl = 1;
    while (32 * epl < D) epl *= 2;
    const int G = NH / NKV;
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    CADMATE_LM_DISPATCH(t, {
        switch (G) {
            case 1: by_epl<T, 1>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, D, block_rows, block_prefix, blocks, out, s); break;
            case 2: by_epl<T, 2>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, D, block_rows, block_prefix, blocks, out, s); break;
            case 4: by_epl<T, 4>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, D, block_rows, block_prefix, blocks, out, s); break;
            case 8: by_epl<T, 8>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, D, block_rows, block_prefix, blocks, out, s); break;
            default: by_epl<T, 16>(epl, q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, D, block_rows, block_prefix, blocks, out, s); break;
        }
    });
}

}  // namespace cadmate::gpu
