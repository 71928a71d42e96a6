#include <chrono>

#include "benchmark/workloads.hpp"
#include "score/batch.hpp"
#include "sweep/sweep_rollout.hpp"

namespace cadmate::bench {

WorkloadResult reward_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device) {
    GeometryCache cache;
    SweepTotals totals;
    SweepOptions so;
    so.eps = o.eps;
    so.step = o.sweep_step();
    so.reuse_identical_moves = o.move_reuse;
    BatchOptions opt;
    opt.threads = o.threads;
    opt.collisions.on = true;
    opt.collisions.eps = so.eps;
    opt.collisions.step = so.step;
    if (device.device == Device::Cuda)
        opt.batch_sweep = make_gpu_batch_sweep_function(cache, so, &totals);
    else
        opt.batch_sweep = make_cpu_batch_sweep_function(cache, so, &totals);

    std::vector<RolloutResult> last;
    WorkloadResult r;
    r.unit = "rollouts";
    r.items = in.records.size();
    r.timing = run_repeats(o.warmup, o.repeats, [&] {
        totals.reset();
        const auto t0 = std::chrono::steady_clock::now();
        last = score_batch(in.dataset, in.records, opt);
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    });
    r.work = {{"moves", totals.sweeps.load()},
              {"dense_poses", totals.poses.load()},
              {"checked_poses", totals.checked.load()},
              {"pair_tests", totals.pair_tests.load()},
              {"moves_reused", totals.reused.load()}};
    const BatchSummary s = summarize(last);
    r.check = {{"scored", s.scored},          {"bad_lines", s.bad},
               {"mean_reward", s.mean_reward}, {"mean_collision_free", s.mean_collision_free},
               {"pass_rate", s.pass_rate}};
    return r;
}

}  // namespace cadmate::bench
