// Full (non-causal) attention within segments (each frame of each image) for the Qwen3-VL
// vision encoder: qkv [rows, 3 NH D] of type T (q | k | v, head h at h D) -> out [rows, NH D]
// of type T, softmax(q k^T * scale) v per head, fp32 arithmetic (fp32 CUDA cores; no tensor
// cores yet).
//
// Grid (tiles, NH), 128 threads a block. A tile is (segment start, segment length, q0): the
// block serves query rows [q0, q0 + BQ) of that segment for head blockIdx.y. TPQ adjacent
// threads share one query row (BQ = 128 / TPQ); each holds DPT of the row's DMAX = DPT * TPQ
// (zero-padded past D) dimensions, as float4 chunks c * TPQ + sub (c < DPT / 4, sub = the
// thread's rank in its group), so the TPQ threads of a row read adjacent 16-byte chunks of a
// shared-memory key row (no bank conflicts) and the threads of different rows read the same
// address (a broadcast). Keys and values of the segment are streamed through shared memory
// in chunks of BK rows (fp32, zero rows past the segment's end); per chunk each row computes
// its BK scores (partial dot products summed over the group by a butterfly of shuffles, so
// every thread of the group holds the same bits), then an online softmax: m' = max(m, chunk
// max), acc and l scaled by e^(m - m'), acc += e^(s - m') v, l += e^(s - m'). Finally out =
// acc / l. Rows past the segment's end compute on zeros and write nothing; every thread runs
// the same loop, so the shuffles and barriers are uniform.
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/model/lm_type.cuh"
#include "kernels/vision/vision_kernels.hpp"

namespace cadmate::gpu {
namespace {

constexpr int kAttnThreads = 128;

template <class T, int DPT, int TPQ, int BK>
__global__ void __launch_bounds__(kAttnThreads) segment_attention_kernel(const T* __restrict__ qkv, int NH, int D,
                                                                         const int* __restrict__ tiles, float scale,
                                                                         T* __restrict__ out) {
    constexpr int DMAX = DPT * TPQ, C4 = DPT / 4;
    static_assert(DPT % 4 == 0 && kAttnThreads % TPQ == 0 && 32 % TPQ == 0, "tile shape");
    __shared__ __align__(16) float ks[BK * DMAX];
    __shared__ __align__(16) float vs[BK * DMAX];
    const int* tile = tiles + 3 * static_cast<std::size_t>(blockIdx.x);
    const int start = tile[0], len = tile[1], q0 = tile[2];
    const int h = blockIdx.y, H = NH * D;
    const std::size_t W = 3 * static_cast<std::size_t>(H);
    const int tid = threadIdx.x, sub = tid % TPQ;
    const int qrow = q0 + tid / TPQ;  // query row inside the segment
    const bool active = qrow < len;

    float q[DPT], acc[DPT];
    {
        const T* qp = qkv + (static_cast<std::size_t>(start) + (active ? qrow : 0)) * W + static_cast<std::size_t>(h) * D;
#pragma unroll
        for (int c = 0; c < C4; ++c)
#pragma unroll
            for (int e = 0; e < 4; ++e) {
                const int d = (c * TPQ + sub) * 4 + e;
                q[c * 4 + e] = active && d < D ? to_f32(qp[d]) : 0.f;
                acc[c * 4 + e] = 0.f;
            }
    }
    float m = -INFINITY, l = 0.f;
    const float4* ks4 = reinterpret_cast<const float4*>(ks);
    const float4* vs4 = reinterpret_cast<const float4*>(vs);

    for (int k0 = 0; k0 < len; k0 += BK) {
        __syncthreads();  // the previous chunk is consumed
        for (int idx = tid; idx < BK * DMAX; idx += kAttnThreads) {
            const int jj = idx / DMAX, d = idx % DMAX, key = k0 + jj;
            float kv = 0.f, vv = 0.f;
            if (key < len && d < D) {
                const T* kp = qkv + (static_cast<std::size_t>(start) + key) * W + H + static_cast<std::size_t>(h) * D + d;
                kv = to_f32(kp[0]);
                vv = to_f32(kp[H]);  // v sits H after k
            }
            ks[idx] = kv;
            vs[idx] = vv;
        }
        __syncthreads();
        const int nk = min(BK, len - k0);  // >= 1

        float s[BK];
        float cmax = -INFINITY;
#pragma unroll
        for (int jj = 0; jj < BK; ++jj) {
            const float4* kr = ks4 + jj * (DMAX / 4);
            float part = 0.f;
#pragma unroll
            for (int c = 0; c < C4; ++c) {
                const float4 kk = kr[c * TPQ + sub];
                part += q[c * 4] * kk.x + q[c * 4 + 1] * kk.y + q[c * 4 + 2] * kk.z + q[c * 4 + 3] * kk.w;
            }
#pragma unroll
            for (int o = 1; o < TPQ; o <<= 1) part += __shfl_xor_sync(0xffffffffu, part, o);
            s[jj] = jj < nk ? part * scale : -INFINITY;
            cmax = fmaxf(cmax, s[jj]);
        }
        const float mnew = fmaxf(m, cmax);  // finite: the chunk holds at least one key
        const float alpha = expf(m - mnew);  // 0 on the first chunk (m = -inf)
        l *= alpha;
#pragma unroll
        for (int i = 0; i < DPT; ++i) acc[i] *= alpha;
#pragma unroll
        for (int jj = 0; jj < BK; ++jj) {
            const float p = expf(s[jj] - mnew);  // 0 for keys past the end
            l += p;
            const float4* vr = vs4 + jj * (DMAX / 4);
#pragma unroll
            for (int c = 0; c < C4; ++c) {
                const float4 vv = vr[c * TPQ + sub];
                acc[c * 4] += p * vv.x;
                acc[c * 4 + 1] += p * vv.y;
                acc[c * 4 + 2] += p * vv.z;
                acc[c * 4 + 3] += p * vv.w;
            }
        }
        m = mnew;
    }
    if (!active) return;
    const float inv = 1.0f / l;
    T* op = out + (static_cast<std::size_t>(start) + qrow) * H + static_cast<std::size_t>(h) * D;
#pragma unroll
    for (int c = 0; c < C4; ++c)
#pragma unroll
        for (int e = 0; e < 4; ++e) {
            const int d = (c * TPQ + sub) * 4 + e;
            if (d < D) op[d] = from_f32<T>(acc[c * 4 + e] * inv);
        }
}

// The shapes by head_dim: (dims a thread, threads a row, keys a chunk). Registers: q and acc
// (2 DPT) + the chunk's BK scores; shared memory 2 BK DMAX floats <= 32 KiB.
struct Shape {
    int dpt, tpq, bk;
};
Shape shape_for(int D) {
    if (D <= 0 || D % 4 != 0 || D > 256)
        throw std::runtime_error("vision_segment_attention: head_dim " + std::to_string(D) +
                                 " must be a multiple of 4 in [4, 256]");
    if (D <= 32) return {32, 1, 32};
    if (D <= 64) return {64, 1, 32};
    if (D <= 80) return {40, 2, 32};  // Qwen3-VL's 72 (1152 / 16)
    if (D <= 128) return {64, 2, 32};
    return {64, 4, 16};
}

template <class T, int DPT, int TPQ, int BK>
void launch(const void* qkv, int NH, int D, const int* tiles, int n_tiles, float scale, void* out, cudaStream_t s) {
    segment_attention_kernel<T, DPT, TPQ, BK><<<dim3(static_cast<unsigned>(n_tiles), static_cast<unsigned>(NH)),
                                                kAttnThreads, 0, s>>>(static_cast<const T*>(qkv), NH, D, tiles, scale,
                                                                      static_cast<T*>(out));
}

}  // namespace

int vision_attention_rows_per_tile(int D) { return kAttnThreads / shape_for(D).tpq; }

std::vector<int> vision_attention_tiles(const std::vector<model::cpu::Segment>& segments, int D) {
    const int bq = vision_attention_rows_per_tile(D);
    std::vector<int> t;
    for (const auto& sg : segments) {
        if (sg.start < 0 || sg.length < 0)
            throw std::runtime_error("vision_attention_tiles: segment (" + std::to_string(sg.start) + ", " +
                                     std::to_string(sg.length) + ") is negative");
        for (int q0 = 0; q0 < sg.length; q0 += bq) t.insert(t.end(), {sg.start, sg.length, q0});
    }
    return t;
}

void vision_segment_attention(const void* qkv, LmType t, int NH, int D, const int* tiles, int n_tiles, float scale,
                              void* out, void* stream) {
    const Shape sh = shape_for(D);
    if (NH <= 0 || NH > 65535 || n_tiles < 0)
        throw std::runtime_error("vision_segment_attention: bad shape (heads " + std::to_string(NH) + ", tiles " +
                                 std::to_string(n_tiles) + ")");
    if (n_tiles == 0) return;
    const cudaStream_t s = static_cast<cudaStream_t>(stream);
    CADMATE_LM_DISPATCH(t, {
        if (sh.dpt == 32) launch<T, 32, 1, 32>(qkv, NH, D, tiles, n_tiles, scale, out, s);
        else if (sh.tpq == 1) launch<T, 64, 1, 32>(qkv, NH, D, tiles, n_tiles, scale, out, s);
        else if (sh.dpt == 40) launch<T, 40, 2, 32>(qkv, NH, D, tiles, n_tiles, scale, out, s);
        else if (sh.tpq == 2) launch<T, 64, 2, 32>(qkv, NH, D, tiles, n_tiles, scale, out, s);
        else launch<T, 64, 4, 16>(qkv, NH, D, tiles, n_tiles, scale, out, s);
    });
    CADMATE_CUDA_CHECK_LAUNCH("segment_attention_kernel");
}

}  // namespace cadmate::gpu
