// GPU trajectory sweeps: pose integration, then the pair tests of every (checked pose, other
// part) item of the batch in rounds of conservative advancement.
//
// Shapes: M moves, P = sum of their dense pose counts, I = sum over moves of poses x others.
//   integrate:  M threads   -> P PoseDesc (pose, s, step, cumulative displacement)
//   select:     P threads   -> worklist of unresolved items whose pose index is a multiple of
//                              the round's stride and that precede the move's first known hit
//   test:       persistent threads pulling worklist items from an atomic counter (one slow
//               contact test does not hold up a block); hd::test_pair per item, or
//               hd::test_pair_shallow_surfaces where a chunk certificate covers the item
//   cover:      one thread per item tested clear: marks the same part's items at poses whose
//               displacement from it is below the proven clearance (P is 1-Lipschitz)
//   certify:    for the C items a full test cleared in or near contact (clearance <
//               hd::kChunkBelowSteps steps), hd::surfaces_shallow_over_chunk over the poses up
//               to the next one of the round's stride (same action); where it holds, those items
//               need only the shallow verdict (the CPU sweep's chunk certificates,
//               sweep/hd/hd_chunk_certificate.hpp). In four kernels, so that one certificate's
//               walk over a large contact does not hold the round on one thread:
//               cert_motion (C threads -> C motions), expand (C threads -> up to 2 C (split + 1)
//               walk entries, hd::expand_chunk_walk), pieces (persistent threads, one entry
//               each, hd::run_chunk_walk; a failed one fails its certificate), mark (C threads)
// Rounds use strides 1024, 256, 64, 16, 4, 1 (GpuSweepTuning), so after the last every item
// before the first hit is tested or proven clear: the first hit (lowest pose, then lowest
// part) is the dense sweep's. A shallow verdict is the full test's at those poses, so the
// certificates change no result.
#include <cuda_runtime.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_buffer.hpp"
#include "device/device_cache.hpp"
#include "kernels/sweep/gpu_sweep.hpp"
#include "sweep/hd/hd_chunk_certificate.hpp"
#include "sweep/hd/hd_pair_test.hpp"
#include "sweep/chunk_certificate.hpp"
#include "sweep/cpu_move_pool.hpp"
#include "sweep/pair_test.hpp"

namespace cadmate::gpu {
namespace {

constexpr int kTestThreads = 64;
constexpr uint32_t kMaxCertSplit = 64;  // GpuSweepTuning::cert_split's bound (the expansion's local list)
constexpr uint32_t kMaxPairSplit = hd::kPairPieceCap - 1;  // GpuSweepTuning::pair_split's bound
constexpr unsigned long long kNoHit = ~0ull;
// kShallow: a chunk certificate covers the item (still to test, with the shallow test only).
enum : uint8_t { kUnknown = 0, kClear = 1, kHit = 2, kShallow = 3 };

// Device-side counters of one round; *_ns: time spent in items (%globaltimer), summed and
// the largest one.
struct RoundCounters {
    unsigned int work_count, next, cert_count, piece_count, piece_next, deferred_count, deferred_pieces;
    unsigned int pair_piece_count, pair_piece_next, pair_deferred, pair_pieces_total;
    unsigned long long pair_piece_max_ns;
    unsigned long long patches, shallow_tests, chunk_tries, chunks_proven;
    unsigned long long test_ns, test_max_ns, piece_ns, piece_max_ns;
};

std::mutex g_tuning_mutex;
GpuSweepTuning g_tuning;
bool g_tuning_set = false;  // false: CADMATE_GPU_SWEEP_TUNING not looked at yet

// ---------------------------------------------------------------------------------------
// Kernels

__global__ void count_poses_kernel(const hd::MoveDesc* moves, uint32_t n, const double* actions, double step,
                                   uint32_t* counts) {
    const uint32_t m = blockIdx.x * blockDim.x + threadIdx.x;
    if (m < n) counts[m] = hd::move_pose_count(moves[m], actions, step);
}

__global__ void integrate_kernel(const hd::MoveDesc* moves, uint32_t n, const double* actions, double step,
                                 hd::PoseDesc* poses) {
    const uint32_t m = blockIdx.x * blockDim.x + threadIdx.x;
    if (m < n) hd::integrate_move(moves[m], m, actions, step, poses);
}

__device__ inline unsigned long long hit_key(uint32_t local, uint32_t slot) {
    return (static_cast<unsigned long long>(local) << 16) | slot;
}

// The status slot of (pose pd of move m, other part `slot`): a move's items are pose-major.
__device__ inline unsigned long long item_index(const unsigned long long* item_base, const hd::PoseDesc& pd,
                                                const hd::MoveDesc& m, uint32_t slot) {
    return item_base[pd.move] + static_cast<unsigned long long>(pd.local) * m.num_others + slot;
}

__global__ void select_kernel(const hd::PoseDesc* poses, uint32_t num_poses, const hd::MoveDesc* moves,
                              const unsigned long long* item_base, const uint8_t* status,
                              const unsigned long long* first_hit, uint32_t stride, uint2* work,
                              unsigned int* work_count) {
    const uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p >= num_poses) return;
    const hd::PoseDesc& pd = poses[p];
    if (pd.local % stride != 0) return;
    const hd::MoveDesc& m = moves[pd.move];
    const unsigned long long base = item_index(item_base, pd, m, 0);
    const unsigned long long hit = first_hit[pd.move];
    for (uint32_t j = 0; j < m.num_others; ++j) {
        const uint8_t st = status[base + j];
        if ((st != kUnknown && st != kShallow) || hit_key(pd.local, j) >= hit) continue;
        const unsigned int w = atomicAdd(work_count, 1u);
        work[w] = make_uint2(p, j);
    }
}

// What a test of worklist entry i found, recorded for the later kernels: a hit (its depth,
// the move's first hit), or clear (its clearance, and a certificate try in or near contact).
__device__ void record_item(unsigned int i, const PairResult& r, bool shallow, bool chunks, const hd::PoseDesc& pd,
                            unsigned long long item, unsigned long long key, RoundCounters* rc, uint8_t* status,
                            double* depth, double* clearance, unsigned long long* first_hit, unsigned int* certs) {
    if (chunks && !shallow && !r.collide && r.clearance < hd::kChunkBelowSteps * pd.step)
        certs[atomicAdd(&rc->cert_count, 1u)] = i;
    if (r.collide) {
        depth[item] = r.depth;
        status[item] = kHit;
        atomicMin(&first_hit[pd.move], key);
    } else {
        status[item] = kClear;
        clearance[i] = r.clearance;
    }
}

// MinBlocks: blocks of kTestThreads an SM must hold (1: the compiler's choice, 255 registers
// a thread; 8: at most 128, more warps to hide latency with, more spills); GpuSweepTuning.
// A full test still running defer_ns after it started gives up and goes on `deferred` (the
// host runs it on the CPU's cores: one slow contact test must not hold the round; 0: never).
template <int MinBlocks>
__global__ void __launch_bounds__(kTestThreads, MinBlocks) test_kernel(const uint2* work, unsigned int n, RoundCounters* rc,
                                                            const hd::PoseDesc* poses, const hd::MoveDesc* moves,
                                                            const hd::OtherDesc* others, const hd::GeomView* geoms,
                                                            const unsigned long long* item_base, double eps,
                                                            bool chunks, unsigned long long defer_ns,
                                                            uint8_t* status, double* depth, double* clearance,
                                                            unsigned long long* first_hit, unsigned int* certs,
                                                            unsigned int* deferred) {
    unsigned long long my_patches = 0, my_shallow = 0, my_ns = 0, my_max_ns = 0;
    for (unsigned int i = atomicAdd(&rc->next, 1u); i < n; i = atomicAdd(&rc->next, 1u)) {
        const unsigned long long t0 = hd::device_clock_ns();
        const uint2 w = work[i];
        const hd::PoseDesc& pd = poses[w.x];
        const hd::MoveDesc& m = moves[pd.move];
        const unsigned long long key = hit_key(pd.local, w.y);
        clearance[i] = 0;
        if (key >= first_hit[pd.move]) continue;  // a hit found this round comes earlier
        const hd::OtherDesc& o = others[m.first_other + w.y];
        PairTolerance tol = sweep_tolerance(eps, pd.step);
        tol.deadline_ns = defer_ns ? t0 + defer_ns : 0;
        const hd::Rigid T = hd::pose_rigid(pd.pose);
        const unsigned long long item = item_index(item_base, pd, m, w.y);
        const bool shallow = status[item] == kShallow;
        const PairResult r = shallow ? hd::test_pair_shallow_surfaces(geoms[m.moving_geom], T, geoms[o.geom], o.T, tol)
                                     : hd::test_pair(geoms[m.moving_geom], T, geoms[o.geom], o.T, tol);
        my_patches += r.patches;
        my_shallow += shallow;
        if (r.aborted)
            deferred[atomicAdd(&rc->deferred_count, 1u)] = i;
        else
            record_item(i, r, shallow, chunks, pd, item, key, rc, status, depth, clearance, first_hit, certs);
        const unsigned long long dt = hd::device_clock_ns() - t0;
        my_ns += dt;
        my_max_ns = dt > my_max_ns ? dt : my_max_ns;
    }
    atomicAdd(&rc->patches, my_patches);
    atomicAdd(&rc->shallow_tests, my_shallow);
    atomicAdd(&rc->test_ns, my_ns);
    atomicMax(&rc->test_max_ns, my_max_ns);
}

// A deferred test's verdict, computed on the CPU (the same hd::test_pair, without deadline).
struct DeferredResult {
    unsigned int i;  // worklist entry
    PairResult r;
};

__global__ void apply_deferred_kernel(const DeferredResult* results, unsigned int n, const uint2* work, RoundCounters* rc,
                                      const hd::PoseDesc* poses, const hd::MoveDesc* moves,
                                      const unsigned long long* item_base, bool chunks, uint8_t* status, double* depth,
                                      double* clearance, unsigned long long* first_hit, unsigned int* certs) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const DeferredResult& d = results[k];
    const uint2 w = work[d.i];
    const hd::PoseDesc& pd = poses[w.x];
    const hd::MoveDesc& m = moves[pd.move];
    const unsigned long long item = item_index(item_base, pd, m, w.y);
    record_item(d.i, d.r, false, chunks, pd, item, hit_key(pd.local, w.y), rc, status, depth, clearance, first_hit, certs);
}

// Full tests split into pieces (GpuSweepTuning::pair_split > 0), for the worklist entries
// [i0, i1): split, pieces, combine. An entry's pieces are contiguous (direction 0's, then
// direction 1's, each in the walk's order), so the piece index orders them as
// hd::combine_pair_pieces reads them.
struct ItemSplit {
    hd::PairSplit sp;
    uint32_t first_piece;
};

struct PairPiece {
    uint32_t i;  // worklist entry
    uint32_t direction;
    hd::PairEntry entry;
};

// waiting[i]: 1 when entry i's verdict waits for its pieces (combine_kernel records it).
__device__ inline PairTolerance item_tolerance(double eps, const hd::PoseDesc& pd) { return sweep_tolerance(eps, pd.step); }

__global__ void split_kernel(const uint2* work, unsigned int i0, unsigned int i1, RoundCounters* rc,
                             const hd::PoseDesc* poses, const hd::MoveDesc* moves, const hd::OtherDesc* others,
                             const hd::GeomView* geoms, const unsigned long long* item_base, double eps, bool chunks,
                             uint32_t split, uint8_t* status, double* depth, double* clearance,
                             unsigned long long* first_hit, unsigned int* certs, ItemSplit* splits, PairPiece* pieces,
                             uint8_t* waiting) {
    const unsigned int i = i0 + blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= i1) return;
    waiting[i] = 0;
    clearance[i] = 0;
    const uint2 w = work[i];
    const hd::PoseDesc& pd = poses[w.x];
    const hd::MoveDesc& m = moves[pd.move];
    const unsigned long long key = hit_key(pd.local, w.y);
    if (key >= first_hit[pd.move]) return;
    const hd::OtherDesc& o = others[m.first_other + w.y];
    const PairTolerance tol = item_tolerance(eps, pd);
    const hd::Rigid T = hd::pose_rigid(pd.pose);
    const unsigned long long item = item_index(item_base, pd, m, w.y);
    const hd::GeomView &X = geoms[m.moving_geom], &Y = geoms[o.geom];
    if (status[item] == kShallow) {  // cheap: no walk to split
        const PairResult r = hd::test_pair_shallow_surfaces(X, T, Y, o.T, tol);
        atomicAdd(&rc->shallow_tests, 1ull);
        record_item(i, r, true, chunks, pd, item, key, rc, status, depth, clearance, first_hit, certs);
        return;
    }
    hd::PairEntry entries[2 * (kMaxPairSplit + 1)];
    ItemSplit is;
    hd::split_pair_test(X, T, Y, o.T, tol, split, split + 1, entries, &is.sp);
    const uint32_t n = is.sp.decided ? 0 : is.sp.count[0] + is.sp.count[1];
    if (n == 0) {  // decided by the prelude or the expansion alone
        const hd::PieceResult* const none[2] = {nullptr, nullptr};
        record_item(i, hd::combine_pair_pieces(is.sp, none, tol), false, chunks, pd, item, key, rc, status, depth,
                    clearance, first_hit, certs);
        return;
    }
    is.first_piece = atomicAdd(&rc->pair_piece_count, n);
    for (uint32_t d = 0, at = is.first_piece; d < 2; ++d)
        for (uint32_t k = 0; k < is.sp.count[d]; ++k) pieces[at++] = PairPiece{i, d, entries[d * (split + 1) + k]};
    splits[i] = is;
    waiting[i] = 1;
}

// collided[i]: the lowest piece of entry i found colliding (UINT_MAX: none yet); a piece
// after it is not run (combine_pair_pieces stops there). A piece still running defer_ns
// after it started gives up and goes on `deferred` (0: never).
template <int MinBlocks>
__global__ void __launch_bounds__(kTestThreads, MinBlocks) pair_piece_kernel(
    const PairPiece* pieces, unsigned int np, RoundCounters* rc, const ItemSplit* splits, const uint2* work,
    const hd::PoseDesc* poses, const hd::MoveDesc* moves, const hd::OtherDesc* others, const hd::GeomView* geoms,
    double eps, unsigned long long defer_ns, const unsigned long long* first_hit, hd::PieceResult* results,
    unsigned int* collided, unsigned int* deferred) {
    unsigned long long my_patches = 0, my_max_ns = 0;
    for (unsigned int p = atomicAdd(&rc->pair_piece_next, 1u); p < np; p = atomicAdd(&rc->pair_piece_next, 1u)) {
        const PairPiece pc = pieces[p];
        const uint2 w = work[pc.i];
        const hd::PoseDesc& pd = poses[w.x];
        if (hit_key(pd.local, w.y) >= *static_cast<const volatile unsigned long long*>(&first_hit[pd.move])) continue;
        if (*static_cast<volatile unsigned int*>(&collided[pc.i]) < p) continue;
        const hd::MoveDesc& m = moves[pd.move];
        const hd::OtherDesc& o = others[m.first_other + w.y];
        const unsigned long long t0 = hd::device_clock_ns();
        PairTolerance tol = item_tolerance(eps, pd);
        tol.deadline_ns = defer_ns ? t0 + defer_ns : 0;
        const hd::PieceResult r = hd::run_pair_piece(geoms[m.moving_geom], geoms[o.geom], splits[pc.i].sp, tol,
                                                     int(pc.direction), pc.entry);
        my_patches += r.patches;
        if (r.aborted) {
            deferred[atomicAdd(&rc->pair_deferred, 1u)] = p;
        } else {
            results[p] = r;
            if (r.collide) atomicMin(&collided[pc.i], p);
        }
        const unsigned long long dt = hd::device_clock_ns() - t0;
        my_max_ns = dt > my_max_ns ? dt : my_max_ns;
    }
    atomicAdd(&rc->patches, my_patches);
    atomicMax(&rc->pair_piece_max_ns, my_max_ns);
}

// A deferred piece, for the host: the piece, its entry's split, pose and parts.
struct DeferredPairPiece {
    unsigned int p;
    PairPiece piece;
    hd::PairSplit sp;
    hd::PoseDesc pose;
    uint32_t moving_geom, other_geom;
};

__global__ void gather_pair_pieces_kernel(const unsigned int* deferred, unsigned int n, const PairPiece* pieces,
                                          const ItemSplit* splits, const uint2* work, const hd::PoseDesc* poses,
                                          const hd::MoveDesc* moves, const hd::OtherDesc* others,
                                          DeferredPairPiece* out) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const unsigned int p = deferred[k];
    const PairPiece pc = pieces[p];
    const uint2 w = work[pc.i];
    const hd::PoseDesc& pd = poses[w.x];
    const hd::MoveDesc& m = moves[pd.move];
    out[k] = DeferredPairPiece{p, pc, splits[pc.i].sp, pd, m.moving_geom, others[m.first_other + w.y].geom};
}

// The host's results of deferred pieces (abandon: their entries wait no more: unresolved).
struct HostPieceResult {
    unsigned int p;
    hd::PieceResult r;
};

__global__ void apply_pair_pieces_kernel(const HostPieceResult* in, unsigned int n, bool abandon,
                                         const PairPiece* pieces, hd::PieceResult* results, uint8_t* waiting) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    if (abandon)
        waiting[pieces[in[k].p].i] = 0;
    else
        results[in[k].p] = in[k].r;
}

__global__ void combine_kernel(const uint2* work, unsigned int i0, unsigned int i1, RoundCounters* rc,
                               const hd::PoseDesc* poses, const hd::MoveDesc* moves,
                               const unsigned long long* item_base, double eps, bool chunks, const ItemSplit* splits,
                               const hd::PieceResult* results, const uint8_t* waiting, uint8_t* status, double* depth,
                               double* clearance, unsigned long long* first_hit, unsigned int* certs) {
    const unsigned int i = i0 + blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= i1 || !waiting[i]) return;
    const uint2 w = work[i];
    const hd::PoseDesc& pd = poses[w.x];
    const hd::MoveDesc& m = moves[pd.move];
    const unsigned long long key = hit_key(pd.local, w.y);
    if (key >= first_hit[pd.move]) return;  // a hit this round comes earlier: some pieces were not run
    const ItemSplit& is = splits[i];
    const hd::PieceResult* const by_direction[2] = {results + is.first_piece, results + is.first_piece + is.sp.count[0]};
    const unsigned long long item = item_index(item_base, pd, m, w.y);
    record_item(i, hd::combine_pair_pieces(is.sp, by_direction, item_tolerance(eps, pd)), false, chunks, pd, item, key,
                rc, status, depth, clearance, first_hit, certs);
}

__global__ void cover_kernel(const uint2* work, unsigned int n, const double* clearance, const hd::PoseDesc* poses,
                             const hd::MoveDesc* moves, const unsigned long long* item_base, uint8_t* status) {
    const unsigned int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const double c = clearance[i];
    if (!(c > 0)) return;
    const uint2 w = work[i];
    const hd::PoseDesc& pd = poses[w.x];
    const hd::MoveDesc& m = moves[pd.move];
    const unsigned long long base = item_base[pd.move] + w.y;
    const uint32_t first = m.first_pose, last = m.first_pose + m.num_poses;  // [first, last)
    // Same proof as the CPU's budgets: a pose whose displacement from the tested one is below
    // the clearance keeps max(P, D) < eps - delta.
    for (uint32_t q = w.x + 1; q < last && poses[q].cum - pd.cum < c; ++q) {
        uint8_t& s = status[base + static_cast<unsigned long long>(q - first) * m.num_others];
        if (s == kUnknown || s == kShallow) s = kClear;
    }
    for (uint32_t q = w.x; q > first && pd.cum - poses[q - 1].cum < c; --q) {
        uint8_t& s = status[base + static_cast<unsigned long long>(q - 1 - first) * m.num_others];
        if (s == kUnknown || s == kShallow) s = kClear;
    }
}

// Chunk certificates for the items a full test cleared in or near contact (certs[0..n) index
// the round's worklist): the poses after the item's, up to the next one of the round's stride
// and within its action, are proven shallow at once; their unresolved items become kShallow.
// A certificate c is X = geoms[pair[c].x] against Y = geoms[pair[c].y] over motions[c];
// failed[c] != 0: no proof (set by any piece; none to try when q1[c] == 0).
struct CertPiece {
    uint32_t cert, direction;
    hd::WalkEntry entry;
};

__global__ void cert_motion_kernel(const uint2* work, const unsigned int* certs, unsigned int n, RoundCounters* rc,
                                   uint32_t stride, const hd::PoseDesc* poses, const hd::MoveDesc* moves,
                                   const hd::OtherDesc* others, const double* actions, hd::ChunkMotion* motions,
                                   uint2* pair, uint32_t* q1_out, uint32_t* move_out, unsigned int* failed) {
    const unsigned int c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= n) return;
    q1_out[c] = 0;
    failed[c] = 1;
    const uint2 w = work[certs[c]];
    const hd::PoseDesc& pd = poses[w.x];
    move_out[c] = pd.move;
    const hd::MoveDesc& m = moves[pd.move];
    const uint32_t last = m.first_pose + m.num_poses - 1;
    uint32_t q1 = w.x + stride < last ? w.x + stride : last;
    while (q1 > w.x && poses[q1].action != pd.action) --q1;
    if (q1 <= w.x) return;
    // The action's start pose, accumulated as pose integration does.
    double start[6];
    for (int i = 0; i < 6; ++i) start[i] = m.start[i];
    for (uint32_t a = 0; a < pd.action; ++a)
        for (int i = 0; i < 6; ++i) start[i] = start[i] + actions[6 * size_t(m.first_action + a) + i];
    const double* act = actions + 6 * size_t(m.first_action + pd.action);
    const hd::OtherDesc& o = others[m.first_other + w.y];
    motions[c] = hd::chunk_motion(o.T, start, act, pd.s, poses[q1].s, m.radius);
    pair[c] = make_uint2(m.moving_geom, o.geom);
    q1_out[c] = q1;
    failed[c] = 0;
    atomicAdd(&rc->chunk_tries, 1ull);
}

// One thread a certificate: each direction's walk split into up to split + 1 entries.
__global__ void expand_kernel(const hd::ChunkMotion* motions, const uint2* pair, unsigned int n,
                              const hd::GeomView* geoms, double eps, uint32_t split, unsigned int* failed,
                              CertPiece* pieces, unsigned int* piece_count) {
    const unsigned int c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= n || failed[c]) return;
    const hd::GeomView &X = geoms[pair[c].x], &Y = geoms[pair[c].y];
    if (!hd::chunk_certificate_applies(X, Y)) {
        failed[c] = 1;
        return;
    }
    hd::WalkEntry e[kMaxCertSplit + 1];
    for (uint32_t dir = 0; dir < 2; ++dir) {
        uint32_t count = 0;
        if (!hd::expand_chunk_walk(int(dir), X, Y, motions[c], eps, split, e, &count)) {
            failed[c] = 1;
            return;
        }
        const unsigned int at = atomicAdd(piece_count, count);
        for (uint32_t k = 0; k < count; ++k) pieces[at + k] = CertPiece{c, dir, e[k]};
    }
}

// A piece still running defer_ns after it started gives up and goes on `deferred` (the
// host runs it on the CPU; 0: never), as test_kernel's tests do.
template <int MinBlocks>
__global__ void __launch_bounds__(kTestThreads, MinBlocks) piece_kernel(const CertPiece* pieces, unsigned int n,
                                                             RoundCounters* rc, const hd::ChunkMotion* motions,
                                                             const uint2* pair, const hd::GeomView* geoms,
                                                             double eps, unsigned long long defer_ns,
                                                             unsigned int* failed, unsigned int* deferred) {
    unsigned long long my_ns = 0, my_max_ns = 0;
    for (unsigned int i = atomicAdd(&rc->piece_next, 1u); i < n; i = atomicAdd(&rc->piece_next, 1u)) {
        const CertPiece p = pieces[i];
        // Another piece already refused it: nothing this one finds changes that.
        if (*static_cast<volatile unsigned int*>(&failed[p.cert])) continue;
        const unsigned long long t0 = hd::device_clock_ns();
        hd::Deadline deadline{defer_ns ? t0 + defer_ns : 0};
        const bool holds = hd::run_chunk_walk(int(p.direction), geoms[pair[p.cert].x], geoms[pair[p.cert].y],
                                              motions[p.cert], eps, p.entry, &deadline);
        if (deadline.passed)
            deferred[atomicAdd(&rc->deferred_pieces, 1u)] = i;
        else if (!holds)
            atomicExch(&failed[p.cert], 1u);
        const unsigned long long dt = hd::device_clock_ns() - t0;
        my_ns += dt;
        my_max_ns = dt > my_max_ns ? dt : my_max_ns;
    }
    atomicAdd(&rc->piece_ns, my_ns);
    atomicMax(&rc->piece_max_ns, my_max_ns);
}

// The deferred pieces with their certificates' motions, parts and moves (cert_move: null
// where the certificates belong to no move of a sweep), for the host.
struct DeferredPiece {
    CertPiece piece;
    hd::ChunkMotion motion;
    uint2 pair;
    uint32_t move;
};

__global__ void gather_pieces_kernel(const unsigned int* deferred, unsigned int n, const CertPiece* pieces,
                                     const hd::ChunkMotion* motions, const uint2* pair, const uint32_t* cert_move,
                                     DeferredPiece* out) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const CertPiece p = pieces[deferred[k]];
    out[k] = DeferredPiece{p, motions[p.cert], pair[p.cert], cert_move ? cert_move[p.cert] : 0u};
}

// Moves the CPU has claimed (CpuMovePool): a first hit at key 0 precedes every item, so no
// round selects or tests theirs again (the host takes their results from the CPU).
__global__ void drop_moves_kernel(const uint32_t* moves, unsigned int n, unsigned long long* first_hit) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n) first_hit[moves[k]] = 0;
}

__global__ void fail_kernel(const unsigned int* certs, unsigned int n, unsigned int* failed) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n) failed[certs[k]] = 1;
}

__global__ void mark_kernel(const uint2* work, const unsigned int* certs, unsigned int n, RoundCounters* rc,
                            const hd::PoseDesc* poses, const hd::MoveDesc* moves,
                            const unsigned long long* item_base, const uint32_t* q1, const unsigned int* failed,
                            uint8_t* status) {
    const unsigned int c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= n || failed[c]) return;
    atomicAdd(&rc->chunks_proven, 1ull);
    const uint2 w = work[certs[c]];
    const hd::MoveDesc& m = moves[poses[w.x].move];
    const unsigned long long base = item_base[poses[w.x].move] + w.y;
    for (uint32_t q = w.x + 1; q <= q1[c]; ++q) {
        uint8_t& s = status[base + static_cast<unsigned long long>(q - m.first_pose) * m.num_others];
        if (s == kUnknown) s = kShallow;
    }
}

// A move's first colliding (pose, other part), its depth and the pose itself (action, s):
// everything the contact record needs, gathered in one pass so the host downloads one array
// instead of one pose per colliding move.
struct HitInfo {
    unsigned long long key;
    double depth;
    hd::PoseDesc pose;
};

__global__ void gather_hits_kernel(const unsigned long long* first_hit, uint32_t n, const hd::MoveDesc* moves,
                                   const unsigned long long* item_base, const double* depth,
                                   const hd::PoseDesc* poses, HitInfo* out) {
    const uint32_t m = blockIdx.x * blockDim.x + threadIdx.x;
    if (m >= n) return;
    const unsigned long long key = first_hit[m];
    out[m].key = key;
    out[m].depth = 0;
    if (key == kNoHit) return;
    const uint32_t local = uint32_t(key >> 16), slot = uint32_t(key & 0xffff);
    out[m].depth = depth[item_base[m] + static_cast<unsigned long long>(local) * moves[m].num_others + slot];
    out[m].pose = poses[moves[m].first_pose + local];
}

// The deferred entries' work items and poses, for the host.
struct DeferredItem {
    uint2 w;
    hd::PoseDesc pose;
};

__global__ void gather_deferred_kernel(const unsigned int* deferred, unsigned int n, const uint2* work,
                                       const hd::PoseDesc* poses, DeferredItem* out) {
    const unsigned int k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    out[k].w = work[deferred[k]];
    out[k].pose = poses[out[k].w.x];
}

// ---------------------------------------------------------------------------------------
// Device geometry (uploaded once per part, cached across batches)

struct DeviceGeometry {
    std::weak_ptr<const PartGeometry> source;  // the host geometry it was made from
    DeviceBuffer v, tri, normal, vertex_normal, edge_normal, vertex_reliable, edge_reliable, nodes, prims, moments, slabs, deep,
        boundary, clusters;
    hd::GeomView view;  // device pointers
    size_t bytes = 0;
};

template <class T>
DeviceBuffer upload_vector(const std::vector<T>& v, size_t& bytes) {
    bytes += v.size() * sizeof(T);
    return DeviceBuffer::from(v);
}

std::shared_ptr<const DeviceGeometry> upload_geometry(const std::shared_ptr<const PartGeometry>& g) {
    auto d = std::make_shared<DeviceGeometry>();
    d->source = g;
    d->view = view(*g);  // counts, flags and box; pointers replaced below
    size_t b = 0;
    d->v = upload_vector(g->v, b);
    d->tri = upload_vector(g->tri, b);
    d->normal = upload_vector(g->normal, b);
    d->vertex_normal = upload_vector(g->vertex_normal, b);
    d->edge_normal = upload_vector(g->edge_normal, b);
    d->vertex_reliable = upload_vector(g->vertex_reliable, b);
    d->edge_reliable = upload_vector(g->edge_reliable, b);
    d->nodes = upload_vector(g->bvh.nodes, b);
    d->prims = upload_vector(g->bvh.prims, b);
    d->moments = upload_vector(g->moments, b);
    d->slabs = upload_vector(g->slabs, b);
    d->deep = upload_vector(g->deep, b);
    d->boundary = upload_vector(g->boundary, b);
    d->clusters = upload_vector(g->boundary_clusters, b);
    d->view.v = d->v.as<const hd::V3>();
    d->view.tri = d->tri.as<const hd::Tri3>();
    d->view.normal = d->normal.as<const hd::V3>();
    d->view.vertex_normal = d->vertex_normal.as<const hd::V3>();
    d->view.edge_normal = d->edge_normal.as<const hd::V3>();
    d->view.vertex_reliable = d->vertex_reliable.as<const uint8_t>();
    d->view.edge_reliable = d->edge_reliable.as<const uint8_t>();
    d->view.nodes = d->nodes.as<const BvhNode>();
    d->view.prims = d->prims.as<const uint32_t>();
    d->view.moments = d->moments.as<const hd::Moment>();
    d->view.slabs = g->slabs.size() == g->bvh.nodes.size() ? d->slabs.as<const hd::NodeSlab>() : nullptr;
    d->view.deep = d->deep.as<const hd::Deep>();
    d->view.boundary = g->boundary.empty() ? nullptr : d->boundary.as<const hd::BoundaryEdge>();
    d->view.clusters = g->boundary_clusters.empty() ? nullptr : d->clusters.as<const hd::BoundaryCluster>();
    d->bytes = b;
    return d;
}

std::mutex g_cache_mutex;
std::unique_ptr<DeviceCache<DeviceGeometry>> g_cache;
size_t g_cache_bytes = size_t(1) << 30;

DeviceCache<DeviceGeometry>& geometry_cache() {
    std::lock_guard<std::mutex> lock(g_cache_mutex);
    if (!g_cache) g_cache = std::make_unique<DeviceCache<DeviceGeometry>>(g_cache_bytes);
    return *g_cache;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// At least one block: a grid of none is an invalid launch (cudaErrorInvalidValue), and an
// empty batch is valid input (no rollout moved a part, e.g. a model that wrote no parsable
// action); every kernel guards its index.
uint32_t blocks(uint64_t n, uint32_t threads) { return uint32_t(std::max<uint64_t>(1, (n + threads - 1) / threads)); }

// Integration on the device: counts, host prefix sums, poses. Returns the device pose list.
DeviceBuffer integrate_on_device(FlatMoves& f, double step, DeviceBuffer& d_moves, const DeviceBuffer& d_actions) {
    const uint32_t M = uint32_t(f.moves.size());
    DeviceBuffer d_counts(sizeof(uint32_t) * std::max<uint32_t>(M, 1));
    count_poses_kernel<<<blocks(M, 128), 128>>>(d_moves.as<const hd::MoveDesc>(), M, d_actions.as<const double>(),
                                                 step, d_counts.as<uint32_t>());
    CADMATE_CUDA_CHECK_LAUNCH(count_poses_kernel);
    std::vector<uint32_t> counts(M);
    if (M) d_counts.download(counts.data(), sizeof(uint32_t) * M);
    assign_pose_ranges(f, counts);
    if (M) d_moves.upload(f.moves.data(), sizeof(hd::MoveDesc) * M);  // with first_pose
    DeviceBuffer d_poses(sizeof(hd::PoseDesc) * std::max<uint64_t>(f.total_poses, 1));
    integrate_kernel<<<blocks(M, 128), 128>>>(d_moves.as<const hd::MoveDesc>(), M, d_actions.as<const double>(), step,
                                              d_poses.as<hd::PoseDesc>());
    CADMATE_CUDA_CHECK_LAUNCH(integrate_kernel);
    return d_poses;
}

// Blocks of kTestThreads that fill the GPU for a persistent kernel.
template <class Kernel>
int persistent_blocks(Kernel kernel) {
    int device = 0, sms = 0, per_sm = 0;
    CADMATE_CUDA_CHECK(cudaGetDevice(&device));
    CADMATE_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device));
    CADMATE_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, kTestThreads, 0));
    return std::max(1, sms * std::max(1, per_sm));
}

// Device scratch of the certificates of one round (kept across rounds).
struct CertBuffers {
    DeviceBuffer motions, pair, q1, move, failed, pieces, deferred;
    void reserve_for(unsigned int n, uint32_t split) {
        motions.reserve(sizeof(hd::ChunkMotion) * n);
        pair.reserve(sizeof(uint2) * n);
        q1.reserve(sizeof(uint32_t) * n);
        move.reserve(sizeof(uint32_t) * n);
        failed.reserve(sizeof(unsigned int) * n);
        pieces.reserve(sizeof(CertPiece) * size_t(n) * 2 * (split + 1));
        deferred.reserve(sizeof(unsigned int) * size_t(n) * 2 * (split + 1));
    }
};

// The n certificates whose motions, pairs and failed flags (0: to try) are in cb: splits them
// into pieces and runs every piece, those past the deadline again on the CPU's cores (with
// the host geometry `parts`, indexed as the pairs are); failed then says which hold. rc's
// piece counters must be 0. Returns the pieces deferred. With `hand_over` (cb.move filled by
// cert_motion_kernel), a deferred piece instead fails its certificate (no proof: its poses
// keep their full tests) and its move goes on *hand_over, for the CPU to sweep whole.
unsigned int run_certificates(unsigned int n, CertBuffers& cb, const hd::GeomView* d_geoms,
                              const std::vector<std::shared_ptr<const PartGeometry>>& parts, double eps,
                              const GpuSweepTuning& tuning, RoundCounters* rc,
                              std::vector<uint32_t>* hand_over = nullptr) {
    expand_kernel<<<blocks(n, 64), 64>>>(cb.motions.as<const hd::ChunkMotion>(), cb.pair.as<const uint2>(), n, d_geoms,
                                         eps, tuning.cert_split, cb.failed.as<unsigned int>(), cb.pieces.as<CertPiece>(),
                                         &rc->piece_count);
    CADMATE_CUDA_CHECK_LAUNCH(expand_kernel);
    unsigned int pieces = 0;
    CADMATE_CUDA_CHECK(cudaMemcpy(&pieces, &rc->piece_count, sizeof(pieces), cudaMemcpyDeviceToHost));
    if (pieces == 0) return 0;
    const auto piece = tuning.test_min_blocks == 8 ? piece_kernel<8> : piece_kernel<1>;
    piece<<<persistent_blocks(piece), kTestThreads>>>(
        cb.pieces.as<const CertPiece>(), pieces, rc, cb.motions.as<const hd::ChunkMotion>(), cb.pair.as<const uint2>(),
        d_geoms, eps, 1000000ull * tuning.defer_ms, cb.failed.as<unsigned int>(), cb.deferred.as<unsigned int>());
    CADMATE_CUDA_CHECK_LAUNCH(piece);
    unsigned int nd = 0;
    CADMATE_CUDA_CHECK(cudaMemcpy(&nd, &rc->deferred_pieces, sizeof(nd), cudaMemcpyDeviceToHost));
    if (nd == 0) return 0;
    DeviceBuffer d_items(sizeof(DeferredPiece) * nd);
    gather_pieces_kernel<<<blocks(nd, 128), 128>>>(cb.deferred.as<const unsigned int>(), nd,
                                                    cb.pieces.as<const CertPiece>(), cb.motions.as<const hd::ChunkMotion>(),
                                                    cb.pair.as<const uint2>(),
                                                    hand_over ? cb.move.as<const uint32_t>() : nullptr,
                                                    d_items.as<DeferredPiece>());
    CADMATE_CUDA_CHECK_LAUNCH(gather_pieces_kernel);
    std::vector<DeferredPiece> items(nd);
    d_items.download(items.data(), sizeof(DeferredPiece) * nd);
    std::vector<uint8_t> refused(nd, 1);
    if (hand_over) {
        for (const DeferredPiece& d : items) hand_over->push_back(d.move);
    } else {
        tbb::parallel_for(unsigned(0), nd, [&](unsigned k) {
            const DeferredPiece& d = items[k];
            refused[k] = !chunk_walk_holds(int(d.piece.direction), view(*parts[d.pair.x]), view(*parts[d.pair.y]),
                                           d.motion, eps, d.piece.entry);
        });
    }
    std::vector<unsigned int> failed_certs;
    for (unsigned k = 0; k < nd; ++k)
        if (refused[k]) failed_certs.push_back(items[k].piece.cert);
    if (!failed_certs.empty()) {
        DeviceBuffer d_failed = DeviceBuffer::from(failed_certs);
        fail_kernel<<<blocks(failed_certs.size(), 128), 128>>>(d_failed.as<const unsigned int>(),
                                                               unsigned(failed_certs.size()), cb.failed.as<unsigned int>());
        CADMATE_CUDA_CHECK_LAUNCH(fail_kernel);
    }
    return nd;
}

// The tests the kernel deferred (nd entries in d_deferred), on the CPU's cores with the
// host geometry, then recorded on the device as the kernel would have. Returns their count.
// With `hand_over` their moves go on it instead, untested (the CPU sweeps them whole; their
// items stay unresolved, with clearance 0, and the moves are dropped before the next round).
unsigned int run_deferred(unsigned int nd, const FlatMoves& f, const SweepOptions& opt, bool chunks,
                          const DeviceBuffer& d_deferred, const DeviceBuffer& d_work, const DeviceBuffer& d_poses,
                          const DeviceBuffer& d_moves, const DeviceBuffer& d_item_base, RoundCounters* rc,
                          DeviceBuffer& d_status, DeviceBuffer& d_depth, DeviceBuffer& d_clearance,
                          DeviceBuffer& d_first_hit, DeviceBuffer& d_certs, std::vector<uint32_t>* hand_over) {
    DeviceBuffer d_items(sizeof(DeferredItem) * nd);
    gather_deferred_kernel<<<blocks(nd, 128), 128>>>(d_deferred.as<const unsigned int>(), nd, d_work.as<const uint2>(),
                                                      d_poses.as<const hd::PoseDesc>(), d_items.as<DeferredItem>());
    CADMATE_CUDA_CHECK_LAUNCH(gather_deferred_kernel);
    std::vector<unsigned int> idx(nd);
    std::vector<DeferredItem> items(nd);
    d_deferred.download(idx.data(), sizeof(unsigned int) * nd);
    d_items.download(items.data(), sizeof(DeferredItem) * nd);
    if (hand_over) {
        for (const DeferredItem& d : items) hand_over->push_back(d.pose.move);
        return nd;
    }
    std::vector<DeferredResult> results(nd);
    tbb::parallel_for(unsigned(0), nd, [&](unsigned k) {
        const hd::PoseDesc& pd = items[k].pose;
        const hd::MoveDesc& m = f.moves[pd.move];
        const hd::OtherDesc& o = f.others[m.first_other + items[k].w.y];
        results[k].i = idx[k];
        results[k].r = test_pair_at_pose(*f.geoms[m.moving_geom], pd.pose, *f.geoms[o.geom], o.T,
                                         sweep_tolerance(opt.eps, pd.step));
    });
    DeviceBuffer d_results = DeviceBuffer::from(results);
    apply_deferred_kernel<<<blocks(nd, 128), 128>>>(
        d_results.as<const DeferredResult>(), nd, d_work.as<const uint2>(), rc, d_poses.as<const hd::PoseDesc>(),
        d_moves.as<const hd::MoveDesc>(), d_item_base.as<const unsigned long long>(), chunks, d_status.as<uint8_t>(),
        d_depth.as<double>(), d_clearance.as<double>(), d_first_hit.as<unsigned long long>(), d_certs.as<unsigned int>());
    CADMATE_CUDA_CHECK_LAUNCH(apply_deferred_kernel);
    return nd;
}

// Device scratch of the split full tests (kept across rounds and slices).
struct SplitBuffers {
    DeviceBuffer splits, pieces, results, collided, waiting, deferred;
};

// Entries a slice of split tests holds (its pieces' scratch: ~2 KB an entry at split 16).
constexpr unsigned int kSplitSlice = 1u << 18;

// The round's n worklist entries with their full tests split into pieces (tuning.pair_split
// > 0; replaces test_kernel), in slices of kSplitSlice entries: split_kernel, the pieces on
// persistent threads, the pieces past the deadline on the CPU's cores (pair_piece: the same
// hd code, the same result) or, with `hand_over`, their moves to the CPU (their entries stay
// unresolved, with clearance 0), then combine_kernel. Returns the pieces deferred; adds the
// pieces run to *pieces.
unsigned int run_split_tests(unsigned int n, const FlatMoves& f, const SweepOptions& opt, bool certify,
                             const GpuSweepTuning& tuning, SplitBuffers& sb, const DeviceBuffer& d_work,
                             const DeviceBuffer& d_poses, const DeviceBuffer& d_moves, const DeviceBuffer& d_others,
                             const DeviceBuffer& d_geoms, const DeviceBuffer& d_item_base, RoundCounters* rc,
                             DeviceBuffer& d_status, DeviceBuffer& d_depth, DeviceBuffer& d_clearance,
                             DeviceBuffer& d_first_hit, DeviceBuffer& d_certs, std::vector<uint32_t>* hand_over,
                             uint64_t* pieces) {
    const uint32_t split = tuning.pair_split;
    const unsigned int slice = std::min(n, kSplitSlice);
    const size_t max_pieces = size_t(slice) * 2 * (split + 1);
    sb.splits.reserve(sizeof(ItemSplit) * size_t(n));
    sb.waiting.reserve(size_t(n));
    sb.collided.reserve(sizeof(unsigned int) * size_t(n));
    sb.pieces.reserve(sizeof(PairPiece) * max_pieces);
    sb.results.reserve(sizeof(hd::PieceResult) * max_pieces);
    sb.deferred.reserve(sizeof(unsigned int) * max_pieces);
    const auto piece_kernel_fn = tuning.test_min_blocks == 8 ? pair_piece_kernel<8> : pair_piece_kernel<1>;
    const int piece_blocks = persistent_blocks(piece_kernel_fn);
    unsigned int deferred_total = 0;
    for (unsigned int i0 = 0; i0 < n; i0 += slice) {
        const unsigned int i1 = std::min(n, i0 + slice);
        CADMATE_CUDA_CHECK(cudaMemset(&rc->pair_piece_count, 0, 3 * sizeof(unsigned int)));  // count, next, deferred
        sb.collided.fill_bytes(0xff, sizeof(unsigned int) * size_t(n));
        split_kernel<<<blocks(i1 - i0, 64), 64>>>(
            d_work.as<const uint2>(), i0, i1, rc, d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
            d_others.as<const hd::OtherDesc>(), d_geoms.as<const hd::GeomView>(),
            d_item_base.as<const unsigned long long>(), opt.eps, certify, split, d_status.as<uint8_t>(),
            d_depth.as<double>(), d_clearance.as<double>(), d_first_hit.as<unsigned long long>(),
            d_certs.as<unsigned int>(), sb.splits.as<ItemSplit>(), sb.pieces.as<PairPiece>(), sb.waiting.as<uint8_t>());
        CADMATE_CUDA_CHECK_LAUNCH(split_kernel);
        unsigned int np = 0;
        CADMATE_CUDA_CHECK(cudaMemcpy(&np, &rc->pair_piece_count, sizeof(np), cudaMemcpyDeviceToHost));
        *pieces += np;
        if (np > 0) {
            piece_kernel_fn<<<piece_blocks, kTestThreads>>>(
                sb.pieces.as<const PairPiece>(), np, rc, sb.splits.as<const ItemSplit>(), d_work.as<const uint2>(),
                d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(), d_others.as<const hd::OtherDesc>(),
                d_geoms.as<const hd::GeomView>(), opt.eps, 1000000ull * tuning.defer_ms,
                d_first_hit.as<const unsigned long long>(), sb.results.as<hd::PieceResult>(),
                sb.collided.as<unsigned int>(), sb.deferred.as<unsigned int>());
            CADMATE_CUDA_CHECK_LAUNCH(piece_kernel_fn);
        }
        unsigned int nd = 0;
        CADMATE_CUDA_CHECK(cudaMemcpy(&nd, &rc->pair_deferred, sizeof(nd), cudaMemcpyDeviceToHost));
        if (nd > 0) {
            deferred_total += nd;
            DeviceBuffer d_items(sizeof(DeferredPairPiece) * nd);
            gather_pair_pieces_kernel<<<blocks(nd, 128), 128>>>(
                sb.deferred.as<const unsigned int>(), nd, sb.pieces.as<const PairPiece>(), sb.splits.as<const ItemSplit>(),
                d_work.as<const uint2>(), d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
                d_others.as<const hd::OtherDesc>(), d_items.as<DeferredPairPiece>());
            CADMATE_CUDA_CHECK_LAUNCH(gather_pair_pieces_kernel);
            std::vector<DeferredPairPiece> items(nd);
            d_items.download(items.data(), sizeof(DeferredPairPiece) * nd);
            std::vector<HostPieceResult> results(nd);
            if (hand_over) {
                for (unsigned k = 0; k < nd; ++k) {
                    hand_over->push_back(items[k].pose.move);
                    results[k].p = items[k].p;
                }
            } else {
                tbb::parallel_for(unsigned(0), nd, [&](unsigned k) {
                    const DeferredPairPiece& d = items[k];
                    results[k].p = d.p;
                    results[k].r = pair_piece(*f.geoms[d.moving_geom], *f.geoms[d.other_geom], d.sp,
                                              sweep_tolerance(opt.eps, d.pose.step), int(d.piece.direction),
                                              d.piece.entry);
                });
            }
            DeviceBuffer d_results = DeviceBuffer::from(results);
            apply_pair_pieces_kernel<<<blocks(nd, 128), 128>>>(d_results.as<const HostPieceResult>(), nd, hand_over != nullptr,
                                                               sb.pieces.as<const PairPiece>(),
                                                               sb.results.as<hd::PieceResult>(), sb.waiting.as<uint8_t>());
            CADMATE_CUDA_CHECK_LAUNCH(apply_pair_pieces_kernel);
        }
        combine_kernel<<<blocks(i1 - i0, 128), 128>>>(
            d_work.as<const uint2>(), i0, i1, rc, d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
            d_item_base.as<const unsigned long long>(), opt.eps, certify, sb.splits.as<const ItemSplit>(),
            sb.results.as<const hd::PieceResult>(), sb.waiting.as<const uint8_t>(), d_status.as<uint8_t>(),
            d_depth.as<double>(), d_clearance.as<double>(), d_first_hit.as<unsigned long long>(),
            d_certs.as<unsigned int>());
        CADMATE_CUDA_CHECK_LAUNCH(combine_kernel);
    }
    return deferred_total;
}

}  // namespace

void set_geometry_cache_bytes(size_t bytes) {
    std::lock_guard<std::mutex> lock(g_cache_mutex);
    g_cache_bytes = bytes;
    g_cache.reset();
}

namespace {

// Throws unless the strides decrease to 1 and the split is in range (`shown`: the setting as given).
void check_tuning(const GpuSweepTuning& t, const std::string& shown) {
    bool ok = !t.strides.empty() && t.strides.back() == 1 && t.cert_split >= 1 && t.cert_split <= kMaxCertSplit &&
              (t.test_min_blocks == 1 || t.test_min_blocks == 8) && t.defer_ms <= 60000 && t.cpu_share <= 2 &&
              t.pair_split <= kMaxPairSplit;
    for (size_t i = 1; i < t.strides.size() && ok; ++i) ok = t.strides[i] < t.strides[i - 1];
    if (!ok)
        throw std::invalid_argument("GPU sweep tuning '" + shown + "': strides must decrease to 1, the split must be 1.." +
                                    std::to_string(kMaxCertSplit) +
                                    ", the blocks an SM holds 1 or 8, the deferral at most 60000 ms, the CPU share 0, 1 or 2 "
                                    "and the pair split at most " + std::to_string(kMaxPairSplit));
}

}  // namespace

void set_sweep_tuning(const GpuSweepTuning& t) {
    check_tuning(t, sweep_tuning_text(t));
    std::lock_guard<std::mutex> lock(g_tuning_mutex);
    g_tuning = t;
    g_tuning_set = true;
}

GpuSweepTuning sweep_tuning() {
    std::lock_guard<std::mutex> lock(g_tuning_mutex);
    if (!g_tuning_set) {
        g_tuning_set = true;  // once: a bad value throws now and the built-in setting stays
        if (const char* env = std::getenv("CADMATE_GPU_SWEEP_TUNING"); env && *env) {
            try {
                g_tuning = parse_sweep_tuning(env);
            } catch (const std::invalid_argument& e) {
                throw std::invalid_argument(std::string("CADMATE_GPU_SWEEP_TUNING: ") + e.what());
            }
        }
    }
    return g_tuning;
}

GpuSweepTuning parse_sweep_tuning(const std::string& text) {
    // STRIDE,...,1/SPLIT[/BLOCKS[/DEFER_MS[/CPU_SHARE[/PAIR_SPLIT]]]]: digits only in every number.
    const auto number = [](const std::string& x, size_t max_digits) {
        return !x.empty() && x.size() <= max_digits && x.find_first_not_of("0123456789") == std::string::npos;
    };
    const size_t slash = text.find('/');
    GpuSweepTuning t;
    t.strides.clear();
    bool ok = slash != std::string::npos;
    for (size_t p = 0; ok && p < slash;) {
        const size_t q = std::min(text.find(',', p), slash);
        const std::string item = text.substr(p, q - p);
        ok = number(item, 9);
        if (ok) t.strides.push_back(uint32_t(std::stoul(item)));
        p = q + 1;
    }
    // The fields after the strides: SPLIT, then optional BLOCKS, DEFER_MS, CPU_SHARE and PAIR_SPLIT.
    std::vector<std::string> rest;
    for (size_t p = slash; ok && p != std::string::npos;) {
        const size_t q = text.find('/', p + 1);
        rest.push_back(text.substr(p + 1, q == std::string::npos ? std::string::npos : q - p - 1));
        p = q;
    }
    ok = ok && rest.size() <= 5 && number(rest[0], 3) && (rest.size() < 2 || number(rest[1], 2)) &&
         (rest.size() < 3 || number(rest[2], 6)) && (rest.size() < 4 || number(rest[3], 1)) &&
         (rest.size() < 5 || number(rest[4], 3));
    if (!ok)
        throw std::invalid_argument("GPU sweep tuning '" + text +
                                    "': want STRIDE,...,1/SPLIT[/BLOCKS[/DEFER_MS[/CPU_SHARE[/PAIR_SPLIT]]]]");
    t.cert_split = uint32_t(std::stoul(rest[0]));
    if (rest.size() > 1) t.test_min_blocks = uint32_t(std::stoul(rest[1]));
    if (rest.size() > 2) t.defer_ms = uint32_t(std::stoul(rest[2]));
    if (rest.size() > 3) t.cpu_share = uint32_t(std::stoul(rest[3]));
    if (rest.size() > 4) t.pair_split = uint32_t(std::stoul(rest[4]));
    check_tuning(t, text);
    return t;
}

std::string sweep_tuning_text(const GpuSweepTuning& t) {
    std::string out;
    for (uint32_t x : t.strides) out += (out.empty() ? "" : ",") + std::to_string(x);
    return out + "/" + std::to_string(t.cert_split) + "/" + std::to_string(t.test_min_blocks) + "/" +
           std::to_string(t.defer_ms) + "/" + std::to_string(t.cpu_share) + "/" + std::to_string(t.pair_split);
}

std::vector<hd::PoseDesc> integrate_poses_cuda(FlatMoves& f, double step) {
    DeviceBuffer d_moves = DeviceBuffer::from(f.moves), d_actions = DeviceBuffer::from(f.actions);
    DeviceBuffer d_poses = integrate_on_device(f, step, d_moves, d_actions);
    std::vector<hd::PoseDesc> poses(f.total_poses);
    if (!poses.empty()) d_poses.download(poses.data(), sizeof(hd::PoseDesc) * poses.size());
    return poses;
}

std::vector<uint8_t> chunk_certificates_cuda(const std::shared_ptr<const PartGeometry>& X,
                                             const std::shared_ptr<const PartGeometry>& Y,
                                             const std::vector<hd::ChunkMotion>& motions, double eps) {
    const auto dx = upload_geometry(X), dy = upload_geometry(Y);
    const uint32_t n = uint32_t(motions.size());
    std::vector<uint8_t> out(n);
    if (n == 0) return out;
    CertBuffers cb;
    cb.reserve_for(n, sweep_tuning().cert_split);
    cb.motions.upload(motions.data(), sizeof(hd::ChunkMotion) * n);
    const std::vector<uint2> pair(n, make_uint2(0, 1));
    cb.pair.upload(pair.data(), sizeof(uint2) * n);
    cb.failed.fill_bytes(0, sizeof(unsigned int) * n);
    const hd::GeomView views[2] = {dx->view, dy->view};
    DeviceBuffer d_geoms(sizeof(views)), d_counters(sizeof(RoundCounters));
    d_geoms.upload(views, sizeof(views));
    d_counters.fill_bytes(0, sizeof(RoundCounters));
    run_certificates(n, cb, d_geoms.as<const hd::GeomView>(), {X, Y}, eps, sweep_tuning(), d_counters.as<RoundCounters>());
    std::vector<unsigned int> failed(n);
    cb.failed.download(failed.data(), sizeof(unsigned int) * n);
    for (uint32_t i = 0; i < n; ++i) out[i] = failed[i] ? 0 : 1;
    return out;
}

std::vector<TurnCollision> sweep_moves_cuda(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt,
                                            GpuSweepStats* stats) {
    GpuSweepStats st;
    std::vector<TurnCollision> out(refs.size());
    auto t0 = std::chrono::steady_clock::now();
    FlatMoves f = flatten_moves(refs, opt);
    // 32-bit pose indices and ~9 bytes of state per item: split batches beyond that.
    if (refs.size() > 1 && (f.planned_poses > (uint64_t(1) << 30) || f.planned_items > (uint64_t(1) << 28))) {
        const size_t half = refs.size() / 2;
        GpuSweepStats a, b;
        std::vector<TurnCollision> first = sweep_moves_cuda({refs.begin(), refs.begin() + half}, opt, &a);
        std::vector<TurnCollision> second = sweep_moves_cuda({refs.begin() + half, refs.end()}, opt, &b);
        first.insert(first.end(), std::make_move_iterator(second.begin()), std::make_move_iterator(second.end()));
        if (stats) {
            *stats = a;
            stats->upload_ms += b.upload_ms, stats->integrate_ms += b.integrate_ms, stats->sweep_ms += b.sweep_ms;
            stats->download_ms += b.download_ms, stats->moves += b.moves, stats->poses += b.poses;
            stats->items += b.items, stats->tested += b.tested, stats->cpu_moves += b.cpu_moves;
            stats->handed_moves += b.handed_moves, stats->stolen_moves += b.stolen_moves;
            stats->cpu_wait_ms += b.cpu_wait_ms;
            stats->cpu_work.add(b.cpu_work);
            stats->geometry_bytes_uploaded += b.geometry_bytes_uploaded, stats->cache_hits += b.cache_hits;
            stats->cache_misses += b.cache_misses, stats->rounds += b.rounds;
            stats->patches += b.patches, stats->shallow_tests += b.shallow_tests;
            stats->chunk_tries += b.chunk_tries, stats->chunks_proven += b.chunks_proven;
            stats->round_stats.insert(stats->round_stats.end(), b.round_stats.begin(), b.round_stats.end());
        }
        return first;
    }
    const uint32_t M = uint32_t(f.moves.size());
    const GpuSweepTuning tuning = sweep_tuning();

    // CPU threads beside the GPU: the over-long moves at once, with cpu_share the moves handed
    // over (and stolen). A claimed move's result is sweep_move's; the GPU drops it.
    std::vector<size_t> ref_of_move(M);
    bool over_long = false;
    for (size_t r = 0; r < refs.size(); ++r) {
        if (f.move_of_ref[r] >= 0) ref_of_move[size_t(f.move_of_ref[r])] = r;
        over_long = over_long || f.move_of_ref[r] == -2;
    }
    std::unique_ptr<CpuMovePool> pool;
    if (tuning.cpu_share > 0 || over_long) pool = std::make_unique<CpuMovePool>(refs, opt, tuning.cpu_share >= 2);
    for (size_t r = 0; r < refs.size() && pool; ++r)
        if (f.move_of_ref[r] == -2) pool->hand_over(r);

    // Geometry: from the cache, or uploaded now.
    DeviceCache<DeviceGeometry>& cache = geometry_cache();
    std::vector<std::shared_ptr<const DeviceGeometry>> held(f.geoms.size());
    std::vector<hd::GeomView> views(f.geoms.size());
    for (size_t i = 0; i < f.geoms.size(); ++i) {
        auto d = cache.find(f.geom_keys[i]);
        if (d && d->source.lock() != f.geoms[i]) d = nullptr;  // same key, other geometry: stale
        if (d) {
            ++st.cache_hits;
        } else {
            ++st.cache_misses;
            d = upload_geometry(f.geoms[i]);
            st.geometry_bytes_uploaded += d->bytes;
            cache.insert(f.geom_keys[i], d, d->bytes);
        }
        views[i] = d->view;
        held[i] = std::move(d);
    }
    DeviceBuffer d_geoms = DeviceBuffer::from(views), d_moves = DeviceBuffer::from(f.moves),
                 d_others = DeviceBuffer::from(f.others), d_actions = DeviceBuffer::from(f.actions);
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    st.upload_ms = ms_since(t0);

    t0 = std::chrono::steady_clock::now();
    DeviceBuffer d_poses = integrate_on_device(f, opt.step, d_moves, d_actions);
    const uint64_t P = f.total_poses, I = f.total_items;
    DeviceBuffer d_item_base = DeviceBuffer::from(f.item_base);
    DeviceBuffer d_status(std::max<uint64_t>(I, 1)), d_depth(sizeof(double) * std::max<uint64_t>(I, 1));
    d_status.fill_bytes(0, std::max<uint64_t>(I, 1));
    DeviceBuffer d_first_hit(sizeof(unsigned long long) * std::max<uint32_t>(M, 1));
    d_first_hit.fill_bytes(0xff, sizeof(unsigned long long) * std::max<uint32_t>(M, 1));
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    st.integrate_ms = ms_since(t0);

    t0 = std::chrono::steady_clock::now();
    DeviceBuffer d_work, d_clearance, d_certs, d_deferred, d_counters(sizeof(RoundCounters));
    CertBuffers cb;
    SplitBuffers sb;
    RoundCounters* rc = d_counters.as<RoundCounters>();
    const bool chunks = !opt.dense && opt.chunk_certificates;
    const auto test = tuning.test_min_blocks == 8 ? test_kernel<8> : test_kernel<1>;
    const int test_blocks = persistent_blocks(test);
    std::vector<uint32_t> handed;  // this round's moves for the CPU (with repeats)
    // Hands `handed` to the pool; returns how many moves it newly took.
    const auto hand_over = [&] {
        uint64_t n = 0;
        for (uint32_t m : handed) n += pool->hand_over(ref_of_move[m]);
        handed.clear();
        return n;
    };
    for (uint32_t stride : tuning.strides) {
        if (P == 0) break;
        const auto round_t0 = std::chrono::steady_clock::now();
        if (pool) {  // the moves the CPU claimed since the last round leave the GPU
            std::vector<uint32_t> drop;
            for (size_t r : pool->take_new_claims())
                if (f.move_of_ref[r] >= 0) drop.push_back(uint32_t(f.move_of_ref[r]));
            if (!drop.empty()) {
                DeviceBuffer d_drop = DeviceBuffer::from(drop);
                drop_moves_kernel<<<blocks(drop.size(), 128), 128>>>(d_drop.as<const uint32_t>(), unsigned(drop.size()),
                                                                     d_first_hit.as<unsigned long long>());
                CADMATE_CUDA_CHECK_LAUNCH(drop_moves_kernel);
            }
        }
        // Deferred work hands its move to the CPU in every round but the last (whose moves are
        // all but resolved: their few deferred tests are cheaper than whole sweeps).
        const bool share = tuning.cpu_share > 0 && stride != tuning.strides.back();
        d_counters.fill_bytes(0, sizeof(RoundCounters));
        // Worst case every unresolved item of the stride's poses: at most I.
        const uint64_t cap = std::max<uint64_t>(I, 1);
        d_work.reserve(cap * sizeof(uint2));
        d_clearance.reserve(cap * sizeof(double));
        d_deferred.reserve(cap * sizeof(unsigned int));
        if (chunks) d_certs.reserve(cap * sizeof(unsigned int));
        select_kernel<<<blocks(P, 256), 256>>>(d_poses.as<const hd::PoseDesc>(), uint32_t(P),
                                               d_moves.as<const hd::MoveDesc>(),
                                               d_item_base.as<const unsigned long long>(), d_status.as<const uint8_t>(),
                                               d_first_hit.as<const unsigned long long>(), stride, d_work.as<uint2>(),
                                               &rc->work_count);
        CADMATE_CUDA_CHECK_LAUNCH(select_kernel);
        RoundCounters host{};
        d_counters.download(&host, sizeof(host));
        const unsigned int n = host.work_count;
        ++st.rounds;
        if (n == 0) continue;
        st.tested += n;
        // The last round has no poses left between its own to certify.
        const bool certify = chunks && stride > 1;
        GpuRoundStats rs;
        if (tuning.pair_split > 0) {
            rs.deferred = run_split_tests(n, f, opt, certify, tuning, sb, d_work, d_poses, d_moves, d_others, d_geoms,
                                          d_item_base, rc, d_status, d_depth, d_clearance, d_first_hit, d_certs,
                                          share ? &handed : nullptr, &rs.pair_pieces);
            rs.gpu_test_ms = ms_since(round_t0);
        } else {
            test<<<test_blocks, kTestThreads>>>(
                d_work.as<const uint2>(), n, rc, d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
                d_others.as<const hd::OtherDesc>(), d_geoms.as<const hd::GeomView>(),
                d_item_base.as<const unsigned long long>(), opt.eps, certify, 1000000ull * tuning.defer_ms,
                d_status.as<uint8_t>(), d_depth.as<double>(), d_clearance.as<double>(),
                d_first_hit.as<unsigned long long>(), d_certs.as<unsigned int>(), d_deferred.as<unsigned int>());
            CADMATE_CUDA_CHECK_LAUNCH(test);
        }
        d_counters.download(&host, sizeof(host));
        if (tuning.pair_split == 0) rs.gpu_test_ms = ms_since(round_t0);
        if (tuning.pair_split == 0 && host.deferred_count > 0)
            rs.deferred = run_deferred(host.deferred_count, f, opt, certify, d_deferred, d_work, d_poses, d_moves,
                                       d_item_base, rc, d_status, d_depth, d_clearance, d_first_hit, d_certs,
                                       share ? &handed : nullptr);
        if (!handed.empty()) rs.handed += hand_over();  // the CPU starts on them now
        cover_kernel<<<blocks(n, 128), 128>>>(d_work.as<const uint2>(), n, d_clearance.as<const double>(),
                                              d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
                                              d_item_base.as<const unsigned long long>(), d_status.as<uint8_t>());
        CADMATE_CUDA_CHECK_LAUNCH(cover_kernel);
        d_counters.download(&host, sizeof(host));
        rs.stride = stride;
        rs.items = n;
        rs.test_ms = ms_since(round_t0);
        const auto cert_t0 = std::chrono::steady_clock::now();
        if (host.cert_count > 0) {
            const unsigned int nc = host.cert_count;
            cb.reserve_for(nc, tuning.cert_split);
            cert_motion_kernel<<<blocks(nc, 64), 64>>>(
                d_work.as<const uint2>(), d_certs.as<const unsigned int>(), nc, rc, stride,
                d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(), d_others.as<const hd::OtherDesc>(),
                d_actions.as<const double>(), cb.motions.as<hd::ChunkMotion>(), cb.pair.as<uint2>(),
                cb.q1.as<uint32_t>(), cb.move.as<uint32_t>(), cb.failed.as<unsigned int>());
            CADMATE_CUDA_CHECK_LAUNCH(cert_motion_kernel);
            rs.deferred_pieces = run_certificates(nc, cb, d_geoms.as<const hd::GeomView>(), f.geoms, opt.eps, tuning, rc,
                                                  share ? &handed : nullptr);
            mark_kernel<<<blocks(nc, 128), 128>>>(d_work.as<const uint2>(), d_certs.as<const unsigned int>(), nc, rc,
                                                  d_poses.as<const hd::PoseDesc>(), d_moves.as<const hd::MoveDesc>(),
                                                  d_item_base.as<const unsigned long long>(), cb.q1.as<const uint32_t>(),
                                                  cb.failed.as<const unsigned int>(), d_status.as<uint8_t>());
            CADMATE_CUDA_CHECK_LAUNCH(mark_kernel);
            d_counters.download(&host, sizeof(host));
        }
        rs.cert_ms = ms_since(cert_t0);
        if (!handed.empty()) rs.handed += hand_over();
        st.handed_moves += rs.handed;
        rs.shallow = host.shallow_tests;
        rs.cert_tries = host.chunk_tries;
        rs.cert_proven = host.chunks_proven;
        rs.cert_pieces = host.piece_count;
        rs.test_item_max_ms = 1e-6 * double(host.test_max_ns);
        rs.test_item_sum_ms = 1e-6 * double(host.test_ns);
        rs.piece_max_ms = 1e-6 * double(host.piece_max_ns);
        rs.piece_sum_ms = 1e-6 * double(host.piece_ns);
        rs.pair_piece_max_ms = 1e-6 * double(host.pair_piece_max_ns);
        st.round_stats.push_back(rs);
        st.patches += host.patches;
        st.shallow_tests += host.shallow_tests;
        st.chunk_tries += host.chunk_tries;
        st.chunks_proven += host.chunks_proven;
    }
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    if (pool) {
        const auto wait_t0 = std::chrono::steady_clock::now();
        pool->wait();
        st.cpu_wait_ms = ms_since(wait_t0);
        st.stolen_moves = pool->stolen_count();
        st.cpu_work = pool->work();
    }
    st.sweep_ms = ms_since(t0);

    t0 = std::chrono::steady_clock::now();
    DeviceBuffer d_hits(sizeof(HitInfo) * std::max<uint32_t>(M, 1));
    gather_hits_kernel<<<blocks(M, 128), 128>>>(d_first_hit.as<const unsigned long long>(), M,
                                                d_moves.as<const hd::MoveDesc>(),
                                                d_item_base.as<const unsigned long long>(), d_depth.as<const double>(),
                                                d_poses.as<const hd::PoseDesc>(), d_hits.as<HitInfo>());
    CADMATE_CUDA_CHECK_LAUNCH(gather_hits_kernel);
    std::vector<HitInfo> hits(M);
    if (M) d_hits.download(hits.data(), sizeof(HitInfo) * M);
    for (size_t r = 0; r < refs.size(); ++r) {
        const int64_t m = f.move_of_ref[r];
        if (pool && pool->claimed(r)) {  // over-long for the pose list, handed over or stolen
            out[r] = pool->result(r);
            ++st.cpu_moves;
            continue;
        }
        if (m < 0 || hits[size_t(m)].key == kNoHit) continue;
        const uint32_t slot = uint32_t(hits[size_t(m)].key & 0xffff);
        out[r] = contact_of(f, refs, r, hits[size_t(m)].pose, slot, hits[size_t(m)].depth);
    }
    st.download_ms = ms_since(t0);
    st.moves = M;
    st.poses = P;
    st.items = I;
    if (stats) *stats = st;
    return out;
}

}  // namespace cadmate::gpu
