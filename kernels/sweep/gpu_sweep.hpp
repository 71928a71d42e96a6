// GPU trajectory sweeps (SPEC 5) for a whole batch of moves, with exactly the CPU engine's
// semantics: the pair test is the same source (host/sweep/hd/hd_pair_test.hpp), run on the
// same transforms, so every (pose, part) verdict is bit-identical; the poses come from the
// same dense schedule (pose integration, hd_moves.hpp). Host header, no CUDA types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/flat_moves.hpp"
#include "sweep/hd/hd_chunk_certificate.hpp"

namespace cadmate::gpu {

// One round of conservative advancement: its stride, the items it tested (shallow ones
// among them), the time of the tests (select, test, cover) and of the certificates, and what
// the items took on the GPU's threads: the sum and the longest one (a round is as long as its
// longest item when few are left).
struct GpuRoundStats {
    uint32_t stride = 0;
    uint64_t items = 0, shallow = 0, deferred = 0, cert_tries = 0, cert_proven = 0, cert_pieces = 0,
             deferred_pieces = 0;
    // The full tests' pieces (GpuSweepTuning::pair_split; `deferred` counts the deferred ones
    // then) and the longest one on the GPU's threads.
    uint64_t pair_pieces = 0;
    double pair_piece_max_ms = 0;
    // Moves handed to the CPU this round (cpu_share >= 1: their tests or pieces were deferred).
    uint64_t handed = 0;
    // test_ms: the round's tests in all (gpu_test_ms of it the kernel; the rest the deferred
    // tests on the CPU and the cover); test_item_*: on the GPU's threads.
    double test_ms = 0, gpu_test_ms = 0, cert_ms = 0, test_item_max_ms = 0, test_item_sum_ms = 0, piece_max_ms = 0,
           piece_sum_ms = 0;
};

struct GpuSweepStats {
    double upload_ms = 0, integrate_ms = 0, sweep_ms = 0, download_ms = 0;
    // cpu_moves: moves whose result the CPU's sweep_move gave: the over-long ones, and with
    // cpu_share those handed over (handed_moves) or stolen by idle CPU threads (stolen_moves).
    uint64_t moves = 0, poses = 0, items = 0, tested = 0, cpu_moves = 0, handed_moves = 0, stolen_moves = 0;
    // Time from the GPU's last round to the CPU threads' last move (part of sweep_ms).
    double cpu_wait_ms = 0;
    // The CPU-swept moves' work (their poses are in `poses` too; tested etc. are the GPU's).
    SweepStats cpu_work;
    uint64_t geometry_bytes_uploaded = 0, cache_hits = 0, cache_misses = 0;
    // tested = full pair tests + shallow_tests (items a chunk certificate covers).
    uint64_t patches = 0, shallow_tests = 0, chunk_tries = 0, chunks_proven = 0;
    int rounds = 0;
    std::vector<GpuRoundStats> round_stats;
};

// How the GPU sweep schedules its work. Results do not depend on it (the parity tests run
// several settings against the CPU); speed does.
struct GpuSweepTuning {
    // Pose strides of the rounds: decreasing, the last 1. A round tests the unresolved items at
    // multiples of its stride and certifies chunks up to the next multiple.
    std::vector<uint32_t> strides = {1024, 256, 64, 16, 4, 1};
    // Pieces each direction of a certificate is split into (1..64; 1: one thread walks it all).
    uint32_t cert_split = 16;
    // Blocks of the pair-test and certificate kernels an SM must hold: 1 (the compiler's
    // choice: 255 registers a thread, 8 warps an SM) or 8 (128 registers, 16 warps, spills).
    uint32_t test_min_blocks = 1;
    // A full pair test or certificate piece still running this many ms after it started on
    // the GPU gives up and runs again on the CPU's cores (the same hd code: the same verdict),
    // so one slow contact test does not hold its round (a GPU thread runs this serial code far
    // slower than a CPU core does); 0: never. At most 60000.
    uint32_t defer_ms = 60;
    // What the CPU's cores do beside the GPU (sweep/cpu_move_pool.hpp):
    //   0: run the deferred tests and pieces, each round waiting for them;
    //   1: hand the move of a deferred test or piece to a CPU thread, which sweeps it whole
    //      with sweep_move while the GPU goes on without it (the last round still runs its
    //      deferred tests: its moves are nearly resolved);
    //   2: as 1, and idle CPU threads also take unclaimed moves, costliest first, until the
    //      GPU's rounds end.
    // Built in: 2 with defer_ms 60 (bench/RESULTS.md 2026-12-25, twenty-seventh session).
    uint32_t cpu_share = 2;
    // Pieces each direction of a full pair test is split into, each run by its own thread
    // (hd::split_pair_test: the same flag and depth as the whole test), so that one contact
    // test's walk does not run on one thread; 0: one thread runs the whole test. At most 63.
    // A piece past defer_ms defers as a test does. Built in: 0 until measured on a GPU.
    uint32_t pair_split = 0;
};
// Throws std::invalid_argument on strides that do not decrease to 1 or a split out of range.
void set_sweep_tuning(const GpuSweepTuning& tuning);
// The setting in force: the built-in one, or CADMATE_GPU_SWEEP_TUNING's when the process
// starts with it set (for benchmarks; a malformed value throws at the first sweep), or the
// last set_sweep_tuning's.
GpuSweepTuning sweep_tuning();
// "1024,256,64,16,4,1/16/1/60/2/16" (strides / split [/ blocks an SM holds [/ defer ms [/ cpu
// share [/ pair split]]]]) <-> a tuning (the text always has all six fields); parse throws
// std::invalid_argument.
GpuSweepTuning parse_sweep_tuning(const std::string& text);
std::string sweep_tuning_text(const GpuSweepTuning& tuning);

// Bound on the geometry kept on the GPU between batches (an LRU by assembly and part).
void set_geometry_cache_bytes(size_t bytes);

// One TurnCollision per ref, equal to sweep_move's (dense or skipping: they agree). Moves too
// long for the GPU's pose list are swept on the CPU, and so are the pair tests and certificate
// pieces that pass GpuSweepTuning::defer_ms (the host's TBB threads, the same hd code), or with
// GpuSweepTuning::cpu_share their whole moves (sweep_move on CPU threads beside the GPU).
// Throws std::runtime_error on CUDA errors.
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
