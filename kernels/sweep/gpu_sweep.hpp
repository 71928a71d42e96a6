// GPU trajectory sweeps (SPEC 5) for a whole batch of moves, with exactly the CPU engine's
// semantics: the pair test is the same source (host/sweep/hd/hd_pair_test.hpp), run on the
// same transforms, so every (pose, part) verdict is bit-identical; the poses come from the
// same dense schedule (pose integration, hd_moves.hpp). Host header, no CUDA types.
#pragma once

#include <cstdint>
#include <vector>

#include "sweep/flat_moves.hpp"
#include "sweep/hd/hd_chunk_certificate.hpp"

namespace cadmate::gpu {

struct GpuSweepStats {
    double upload_ms = 0, integrate_ms = 0, sweep_ms = 0, download_ms = 0;
    uint64_t moves = 0, poses = 0, items = 0, tested = 0, cpu_moves = 0;
    uint64_t geometry_bytes_uploaded = 0, cache_hits = 0, cache_misses = 0;
    // tested = full pair tests + shallow_tests (items a chunk certificate covers).
    uint64_t patches = 0, shallow_tests = 0, chunk_tries = 0, chunks_proven = 0;
    int rounds = 0;
};

// Bound on the geometry kept on the GPU between batches (an LRU by assembly and part).
void set_geometry_cache_bytes(size_t bytes);

// One TurnCollision per ref, equal to sweep_move's (dense or skipping: they agree). Moves too
// long for the GPU's pose list are swept on the CPU. Throws std::runtime_error on CUDA errors.
std::vector<TurnCollision> sweep_moves_cuda(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt,
                                            GpuSweepStats* stats = nullptr);

// The GPU pose integration alone (for the comparison with integrate_poses_cpu): fills f's
// pose ranges and returns every checked pose.
std::vector<hd::PoseDesc> integrate_poses_cuda(FlatMoves& f, double step);

// The GPU's chunk certificates alone (for the comparison with the CPU's,
// cadmate::surfaces_shallow_over_chunk): one verdict per motion of X against Y, 1 = proven.
std::vector<uint8_t> chunk_certificates_cuda(const std::shared_ptr<const PartGeometry>& X,
                                             const std::shared_ptr<const PartGeometry>& Y,
                                             const std::vector<hd::ChunkMotion>& motions, double eps);

}  // namespace cadmate::gpu
