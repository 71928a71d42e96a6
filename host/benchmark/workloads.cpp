#include "benchmark/workloads.hpp"

namespace cadmate::bench {

SweepOptions sweep_options(const BenchOptions& o) {
    SweepOptions so;
    so.eps = o.eps;
    so.step = o.sweep_step();
    so.reuse_identical_moves = o.move_reuse;
    return so;
}

WorkloadResult run_workload(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device) {
    if (o.workload == "reward") return reward_workload(o, in, device);
    if (o.workload == "sweep") return sweep_workload(o, in, device);
    if (o.workload == "chamfer") return chamfer_workload(o, in, device);
    return eval_workload(o, in, device);
}

}  // namespace cadmate::bench
