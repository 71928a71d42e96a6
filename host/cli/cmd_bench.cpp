// `cadmate bench` (issue 6): one workload, scaled by flags, timed as warm-up + the median
// of repeats; JSON on stdout, a table on stderr. --dump-poses exports the dense checked
// poses of the sweep workload for the baselines in bench/baselines/ (docs/baselines.md).
#include <oneapi/tbb/global_control.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "benchmark/bench_inputs.hpp"
#include "benchmark/bench_report.hpp"
#include "benchmark/pose_dump.hpp"
#include "cli/commands.hpp"

namespace cadmate::cli {
namespace {

struct BenchArgs {
    bench::BenchOptions o;
    std::string parts = "2-6";
};

int run_bench(BenchArgs& args) {
    bench::BenchOptions& o = args.o;
    try {
        std::tie(o.min_parts, o.max_parts) = bench::parse_parts_range(args.parts);
    } catch (const std::invalid_argument& e) {
        spdlog::error("{}", e.what());
        return kExitUsage;
    }
    if (const std::string why = bench::validate(o); !why.empty()) {
        spdlog::error("{}", why);
        return kExitUsage;
    }
    DeviceChoice device;
    try {
        device = select_device(o.device);
    } catch (const std::exception& e) {
        spdlog::error("--device {}: {}", o.device, e.what());
        return kExitFailure;
    }
    std::unique_ptr<tbb::global_control> limit;
    if (o.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(o.threads));

    const bench::BenchInputs in = bench::make_bench_inputs(o);
    if (in.records.empty()) {
        spdlog::error("no rollouts to benchmark");
        return kExitFailure;
    }
    const bench::WorkloadResult r = bench::run_workload(o, in, device);
    nlohmann::ordered_json j = bench::bench_json(o, in, device, bench::machine_info(), r);
    if (!o.dump_poses.empty()) {
        const bench::DumpTotals t = bench::dump_poses(o.dump_poses, in, o.eps, o.sweep_step());
        j["dump"] = {{"file", o.dump_poses}, {"moves", t.moves}, {"poses", t.poses}, {"colliding_poses", t.colliding_poses}};
        spdlog::info("{}: {} moves, {} dense poses ({} colliding)", o.dump_poses, t.moves, t.poses, t.colliding_poses);
    }
    bench::print_bench_table(stderr, j);
    std::cout << j.dump() << "\n";
    std::cout.flush();
    return std::cout ? kExitOk : kExitFailure;
}

}  // namespace

Runner add_bench(CLI::App& app) {
    auto args = std::make_shared<BenchArgs>();
    bench::BenchOptions& o = args->o;
    app.add_option("--workload", o.workload, "reward | sweep | chamfer | eval")->capture_default_str();
    app.add_option("--rollouts", o.rollouts, "Rollouts (synthetic: around the GT, 8 kinds)")->capture_default_str();
    app.add_option("--assemblies", o.assemblies, "Synthetic assemblies (0: one per 8 rollouts)")->capture_default_str();
    app.add_option("--parts", args->parts, "Parts per synthetic assembly, base included: MIN-MAX within 2-15")
        ->capture_default_str();
    app.add_option("--triangles", o.part_triangles, "About this many triangles per part (0: synth default)")
        ->capture_default_str();
    app.add_option("--eps", o.eps, "Collision tolerance eps")->capture_default_str();
    app.add_option("--step", o.step, "Sweep step (default: eps)");
    app.add_option("--threads", o.threads, "Worker threads (0 = all cores)")->capture_default_str();
    app.add_option("--device", o.device, "cpu | cuda | auto")->capture_default_str();
    app.add_option("--repeats", o.repeats, "Timed runs (the median is reported)")->capture_default_str();
    app.add_option("--warmup", o.warmup, "Untimed runs first (fill caches)")->capture_default_str();
    app.add_option("--seed", o.seed, "Seed of the synthetic dataset and rollouts")->capture_default_str();
    app.add_option("--points", o.points, "chamfer, eval: samples per part")->capture_default_str();
    app.add_option("--dataset", o.dataset, "Benchmark this dataset instead of a synthetic one");
    app.add_option("--rollouts-file", o.rollouts_file, "... and these rollouts (default: around its GT)");
    app.add_option("--inputs-out", o.inputs_out, "Write the synthetic inputs as DIR/dataset and DIR/rollouts.jsonl");
    app.add_option("--move-reuse", o.move_reuse,
                   "reward, sweep: sweep identical moves of a batch once (true) or each on its own (false)")
        ->capture_default_str();
    app.add_option("--dump-poses", o.dump_poses, "sweep: write every dense checked pose and our verdicts (JSONL)");
    return [args] { return run_bench(*args); };
}

}  // namespace cadmate::cli
