// Glue between the batch scorer and the sweeps: a SweepFunction that sweeps every move of
// an execution with geometry from a shared cache, and totals the work for the summary.
#pragma once

#include <atomic>
#include <memory>

#include "score/batch.hpp"
#include "sweep/sweep.hpp"

namespace cadmate {

struct SweepTotals {
    std::atomic<uint64_t> poses{0}, checked{0}, pair_tests{0}, patches{0}, sweeps{0};
};

// The returned function is thread-safe; `cache` and `totals` must outlive it.
SweepFunction make_sweep_function(GeometryCache& cache, const SweepOptions& options, SweepTotals* totals);

// The GPU engine: every move of the batch in one call (builds with CUDA only; throws
// std::runtime_error elsewhere). Same results as make_sweep_function's.
BatchSweepFunction make_gpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals);

}  // namespace cadmate
