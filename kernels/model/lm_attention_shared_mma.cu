// lm_attention_shared on tensor cores: bf16 cache, head_dim 128 (every Qwen3 size). Same
// blocks, tables and result as the CUDA-core kernel in lm_attention_shared.cu (to bf16
// rounding of q and of the probabilities, as FlashAttention does).
//
// Grid (blocks of the plan, NKV, 2), 4 warps a CTA; the plan block's 32 query slots (slot
// s = head kvh * G + s % G of row s / G) form two m-tiles of 16, one a CTA (z), so a prefix
// is read once per m-tile (16 / G rows). Warp w takes every fourth key tile (w, w + 4, ..):
// it walks the shared prefix [0, prefix) and then each row of the m-tile over the row's own
// positions [prefix, len), in tiles of 16 keys, with that row's slots only. Per tile:
//   K and V (16 positions x 128, bf16, through the row's pages) -> shared memory by
//   cp.async, double-buffered (the next tile loads while this one computes);
//   S = Q K^T: 8 k-steps x 2 n-tiles of mma.m16n8k16 (Q as bf16 A fragments held in
//   registers, K as B fragments by ldmatrix), fp32;
//   online softmax on S's fragments (rows g and g + 8 of the lane's quad), log2 domain;
//   O += P V: P (bf16) reused from S's fragments as the A operand, V by ldmatrix.trans,
//   16 n-tiles of 8 dims.
// The four warps then merge (m, l, O) through shared memory and warp 0 writes out.
// mma fragment layouts (PTX ISA, m16n8k16 .bf16): lane = 4 g + t; A a0/a1/a2/a3 = (g, 2t..),
// (g + 8, 2t..), (g, 2t + 8..), (g + 8, 2t + 8..); B b0/b1 = (k 2t.., n g), (k 2t + 8.., n g);
// C c0 c1 / c2 c3 = (g, 2t, 2t + 1) / (g + 8, 2t, 2t + 1).
#include <cuda_bf16.h>

#include <cmath>
#include <cstdint>

#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_attention_shared_mma.hpp"

namespace cadmate::gpu {
namespace {

constexpr int kD = 128;
constexpr int kWarps = 4;
constexpr int kKeys = 16;               // keys a tile
constexpr int kRowBytes = kD * 2 + 16;  // a staged K / V row, padded: ldmatrix rows hit distinct banks
constexpr int kStageBytes = 2 * kKeys * kRowBytes;  // K then V of one tile
constexpr int kWarpBytes = 2 * kStageBytes;         // double-buffered
constexpr int kSmemBytes = kWarps * kWarpBytes;     // 69,632 B; the final merge reuses it (3 x 8,320 B)

__device__ __forceinline__ unsigned pack_bf16(float lo, float hi) {
    const __nv_bfloat162 v = __floats2bfloat162_rn(lo, hi);
    return *reinterpret_cast<const unsigned*>(&v);
}

__device__ __forceinline__ void mma_bf16(float (&d)[4], const unsigned (&a)[4], unsigned b0, unsigned b1) {
    asm volatile(
        "mma.sync.aligned.m16n8k16.row.col.f32.bf16.bf16.f32 {%0,%1,%2,%3}, {%4,%5,%6,%7}, {%8,%9}, "
        "{%0,%1,%2,%3};\n"
        : "+f"(d[0]), "+f"(d[1]), "+f"(d[2]), "+f"(d[3])
        : "r"(a[0]), "r"(a[1]), "r"(a[2]), "r"(a[3]), "r"(b0), "r"(b1));
}

__device__ __forceinline__ void ldmatrix_x4(unsigned (&r)[4], const void* smem_row) {
    const unsigned addr = static_cast<unsigned>(__cvta_generic_to_shared(smem_row));
    asm volatile("ldmatrix.sync.aligned.m8n8.x4.shared.b16 {%0,%1,%2,%3}, [%4];\n"
                 : "=r"(r[0]), "=r"(r[1]), "=r"(r[2]), "=r"(r[3])
                 : "r"(addr));
}

__device__ __forceinline__ void ldmatrix_x4_trans(unsigned (&r)[4], const void* smem_row) {
    const unsigned addr = static_cast<unsigned>(__cvta_generic_to_shared(smem_row));
    asm volatile("ldmatrix.sync.aligned.m8n8.x4.trans.shared.b16 {%0,%1,%2,%3}, [%4];\n"
                 : "=r"(r[0]), "=r"(r[1]), "=r"(r[2]), "=r"(r[3])
                 : "r"(addr));
}

// 16 bytes global -> shared; zeros when !valid (src-size 0), so padding keys carry no NaN.
__device__ __forceinline__ void cp_async16(void* smem, const void* gmem, bool valid) {
    const unsigned addr = static_cast<unsigned>(__cvta_generic_to_shared(smem));
    asm volatile("cp.async.cg.shared.global [%0], [%1], 16, %2;\n" ::"r"(addr), "l"(gmem), "r"(valid ? 16 : 0));
}
__device__ __forceinline__ void cp_async_commit() { asm volatile("cp.async.commit_group;\n" ::); }
template <int N>
__device__ __forceinline__ void cp_async_wait() {
    asm volatile("cp.async.wait_group %0;\n" ::"n"(N));
}

// A warp's walk over its key tiles: the shared prefix, then each row of its m-tile.
struct Walk {
    const int* rows;       // the block's rows
    const int* pages;      // page table
    const int* page_off;
    const int* len;
    int prefix, first_tile, row_first, row_count;  // row_first: the m-tile's first row slot
    // The current tile.
    int phase;  // -1: the prefix; else the row slot (of the m-tile) whose own positions
    int start, end;
    const int* rp;
    int tile;   // index within the phase (this warp takes tiles first_tile + kWarps j)

    __device__ bool next() {
        while (true) {
            const int lo = phase < 0 ? 0 : prefix;
            const int hi = phase < 0 ? prefix : len[rows[row_first + phase]];
            const int s = lo + kKeys * tile;
            if (s < hi) {
                start = s;
                end = min(hi, s + kKeys);
                tile += kWarps;
                return true;
            }
            // Next phase: the next row slot of the m-tile with a row.
            do {
                ++phase;
            } while (phase < row_count && rows[row_first + phase] < 0);
            if (phase >= row_count) return false;
            rp = pages + page_off[rows[row_first + phase]];
            tile = first_tile;
        }
    }
};

// Tile [start, end) of the page list rp into the stage: K rows then V rows, 16 lanes a row.
__device__ __forceinline__ void stage_tile(char* stage, const __nv_bfloat16* __restrict__ k_cache,
                                           const __nv_bfloat16* __restrict__ v_cache, const int* rp, int page_size,
                                           std::size_t kv_stride, int kvh, int start, int end, int lane) {
#pragma unroll
    for (int j = 0; j < kKeys * 16 / 32; ++j) {  // 8 chunks of 16 bytes a lane, for K and for V
        const int c = lane + 32 * j, key = c >> 4, part = c & 15;
        const int p = start + key;
        const bool valid = p < end;
        const std::size_t off =
            valid ? (static_cast<std::size_t>(rp[p / page_size]) * page_size + p % page_size) * kv_stride +
                        static_cast<std::size_t>(kvh) * kD + part * 8
                  : 0;
        cp_async16(stage + key * kRowBytes + part * 16, k_cache + off, valid);
        cp_async16(stage + (kKeys + key) * kRowBytes + part * 16, v_cache + off, valid);
    }
}

template <int G>
__global__ void __launch_bounds__(kWarps * 32) shared_prefix_attention_mma_kernel(
    const float* __restrict__ q, const __nv_bfloat16* __restrict__ k_cache, const __nv_bfloat16* __restrict__ v_cache,
    const int* __restrict__ pages, const int* __restrict__ page_off, const int* __restrict__ len, int page_size,
    int NH, int NKV, const int* __restrict__ block_rows, const int* __restrict__ block_prefix,
    __nv_bfloat16* __restrict__ out) {
    constexpr int RB = 32 / G;         // rows a block
    constexpr int kTileRows = 16 / G;  // rows an m-tile
    extern __shared__ __align__(16) char smem[];
    const int b = blockIdx.x, kvh = blockIdx.y, mt = blockIdx.z;
    const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5, g = lane >> 2, t = lane & 3;
    const int* rows = block_rows + static_cast<std::size_t>(b) * RB;
    bool tile_has_rows = false;
#pragma unroll
    for (int i = 0; i < kTileRows; ++i) tile_has_rows |= rows[mt * kTileRows + i] >= 0;
    if (!tile_has_rows) return;  // the whole CTA: no slot of this m-tile has a row
    // The lane's two slot rows of the m-tile (g and g + 8) -> (row slot, head).
    const int s_lo = mt * 16 + g, s_hi = s_lo + 8;
    const int r_lo = rows[s_lo / G], r_hi = rows[s_hi / G];
    // Q fragments: 8 k-steps, scaled by log2(e) / sqrt(D) (the softmax runs on exp2).
    const float qscale = 1.4426950408889634f / sqrtf(static_cast<float>(kD));
    unsigned qa[8][4];
    {
        const float* q_lo = r_lo >= 0 ? q + (static_cast<std::size_t>(r_lo) * NH + kvh * G + s_lo % G) * kD : nullptr;
        const float* q_hi = r_hi >= 0 ? q + (static_cast<std::size_t>(r_hi) * NH + kvh * G + s_hi % G) * kD : nullptr;
#pragma unroll
        for (int k = 0; k < 8; ++k) {
            const int d0 = 16 * k + 2 * t, d1 = d0 + 8;
            const float2 a = q_lo ? *reinterpret_cast<const float2*>(q_lo + d0) : make_float2(0.f, 0.f);
            const float2 c = q_lo ? *reinterpret_cast<const float2*>(q_lo + d1) : make_float2(0.f, 0.f);
            const float2 bb = q_hi ? *reinterpret_cast<const float2*>(q_hi + d0) : make_float2(0.f, 0.f);
            const float2 dd = q_hi ? *reinterpret_cast<const float2*>(q_hi + d1) : make_float2(0.f, 0.f);
            qa[k][0] = pack_bf16(a.x * qscale, a.y * qscale);
            qa[k][1] = pack_bf16(bb.x * qscale, bb.y * qscale);
            qa[k][2] = pack_bf16(c.x * qscale, c.y * qscale);
            qa[k][3] = pack_bf16(dd.x * qscale, dd.y * qscale);
        }
    }
    float o[16][4];
#pragma unroll
    for (int n = 0; n < 16; ++n) o[n][0] = o[n][1] = o[n][2] = o[n][3] = 0.f;
    float m_lo = -INFINITY, m_hi = -INFINITY, l_lo = 0.f, l_hi = 0.f;

    const std::size_t kv_stride = static_cast<std::size_t>(NKV) * kD;
    char* my = smem + warp * kWarpBytes;
    // (A block has a row in slot 0: the plan fills blocks from the front.)
    Walk w{rows, pages, page_off, len, block_prefix[b], warp, mt * kTileRows, kTileRows,
           -1, 0, 0, pages + page_off[rows[0]], warp};
    bool have = w.next();
    int cur = 0;
    int c_start = w.start, c_end = w.end, c_phase = w.phase;
    if (have) stage_tile(my, k_cache, v_cache, w.rp, page_size, kv_stride, kvh, w.start, w.end, lane);
    cp_async_commit();
    while (have) {
        // Prefetch the next tile into the other stage.
        const bool more = w.next();
        if (more) stage_tile(my + (cur ^ 1) * kStageBytes, k_cache, v_cache, w.rp, page_size, kv_stride, kvh, w.start,
                             w.end, lane);
        cp_async_commit();
        cp_async_wait<1>();  // this tile's group has landed
        __syncwarp();
        const char* ks = my + cur * kStageBytes;
        const char* vs = ks + kKeys * kRowBytes;
        // S = Q K^T for 16 keys: n-tile 0 = keys 0-7, 1 = keys 8-15.
        float s[2][4] = {{0.f, 0.f, 0.f, 0.f}, {0.f, 0.f, 0.f, 0.f}};
#pragma unroll
        for (int n = 0; n < 2; ++n)
#pragma unroll
            for (int k = 0; k < 8; k += 2) {
                // Matrices: keys 8n..8n+7 x dims 16k + {0, 8, 16, 24}: b0, b1 of k-steps k and k + 1.
                unsigned kb[4];
                const int mi = lane >> 3, row = lane & 7;
                ldmatrix_x4(kb, ks + (8 * n + row) * kRowBytes + (16 * k + 8 * mi) * 2);
                mma_bf16(s[n], qa[k], kb[0], kb[1]);
                mma_bf16(s[n], qa[k + 1], kb[2], kb[3]);
            }
        // Mask: keys past the tile's end, and slot rows not in this phase.
        const bool on_lo = r_lo >= 0 && (c_phase < 0 || s_lo / G == mt * kTileRows + c_phase);
        const bool on_hi = r_hi >= 0 && (c_phase < 0 || s_hi / G == mt * kTileRows + c_phase);
        const int n_valid = c_end - c_start;
#pragma unroll
        for (int n = 0; n < 2; ++n)
#pragma unroll
            for (int j = 0; j < 2; ++j) {
                const bool key_ok = 8 * n + 2 * t + j < n_valid;
                if (!(key_ok && on_lo)) s[n][j] = -INFINITY;
                if (!(key_ok && on_hi)) s[n][2 + j] = -INFINITY;
            }
        // Online softmax per row (the quad's 4 lanes hold a row's 16 scores).
        float mx_lo = fmaxf(fmaxf(s[0][0], s[0][1]), fmaxf(s[1][0], s[1][1]));
        float mx_hi = fmaxf(fmaxf(s[0][2], s[0][3]), fmaxf(s[1][2], s[1][3]));
#pragma unroll
        for (int o2 = 1; o2 <= 2; o2 <<= 1) {
            mx_lo = fmaxf(mx_lo, __shfl_xor_sync(0xffffffffu, mx_lo, o2));
            mx_hi = fmaxf(mx_hi, __shfl_xor_sync(0xffffffffu, mx_hi, o2));
        }
        const float mn_lo = fmaxf(m_lo, mx_lo), mn_hi = fmaxf(m_hi, mx_hi);
        const float c_lo = mn_lo == -INFINITY ? 1.f : exp2f(m_lo - mn_lo);
        const float c_hi = mn_hi == -INFINITY ? 1.f : exp2f(m_hi - mn_hi);
        float p[2][4];
#pragma unroll
        for (int n = 0; n < 2; ++n) {
            p[n][0] = mn_lo == -INFINITY ? 0.f : exp2f(s[n][0] - mn_lo);
            p[n][1] = mn_lo == -INFINITY ? 0.f : exp2f(s[n][1] - mn_lo);
            p[n][2] = mn_hi == -INFINITY ? 0.f : exp2f(s[n][2] - mn_hi);
            p[n][3] = mn_hi == -INFINITY ? 0.f : exp2f(s[n][3] - mn_hi);
        }
        m_lo = mn_lo, m_hi = mn_hi;
        l_lo = l_lo * c_lo + p[0][0] + p[0][1] + p[1][0] + p[1][1];  // the lane's share; the quad sums at the end
        l_hi = l_hi * c_hi + p[0][2] + p[0][3] + p[1][2] + p[1][3];
#pragma unroll
        for (int n = 0; n < 16; ++n) {
            o[n][0] *= c_lo, o[n][1] *= c_lo;
            o[n][2] *= c_hi, o[n][3] *= c_hi;
        }
        // O += P V: P's fragments are S's (n-tile 0 -> a0 a1, n-tile 1 -> a2 a3).
        const unsigned pa[4] = {pack_bf16(p[0][0], p[0][1]), pack_bf16(p[0][2], p[0][3]), pack_bf16(p[1][0], p[1][1]),
                                pack_bf16(p[1][2], p[1][3])};
#pragma unroll
        for (int n = 0; n < 16; n += 2) {
            // Matrices (trans): keys {0-7, 8-15} x dims 8n..8n+7, then the same keys x dims 8n+8..: b0 b1 of
            // n-tiles n and n + 1.
            unsigned vb[4];
            const int mi = lane >> 3, row = lane & 7;
            ldmatrix_x4_trans(vb, vs + ((mi & 1) * 8 + row) * kRowBytes + (8 * n + 8 * (mi >> 1)) * 2);
            mma_bf16(o[n], pa, vb[0], vb[1]);
            mma_bf16(o[n + 1], pa, vb[2], vb[3]);
        }
        __syncwarp();  // the stage is refilled two tiles on
        have = more;
        c_start = w.start, c_end = w.end, c_phase = w.phase;
        cur ^= 1;
    }
    cp_async_wait<0>();
    // The quad's row sums.
#pragma unroll
    for (int o2 = 1; o2 <= 2; o2 <<= 1) {
        l_lo += __shfl_xor_sync(0xffffffffu, l_lo, o2);
        l_hi += __shfl_xor_sync(0xffffffffu, l_hi, o2);
    }
    // Merge the four warps' (m, l, O): warps 1-3 write theirs to shared memory (the stages
    // are free now), warp 0 combines and writes the output.
    __syncthreads();
    constexpr int kPart = 16 * kD + 32;  // O [16][128], m [16], l [16]
    float* parts = reinterpret_cast<float*>(smem);
    if (warp > 0) {
        float* part = parts + (warp - 1) * kPart;
#pragma unroll
        for (int n = 0; n < 16; ++n) {
            const int d = 8 * n + 2 * t;
            part[g * kD + d] = o[n][0], part[g * kD + d + 1] = o[n][1];
            part[(g + 8) * kD + d] = o[n][2], part[(g + 8) * kD + d + 1] = o[n][3];
        }
        if (t == 0) {
            part[16 * kD + g] = m_lo, part[16 * kD + g + 8] = m_hi;
            part[16 * kD + 16 + g] = l_lo, part[16 * kD + 16 + g + 8] = l_hi;
        }
    }
    __syncthreads();
    if (warp > 0) return;
    float M_lo = m_lo, M_hi = m_hi;
#pragma unroll
    for (int w2 = 0; w2 < kWarps - 1; ++w2) {
        M_lo = fmaxf(M_lo, parts[w2 * kPart + 16 * kD + g]);
        M_hi = fmaxf(M_hi, parts[w2 * kPart + 16 * kD + g + 8]);
    }
    // Weights of each warp's partial: e^(m_w - M) (0 for a warp that saw no key of the row).
    float f_lo[kWarps], f_hi[kWarps];
    f_lo[0] = m_lo == -INFINITY ? 0.f : exp2f(m_lo - M_lo);
    f_hi[0] = m_hi == -INFINITY ? 0.f : exp2f(m_hi - M_hi);
    float L_lo = l_lo * f_lo[0], L_hi = l_hi * f_hi[0];
#pragma unroll
    for (int w2 = 1; w2 < kWarps; ++w2) {
        const float* part = parts + (w2 - 1) * kPart;
        const float a = part[16 * kD + g], c = part[16 * kD + g + 8];
        f_lo[w2] = a == -INFINITY ? 0.f : exp2f(a - M_lo);
        f_hi[w2] = c == -INFINITY ? 0.f : exp2f(c - M_hi);
        L_lo += part[16 * kD + 16 + g] * f_lo[w2];
        L_hi += part[16 * kD + 16 + g + 8] * f_hi[w2];
    }
    const float inv_lo = 1.f / L_lo, inv_hi = 1.f / L_hi;
    __nv_bfloat16* out_lo = r_lo >= 0 ? out + (static_cast<std::size_t>(r_lo) * NH + kvh * G + s_lo % G) * kD : nullptr;
    __nv_bfloat16* out_hi = r_hi >= 0 ? out + (static_cast<std::size_t>(r_hi) * NH + kvh * G + s_hi % G) * kD : nullptr;
#pragma unroll
    for (int n = 0; n < 16; ++n) {
        const int d = 8 * n + 2 * t;
        float a0 = o[n][0] * f_lo[0], a1 = o[n][1] * f_lo[0], c0 = o[n][2] * f_hi[0], c1 = o[n][3] * f_hi[0];
#pragma unroll
        for (int w2 = 1; w2 < kWarps; ++w2) {
            const float* part = parts + (w2 - 1) * kPart;
            a0 += part[g * kD + d] * f_lo[w2], a1 += part[g * kD + d + 1] * f_lo[w2];
            c0 += part[(g + 8) * kD + d] * f_hi[w2], c1 += part[(g + 8) * kD + d + 1] * f_hi[w2];
        }
        if (out_lo) *reinterpret_cast<__nv_bfloat162*>(out_lo + d) = __floats2bfloat162_rn(a0 * inv_lo, a1 * inv_lo);
        if (out_hi) *reinterpret_cast<__nv_bfloat162*>(out_hi + d) = __floats2bfloat162_rn(c0 * inv_hi, c1 * inv_hi);
    }
}

template <int G>
void launch(const float* q, const void* k, const void* v, const int* pages, const int* page_off, const int* len,
            int page_size, int NH, int NKV, const int* block_rows, const int* block_prefix, int blocks, void* out,
            cudaStream_t s) {
    auto kernel = shared_prefix_attention_mma_kernel<G>;
    CADMATE_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, kSmemBytes));
    const dim3 grid(static_cast<unsigned>(blocks), static_cast<unsigned>(NKV), 2);
    kernel<<<grid, kWarps * 32, kSmemBytes, s>>>(q, static_cast<const __nv_bfloat16*>(k),
                                                 static_cast<const __nv_bfloat16*>(v), pages, page_off, len, page_size, NH,
                                                 NKV, block_rows, block_prefix, static_cast<__nv_bfloat16*>(out));
    CADMATE_CUDA_CHECK_LAUNCH("shared_prefix_attention_mma_kernel");
}

}  // namespace

bool lm_shared_attention_mma_supports(int D) { return D == kD; }

void lm_attention_shared_mma(const float* q, const void* k_cache, const void* v_cache, const int* pages,
                             const int* page_off, const int* len, int page_size, int NH, int NKV, const int* block_rows,
                             const int* block_prefix, int blocks, void* out, void* stream) {
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    switch (NH / NKV) {
        case 1: return launch<1>(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix, blocks, out, s);
        case 2: return launch<2>(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix, blocks, out, s);
        case 4: return launch<4>(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix, blocks, out, s);
        case 8: return launch<8>(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix, blocks, out, s);
        default: return launch<16>(q, k_cache, v_cache, pages, page_off, len, page_size, NH, NKV, block_rows, block_prefix, blocks, out, s);
    }
}

}  // namespace cadmate::gpu
