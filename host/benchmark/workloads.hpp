// The four workloads of `cadmate bench` (issue 6). Each prepares what its measured part
// does not cover (executions, clouds: outside the clock), then runs warm-up and repeats
// (run_stats.hpp). Caches that a training run keeps between batches (part geometry, the
// GPU's sample cache) are filled by the warm-up and kept, so the figure is steady state.
//   reward  - score_batch: parse + execute + sweep (collisions on) + score, per rollout
//   sweep   - the collision sweeps of every executed move (executions made beforehand)
//   chamfer - the assembly Chamfer distance (index build + both directions) per assembly,
//             predicted (its first rollout: a noisy one for synthetic inputs) vs GT
//             clouds, clouds sampled beforehand
//   eval    - evaluate(): sampling, CD, PA, MMD for the first rollout of every assembly
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "benchmark/bench_inputs.hpp"
#include "benchmark/bench_options.hpp"
#include "benchmark/run_stats.hpp"
#include "device/device_select.hpp"
#include "sweep/sweep.hpp"

namespace cadmate::bench {

struct WorkloadResult {
    std::string unit;                   // what `items` counts: rollouts, moves, pairs, assemblies
    size_t items = 0;
    Timing timing;
    nlohmann::ordered_json work;        // counters of one run (poses, pair tests, points)
    nlohmann::ordered_json check;       // what the run computed, to compare devices and tools
    nlohmann::ordered_json split;       // where the last run's time went (seconds), when known
};

WorkloadResult reward_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device);
WorkloadResult sweep_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device);
WorkloadResult chamfer_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device);
WorkloadResult eval_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device);

// The sweep settings of the reward and sweep workloads: eps, step, identical-move reuse.
SweepOptions sweep_options(const BenchOptions& o);

// Dispatch on o.workload.
WorkloadResult run_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device);

}  // namespace cadmate::bench
