// The fused Chamfer kernel; see chamfer_gpu.hpp and docs/gpu.md.
//
// Grid: x = pair (of one launch group), y = chunk of 2048 X points. Each thread holds 16 X
// points in registers and their running minima; the block streams Y in tiles of 256 points
// through shared memory. Every squared distance is computed once and feeds both the row
// minimum (per X point, in a register) and the column minimum (per Y point: min over the
// thread's 16 rows, then over the warp by one redux.sync, written by lane 0 to the warp's
// slot, then over the block's warps and, when X spans several chunks, over blocks by an
// atomicMin on the float bits, which order like the floats since distances are >= 0).
// A second kernel sums the minima of each pair in double in a fixed order (deterministic).
// Minima are taken on the distances' bits with Hopper's three-input integer minimum (DPX).
//
// Precision: points are placed in double exactly as the CPU's place_points does (explicit
// round-to-nearest operations, no contraction) and rounded to float, so both devices see
// the same float clouds; distances are float with the compiler's FMA contraction (within a
// few ulps of the CPU's mul-then-add, ~2e-7 relative), minima exact, sums in double.
#include <stdexcept>

#include "kernels/chamfer/chamfer_gpu.hpp"
#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_buffer.hpp"

namespace cadmate::gpu {
namespace {

constexpr int kThreads = 128;
constexpr int kWarps = kThreads / 32;
constexpr int kRows = 16;                          // X points per thread
constexpr uint32_t kRowsPerBlock = kThreads * kRows;  // 2048
constexpr int kTile = 256;                         // Y points per shared-memory tile
constexpr int kFinishThreads = 256;
// Column-minimum scratch of one launch group, in floats (256 MB); a batch needing more is
// split into several groups (a single pair larger than this gets a group of its own).
constexpr size_t kScratchFloats = size_t(64) << 20;
constexpr uint32_t kMaxGroupPairs = 1u << 20;

constexpr unsigned kFltMaxBits = 0x7f7fffffu;  // FLT_MAX's bits
static_assert(kTile % 2 == 0 && kRows % 2 == 0, "the inner loop takes points two at a time");

// min(a, b, c): one DPX instruction on Hopper, or two two-input minima (the A/B baseline
// bench_chamfer_gpu times through ChamferGpu::set_dpx_minima; same values either way).
template <bool kDpx>
__device__ __forceinline__ unsigned min3(unsigned a, unsigned b, unsigned c) {
    if constexpr (kDpx)
        return __vimin3_u32(a, b, c);
    else
        return min(min(a, b), c);
}

// Squared distance as its bits (>= 0, so unsigned order is float order).
__device__ __forceinline__ unsigned dist2_bits(float qx, float qy, float qz, float4 y) {
    const float dx = qx - y.x, dy = qy - y.y, dz = qz - y.z;
    return __float_as_uint(dx * dx + dy * dy + dz * dz);
}

__device__ __forceinline__ float3 place(const ChamferCloud& c, const PlaceTransform* __restrict__ tfs, uint32_t i) {
    const PlaceTransform& T = tfs[c.transform + i / c.per_part];
    const double* p = c.points + 3 * size_t(i);
    const double x = p[0], y = p[1], z = p[2];
    double v[3];
#pragma unroll
    for (int k = 0; k < 3; ++k) {
        // (R x)_k + t_k left to right, every operation rounded on its own (as Eigen on x86-64).
        const double rx = __dadd_rn(__dadd_rn(__dmul_rn(T.r[3 * k], x), __dmul_rn(T.r[3 * k + 1], y)),
                                    __dmul_rn(T.r[3 * k + 2], z));
        v[k] = __ddiv_rn(__dsub_rn(__dadd_rn(rx, T.t[k]), T.centre[k]), T.side);
    }
    return make_float3(__double2float_rn(v[0]), __double2float_rn(v[1]), __double2float_rn(v[2]));
}

__device__ __forceinline__ double block_sum(double v, double* red) {
#pragma unroll
    for (int o = 16; o > 0; o >>= 1) v += __shfl_down_sync(0xffffffffu, v, o);
    const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
    if (lane == 0) red[warp] = v;
    __syncthreads();
    double s = 0.0;
    if (threadIdx.x == 0)
        for (int w = 0; w < int(blockDim.x >> 5); ++w) s += red[w];
    return s;  // valid in thread 0
}

template <bool kDpx>
__global__ void __launch_bounds__(kThreads) chamfer_fused_kernel(
    const ChamferCloud* __restrict__ clouds, const PlaceTransform* __restrict__ tfs,
    const ChamferPair* __restrict__ pairs, uint32_t pair_base, const uint64_t* __restrict__ col_offset,
    unsigned* __restrict__ colmin, double* __restrict__ rowsum, uint32_t max_chunks) {
    __shared__ float4 ys[kTile];
    __shared__ unsigned cm[kWarps][kTile];
    __shared__ double red[kWarps];

    const uint32_t pl = blockIdx.x;
    const ChamferPair pr = pairs[pair_base + pl];
    const ChamferCloud X = clouds[pr.x], Y = clouds[pr.y];
    const uint32_t row0 = blockIdx.y * kRowsPerBlock;
    if (row0 >= X.count) return;  // the whole block: X has fewer chunks than the group's widest
    const int tid = threadIdx.x, lane = tid & 31, warp = tid >> 5;

    // Rows past the end repeat the last point: they change no column minimum and are left
    // out of the row sum.
    // Minima are kept as the distances' bits: for floats >= 0 (and NaN, which sorts above
    // FLT_MAX) unsigned order is float order, and Hopper's three-input integer minimum
    // (__vimin3_u32, DPX) takes two new distances an instruction where two-input minima take one.
    float qx[kRows], qy[kRows], qz[kRows];
    unsigned rmin[kRows];
#pragma unroll
    for (int k = 0; k < kRows; ++k) {
        const uint32_t r = min(row0 + uint32_t(k * kThreads + tid), X.count - 1);
        const float3 q = place(X, tfs, r);
        qx[k] = q.x, qy[k] = q.y, qz[k] = q.z;
        rmin[k] = kFltMaxBits;
    }
    unsigned* cmin = colmin + col_offset[pl];

    for (uint32_t t0 = 0; t0 < Y.count; t0 += kTile) {
        __syncthreads();  // the previous tile's readers are done with ys and cm
        for (int j = tid; j < kTile; j += kThreads) {
            // Columns past the end repeat the last point (no row minimum changes; not stored).
            const float3 p = place(Y, tfs, min(t0 + uint32_t(j), Y.count - 1));
            ys[j] = make_float4(p.x, p.y, p.z, 0.0f);
        }
        __syncthreads();
        // Two Y points a step, two X rows an inner step: 4 distances feed 4 minima (2 row, 2
        // column) in 4 three-input instructions.
#pragma unroll 1
        for (int j = 0; j < kTile; j += 2) {
            const float4 y0 = ys[j], y1 = ys[j + 1];  // the same address across the warp: a broadcast
            unsigned c0 = kFltMaxBits, c1 = kFltMaxBits;
#pragma unroll
            for (int k = 0; k < kRows; k += 2) {
                const unsigned a0 = dist2_bits(qx[k], qy[k], qz[k], y0), a1 = dist2_bits(qx[k], qy[k], qz[k], y1);
                const unsigned b0 = dist2_bits(qx[k + 1], qy[k + 1], qz[k + 1], y0),
                               b1 = dist2_bits(qx[k + 1], qy[k + 1], qz[k + 1], y1);
                rmin[k] = min3<kDpx>(rmin[k], a0, a1);
                rmin[k + 1] = min3<kDpx>(rmin[k + 1], b0, b1);
                c0 = min3<kDpx>(c0, a0, b0);
                c1 = min3<kDpx>(c1, a1, b1);
            }
            const unsigned w0 = __reduce_min_sync(0xffffffffu, c0), w1 = __reduce_min_sync(0xffffffffu, c1);
            if (lane == 0) cm[warp][j] = w0, cm[warp][j + 1] = w1;
        }
        __syncthreads();
        for (int j = tid; j < kTile; j += kThreads) {
            if (t0 + uint32_t(j) >= Y.count) continue;
            unsigned m = cm[0][j];
#pragma unroll
            for (int w = 1; w < kWarps; ++w) m = min(m, cm[w][j]);
            atomicMin(cmin + t0 + j, m);
        }
    }

    double s = 0.0;
#pragma unroll
    for (int k = 0; k < kRows; ++k)
        if (row0 + uint32_t(k * kThreads + tid) < X.count) s += double(__uint_as_float(rmin[k]));
    s = block_sum(s, red);
    if (tid == 0) rowsum[size_t(pl) * max_chunks + blockIdx.y] = s;
}

__global__ void __launch_bounds__(kFinishThreads) chamfer_finish_kernel(
    const ChamferCloud* __restrict__ clouds, const ChamferPair* __restrict__ pairs, uint32_t pair_base,
    const uint64_t* __restrict__ col_offset, const unsigned* __restrict__ colmin, const double* __restrict__ rowsum,
    uint32_t max_chunks, double* __restrict__ out) {
    __shared__ double red[kFinishThreads / 32];
    const uint32_t pl = blockIdx.x;
    const ChamferPair pr = pairs[pair_base + pl];
    const ChamferCloud X = clouds[pr.x], Y = clouds[pr.y];
    const unsigned* cmin = colmin + col_offset[pl];
    double s = 0.0;
    for (uint32_t j = threadIdx.x; j < Y.count; j += kFinishThreads) s += double(__uint_as_float(cmin[j]));
    s = block_sum(s, red);
    if (threadIdx.x == 0) {
        double r = 0.0;
        const uint32_t chunks = (X.count + kRowsPerBlock - 1) / kRowsPerBlock;
        for (uint32_t k = 0; k < chunks; ++k) r += rowsum[size_t(pl) * max_chunks + k];
        out[pair_base + pl] = r / double(X.count) + s / double(Y.count);
    }
}

struct Group {
    uint32_t first = 0, count = 0, max_chunks = 0;
    size_t col_floats = 0;
};

}  // namespace

struct ChamferGpu::Impl {
    DeviceBuffer clouds, tfs, pairs, col_offset, colmin, rowsum, out;
    std::vector<Group> groups;
    size_t n_pairs = 0;
    cudaStream_t stream = nullptr;
    bool dpx_minima = true;
};

ChamferGpu::ChamferGpu() : impl_(std::make_unique<Impl>()) {}
ChamferGpu::~ChamferGpu() = default;

void ChamferGpu::set(const std::vector<ChamferCloud>& clouds, const std::vector<PlaceTransform>& tfs,
                     const std::vector<ChamferPair>& pairs) {
    validate_chamfer_batch(clouds, tfs.size(), pairs);
    Impl& m = *impl_;
    m.groups.clear();
    m.n_pairs = pairs.size();
    // Launch groups: consecutive pairs whose column minima fit the scratch together.
    std::vector<uint64_t> offs(pairs.size());
    size_t max_col = 0, max_rows = 0;
    Group g;
    for (uint32_t i = 0; i < pairs.size(); ++i) {
        const ChamferCloud& x = clouds[pairs[i].x];
        const size_t ny = clouds[pairs[i].y].count;
        if (g.count > 0 && (g.col_floats + ny > kScratchFloats || g.count == kMaxGroupPairs)) {
            m.groups.push_back(g);
            g = Group{i, 0, 0, 0};
        }
        offs[i] = g.col_floats;
        g.col_floats += ny;
        g.count += 1;
        g.max_chunks = std::max(g.max_chunks, (x.count + kRowsPerBlock - 1) / kRowsPerBlock);
        max_col = std::max(max_col, g.col_floats);
        max_rows = std::max(max_rows, size_t(g.count) * g.max_chunks);
    }
    if (g.count > 0) m.groups.push_back(g);
    if (clouds.size()) {
        m.clouds.reserve(clouds.size() * sizeof(ChamferCloud));
        m.clouds.upload(clouds.data(), clouds.size() * sizeof(ChamferCloud));
    }
    if (tfs.size()) {
        m.tfs.reserve(tfs.size() * sizeof(PlaceTransform));
        m.tfs.upload(tfs.data(), tfs.size() * sizeof(PlaceTransform));
    }
    if (pairs.empty()) return;
    m.pairs.reserve(pairs.size() * sizeof(ChamferPair));
    m.pairs.upload(pairs.data(), pairs.size() * sizeof(ChamferPair));
    m.col_offset.reserve(offs.size() * sizeof(uint64_t));
    m.col_offset.upload(offs.data(), offs.size() * sizeof(uint64_t));
    m.colmin.reserve(max_col * sizeof(unsigned));
    m.rowsum.reserve(max_rows * sizeof(double));
    m.out.reserve(pairs.size() * sizeof(double));
}

void ChamferGpu::set_dpx_minima(bool on) { impl_->dpx_minima = on; }

void ChamferGpu::launch() {
    Impl& m = *impl_;
    for (const Group& g : m.groups) {
        // 0x7f7f7f7f is a float of 3.4e38: above any distance of normalised clouds.
        CADMATE_CUDA_CHECK(cudaMemsetAsync(m.colmin.data(), 0x7f, g.col_floats * sizeof(unsigned), m.stream));
        const dim3 grid(g.count, g.max_chunks);
        auto* kernel = m.dpx_minima ? chamfer_fused_kernel<true> : chamfer_fused_kernel<false>;
        kernel<<<grid, kThreads, 0, m.stream>>>(m.clouds.as<ChamferCloud>(), m.tfs.as<PlaceTransform>(),
                                                m.pairs.as<ChamferPair>(), g.first, m.col_offset.as<uint64_t>() + g.first,
                                                m.colmin.as<unsigned>(), m.rowsum.as<double>(), g.max_chunks);
        CADMATE_CUDA_CHECK_LAUNCH("chamfer_fused_kernel");
        chamfer_finish_kernel<<<g.count, kFinishThreads, 0, m.stream>>>(
            m.clouds.as<ChamferCloud>(), m.pairs.as<ChamferPair>(), g.first, m.col_offset.as<uint64_t>() + g.first,
            m.colmin.as<unsigned>(), m.rowsum.as<double>(), g.max_chunks, m.out.as<double>());
        CADMATE_CUDA_CHECK_LAUNCH("chamfer_finish_kernel");
    }
}

std::vector<double> ChamferGpu::results() {
    Impl& m = *impl_;
    CADMATE_CUDA_CHECK(cudaStreamSynchronize(m.stream));
    std::vector<double> out(m.n_pairs);
    if (!out.empty()) m.out.download(out.data(), out.size() * sizeof(double));
    return out;
}

double ChamferGpu::time_ms(int reps) {
    Impl& m = *impl_;
    launch();
    CADMATE_CUDA_CHECK(cudaStreamSynchronize(m.stream));
    cudaEvent_t a, b;
    CADMATE_CUDA_CHECK(cudaEventCreate(&a));
    CADMATE_CUDA_CHECK(cudaEventCreate(&b));
    CADMATE_CUDA_CHECK(cudaEventRecord(a, m.stream));
    for (int i = 0; i < reps; ++i) launch();
    CADMATE_CUDA_CHECK(cudaEventRecord(b, m.stream));
    CADMATE_CUDA_CHECK(cudaEventSynchronize(b));
    float ms = 0.0f;
    CADMATE_CUDA_CHECK(cudaEventElapsedTime(&ms, a, b));
    cudaEventDestroy(a);
    cudaEventDestroy(b);
    return double(ms) / std::max(reps, 1);
}

std::vector<double> chamfer_batch_gpu(const std::vector<ChamferCloud>& clouds,
                                      const std::vector<PlaceTransform>& transforms,
                                      const std::vector<ChamferPair>& pairs) {
    ChamferGpu k;
    k.set(clouds, transforms, pairs);
    k.launch();
    return k.results();
}

}  // namespace cadmate::gpu
