#include <chrono>

#include "benchmark/workloads.hpp"
#include "execute/execute.hpp"
#include "sweep/sweep_rollout.hpp"

namespace cadmate::bench {

WorkloadResult sweep_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device) {
    // Executions first, off the clock: this workload is the sweeps alone.
    const ExecutedBatch batch = execute_for_sweeps(in.dataset, in.records);
    const std::vector<const Assembly*>& assemblies = batch.assemblies;
    const std::vector<Execution>& executions = batch.executions;
    const std::vector<const Execution*> eptr = batch.pointers();
    size_t moves = 0;
    for (const Execution& e : executions) moves += e.moves.size();

    GeometryCache cache;
    SweepTotals totals;
    const SweepOptions so = sweep_options(o);
    std::vector<std::vector<TurnCollision>> last(executions.size());
    // Made once, like a training run's engine: the CPU path caches part geometry in `cache`,
    // the GPU path its uploaded geometry as well.
    const BatchSweepFunction sweep = make_batch_sweep_function(device.device == Device::Cuda, cache, so, &totals);
    auto run_once = [&] { last = sweep(assemblies, eptr, {}); };
    WorkloadResult r;
    r.unit = "moves";
    r.items = moves;
    r.timing = run_repeats(o.warmup, o.repeats, [&] {
        totals.reset();
        const auto t0 = std::chrono::steady_clock::now();
        run_once();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    });
    size_t collided = 0;
    for (const auto& v : last)
        for (const TurnCollision& t : v) collided += t.collided;
    r.work = {{"rollouts", executions.size()},
              {"dense_poses", totals.poses.load()},
              {"checked_poses", totals.checked.load()},
              {"pair_tests", totals.pair_tests.load()},
              {"moves_reused", totals.reused.load()}};
    r.check = {{"moves_collided", collided}, {"moves_clear", moves - collided}};
    return r;
}

}  // namespace cadmate::bench
