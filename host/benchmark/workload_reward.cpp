#include <chrono>

#include "benchmark/workloads.hpp"
#include "score/batch.hpp"
#include "sweep/sweep_rollout.hpp"

namespace cadmate::bench {

WorkloadResult reward_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device) {
    GeometryCache cache;
    SweepTotals totals;
    const SweepOptions so = sweep_options(o);
    BatchOptions opt;
    opt.threads = o.threads;
    opt.collisions.on = true;
    opt.collisions.eps = so.eps;
    opt.collisions.step = so.step;
    opt.batch_sweep = make_batch_sweep_function(device.device == Device::Cuda, cache, so, &totals);

    BatchTimings phases;
    opt.timings = &phases;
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
    // The last run's phases; the sweep's geometry (cache lookups, identical-move keys; builds
    // only when there was no warm-up) and, on the GPU, its parts, are inside sweep_s.
    const auto s_of = [](const std::atomic<uint64_t>& ns) { return double(ns.load()) * 1e-9; };
    r.split = {{"parse_execute_s", phases.parse_execute_s}, {"sweep_s", phases.sweep_s},
               {"geometry_s", s_of(totals.geometry_ns)}};
    if (device.device == Device::Cuda) {
        r.split["upload_s"] = s_of(totals.upload_ns);
        r.split["integration_s"] = s_of(totals.integrate_ns);
        r.split["gpu_sweep_s"] = s_of(totals.device_sweep_ns);
        r.split["results_s"] = s_of(totals.results_ns);
    }
    r.split["score_s"] = phases.score_s;
    const BatchSummary s = summarize(last);
    r.check = {{"scored", s.scored},          {"bad_lines", s.bad},
               {"mean_reward", s.mean_reward}, {"mean_collision_free", s.mean_collision_free},
               {"pass_rate", s.pass_rate}};
    return r;
}

}  // namespace cadmate::bench
