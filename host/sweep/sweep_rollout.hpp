// Glue between the batch scorer and the sweeps: functions that sweep the moves of executions
// with geometry from a shared cache, and total the work for the summary. The batch functions
// (the engine's, CPU and GPU) sweep each distinct move of a batch once (move_reuse.hpp).
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include "execute/execute.hpp"
#include "score/batch.hpp"
#include "sweep/sweep.hpp"

namespace cadmate {

struct SweepTotals {
    // sweeps: moves scored; reused: those of them that took an identical move's result
    // (SweepOptions::reuse_identical_moves), whose work the other counters do not repeat.
    std::atomic<uint64_t> poses{0}, checked{0}, pair_tests{0}, patches{0}, sweeps{0}, reused{0};
    // Chunk certificates: tries, those proven, and the pair verdicts they reduced to the broad
    // phase and D's probes (on the GPU a try is one per stride of a contact phase).
    std::atomic<uint64_t> chunk_tries{0}, chunks_proven{0}, shallow_tests{0};
    // Time of the batch functions, ns: geometry (cache lookups and builds, identical-move
    // keys) and, on the GPU, its upload, pose integration, sweep kernels and result copy.
    std::atomic<uint64_t> geometry_ns{0}, upload_ns{0}, integrate_ns{0}, device_sweep_ns{0}, results_ns{0};
    void reset() {
        for (auto* c : {&poses, &checked, &pair_tests, &patches, &sweeps, &reused, &chunk_tries, &chunks_proven,
                        &shallow_tests, &geometry_ns, &upload_ns, &integrate_ns, &device_sweep_ns, &results_ns})
            *c = 0;
    }
    // The work of sweeps done (one or many moves' SweepStats).
    void add_work(const SweepStats& s) {
        poses += s.poses;
        checked += s.checked;
        pair_tests += s.pair_tests;
        patches += s.patches;
        chunk_tries += s.chunk_tries;
        chunks_proven += s.chunks_proven;
        shallow_tests += s.shallow_tests;
    }
};

// One execution's moves, each swept (no reuse): the reference the batch functions are
// tested against. The returned functions are thread-safe; `cache` and `totals` must outlive
// them.
SweepFunction make_sweep_function(GeometryCache& cache, const SweepOptions& options, SweepTotals* totals);

// The CPU engine: the batch's distinct moves in parallel over the cores, one move a task
// (a rollout's moves spread over threads; a slow move holds one thread, not a rollout's
// worth), progress reported as executions complete.
BatchSweepFunction make_cpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals);

// The GPU engine: every move of the batch in one call (builds with CUDA only; throws
// std::runtime_error elsewhere). Same results as make_sweep_function's.
BatchSweepFunction make_gpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals);

// One of the two above: the GPU engine's when on_gpu, else the CPU engine's.
BatchSweepFunction make_batch_sweep_function(bool on_gpu, GeometryCache& cache, const SweepOptions& options,
                                             SweepTotals* totals);

// Records executed into a batch sweep function's inputs, for callers that sweep without
// scoring (the sweep workload, the batch functions' tests): the assembly and execution of
// every record that parsed and names a known assembly, in record order.
struct ExecutedBatch {
    std::vector<const Assembly*> assemblies;
    std::vector<Execution> executions;
    std::vector<const Execution*> pointers() const;  // into `executions`: valid while it lives
};
ExecutedBatch execute_for_sweeps(const Dataset& dataset, const std::vector<RolloutRecord>& records);

}  // namespace cadmate
