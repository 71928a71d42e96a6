// `cadmate eval`: the evaluation metrics of SPEC 7 (paper D.1) for rollouts or predicted
// poses: prints Table 1's layout on stdout, writes the JSON report with --out.
#include <oneapi/tbb/global_control.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "data/dataset_io.hpp"
#include "device/device_select.hpp"
#include "metrics/eval_inputs.hpp"
#include "metrics/evaluate.hpp"
#include "metrics/evaluate_gpu.hpp"
#include "metrics/poses_reader.hpp"
#include "report/eval_writer.hpp"
#include "report/points_writer.hpp"

namespace cadmate::cli {
namespace {

struct EvalArgs {
    std::string dataset, rollouts, poses, out, points_out;
    std::string pick = "first";
    std::string device = "auto";
    size_t points = 2048;
    size_t gpu_cache_mb = kDefaultGpuCacheMb;
    uint64_t seed = 0;
    double tau = 0.01;
    int threads = 0;
    bool strict = false;
};

int run_eval(const EvalArgs& args) {
    if (args.rollouts.empty() == args.poses.empty()) {
        spdlog::error("give exactly one of --rollouts and --poses");
        return kExitUsage;
    }
    DeviceChoice device;
    try {
        device = select_device(args.device);
    } catch (const DeviceUnavailable& e) {
        spdlog::error("{}", e.what());
        return kExitFailure;
    }
    spdlog::info("device: {} ({} requested)", device.detail, args.device);
    std::unique_ptr<tbb::global_control> limit;  // covers executing the rollouts too
    if (args.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(args.threads));

    const auto t0 = std::chrono::steady_clock::now();
    const Dataset dataset = load_dataset(args.dataset);
    for (const auto& w : dataset.warnings) spdlog::warn("{}", w);
    for (const auto& [id, err] : dataset.failed) spdlog::error("assembly {}: {}", id, err);

    EvalRunInfo info;
    info.dataset = args.dataset;
    info.device = device_name(device.device);
    info.device_detail = device.detail;
    info.options.points = args.points;
    info.options.seed = args.seed;
    info.options.tau = args.tau;
    info.options.threads = args.threads;
    info.options.pick = args.pick == "best" ? Pick::Best : Pick::First;
    EvalInputs inputs;
    if (!args.rollouts.empty()) {
        info.input = args.rollouts;
        info.input_kind = "rollouts";
        inputs = inputs_from_rollouts(dataset, read_rollouts_file(args.rollouts));
    } else {
        info.input = args.poses;
        info.input_kind = "poses";
        inputs = inputs_from_poses(dataset, read_poses_file(args.poses));
    }
    const auto t1 = std::chrono::steady_clock::now();

    EvalReport report;
    if (device.device == Device::Cuda) {
        // One eval is one batch; the cache pays off when a process scores several.
        SampleCache cache(args.gpu_cache_mb << 20);
        GpuEvalStats st;
        report = evaluate_gpu(dataset, inputs, info.options, cache, &st);
        spdlog::info("gpu: {} assemblies uploaded ({:.1f} MB, {:.3f} s), {} cached; {} Chamfer pairs: "
                     "metrics {:.3f} s, MMD {:.3f} s",
                     st.assemblies_uploaded, double(st.bytes_uploaded) / 1e6, st.upload_s, st.cache_hits, st.pairs,
                     st.chamfer_s, st.mmd_s);
    } else {
        report = evaluate(dataset, inputs, info.options);
    }
    const auto t2 = std::chrono::steady_clock::now();
    for (const auto& b : report.bad_lines) spdlog::warn("bad line: {}", b.error);
    for (const auto& s : report.skipped)
        if (s.reason != "no candidate line") spdlog::warn("assembly {} not evaluated: {}", s.id, s.reason);
    size_t unnamed = 0;
    for (const auto& s : report.skipped) unnamed += s.reason == "no candidate line";
    if (unnamed) spdlog::warn("{} assemblies of the dataset have no input line (listed under \"skipped\")", unnamed);

    if (!args.out.empty()) {
        std::ofstream f(args.out, std::ios::binary);
        f << eval_report_json(report, info).dump(1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
        if (!f) {
            spdlog::error("{}: cannot write the report", args.out);
            return kExitFailure;
        }
    }
    if (!args.points_out.empty()) write_eval_points(args.points_out, dataset, report, info.options);
    print_eval_table(std::cout, report, info);
    std::cout.flush();
    spdlog::info("{} assemblies in {:.2f} s (load {:.2f} s, metrics and MMD {:.2f} s)", report.rows.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                 std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count());

    if (report.rows.empty()) {
        spdlog::error("nothing was evaluated: no input line names a loadable assembly");
        return kExitFailure;
    }
    if (args.strict && !report.bad_lines.empty()) {
        spdlog::error("--strict: {} bad lines", report.bad_lines.size());
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace

Runner add_eval(CLI::App& app) {
    auto args = std::make_shared<EvalArgs>();
    app.add_option("--dataset", args->dataset, "Dataset folder (SPEC 2)")->required();
    auto* r = app.add_option("--rollouts", args->rollouts, "Rollouts JSONL (SPEC 9): executed, final poses scored");
    auto* p = app.add_option("--poses", args->poses,
                             "Poses JSONL: {\"assembly\": id, \"poses\": {\"Part_n\": [6 numbers], ...}} per line");
    r->excludes(p);
    app.add_option("--pick", args->pick,
                   "Several lines for one assembly: first (first line) | best (lowest assembly CD: an oracle)")
        ->check(CLI::IsMember({"first", "best"}))
        ->capture_default_str();
    app.add_option("--points", args->points, "Surface samples per part")->check(CLI::Range(size_t(1), size_t(1) << 24))->capture_default_str();
    app.add_option("--seed", args->seed, "Sampling seed (with assembly and part ids)")->capture_default_str();
    app.add_option("--tau", args->tau, "PA threshold on a part's CD")->check(CLI::NonNegativeNumber)->capture_default_str();
    app.add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    app.add_option("--out", args->out, "JSON report (raw values: CD, MMD not x1000; PA in [0,1])");
    app.add_option("--points-out", args->points_out, "Write the clouds as DIR/<assembly>/<part>.{pred,gt}.ply");
    app.add_flag("--strict", args->strict, "Exit 1 when any input line is bad");
    app.add_option("--device", args->device, "cpu|cuda|auto (auto: cuda when built with it and a GPU is present)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}))
        ->capture_default_str();
    app.add_option("--gpu-cache-mb", args->gpu_cache_mb, "Bound of the GPU's surface-sample cache (LRU by assembly), MiB")
        ->check(CLI::Range(size_t(1), size_t(1) << 20))
        ->capture_default_str();
    return [args] { return run_eval(*args); };
}

}  // namespace cadmate::cli
