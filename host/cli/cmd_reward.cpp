// `cadmate reward`: rollouts JSONL in, rewards JSONL out (SPEC 9, 11).
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <thread>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "cli/reward_flags.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "report/rewards_writer.hpp"
#include "score/batch.hpp"
#include "device/device_select.hpp"
#include "sweep/sweep_rollout.hpp"

namespace cadmate::cli {
namespace {

struct RewardArgs {
    std::string dataset, rollouts, out;
    std::string collisions = "off";
    std::string collide_with = "placed";
    std::string device = "auto";
    std::string sweep = "skip";
    double eps = 0.01;
    double step = -1;  // default: eps
    bool strict = false;
    int threads = 0;
    RewardFlags reward;
};

int run_reward(const RewardArgs& args) {
    if (args.dataset.empty() != args.rollouts.empty()) {
        spdlog::error("give both --dataset and --rollouts, or neither for the embedded default");
        return kExitUsage;
    }
    DeviceChoice device;
    try {
        device = select_device(args.device);
    } catch (const std::exception& e) {
        spdlog::error("--device {}: {}", args.device, e.what());
        return kExitFailure;
    }
    // The GPU runs the sweeps (the work); parsing, execution and rewards stay on the CPU.
    spdlog::info("device: {} ({} requested){}", device.detail, args.device,
                 device.device == Device::Cuda ? ": collision sweeps on the GPU" : "");

    BatchOptions opt;
    opt.config = args.reward.resolve();
    opt.threads = args.threads;
    opt.collisions.on = args.collisions == "on";
    opt.collisions.eps = args.eps;
    opt.collisions.step = args.step > 0 ? args.step : args.eps;
    opt.collisions.collide_with = args.collide_with;

    Dataset dataset;
    std::vector<RolloutRecord> records;
    const auto t_load = std::chrono::steady_clock::now();
    if (args.dataset.empty()) {
        spdlog::info("no --dataset/--rollouts: scoring the embedded default (built-in synthetic set and "
                     "rollouts around its ground truth)");
        EmbeddedDefault d = make_embedded_default();
        dataset = std::move(d.dataset);
        records = std::move(d.rollouts);
    } else {
        LoadOptions lo;
        lo.load_meshes = opt.collisions.on;  // collisions off: poses are all the scoring needs
        dataset = load_dataset(args.dataset, lo);
        for (const auto& w : dataset.warnings) spdlog::warn("{}", w);
        for (const auto& [id, err] : dataset.failed) spdlog::error("assembly {}: {}", id, err);
        records = read_rollouts_file(args.rollouts);
    }
    spdlog::info("{} assemblies, {} rollouts ({:.2f} s to load)", dataset.assemblies.size(), records.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count());
    GeometryCache cache;
    SweepTotals totals;
    if (opt.collisions.on) {
        SweepOptions so;
        so.eps = opt.collisions.eps;
        so.step = opt.collisions.step;
        so.dense = args.sweep == "dense";
        so.collide_with_all = args.collide_with == "all";
        if (device.device == Device::Cuda) {
            if (so.dense) spdlog::warn("--sweep dense: the GPU engine always proves its skipped poses (same results)");
            opt.batch_sweep = make_gpu_batch_sweep_function(cache, so, &totals);
        } else {
            opt.sweep = make_sweep_function(cache, so, &totals);
        }
        spdlog::info("collisions on: eps {}, step {}, collide with {}, {} sweep", so.eps, so.step, args.collide_with,
                     args.sweep);
    } else {
        spdlog::warn("collisions off: collision_free counts executed turns only; the output says \"collisions\": \"off\"");
    }

    ProgressBar bar("reward", records.size());
    opt.progress = [&](size_t done) { bar.update(done); };
    const auto t0 = std::chrono::steady_clock::now();
    const auto results = score_batch(dataset, records, opt);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bar.finish();

    std::unique_ptr<std::ofstream> file;
    if (!args.out.empty()) {
        file = std::make_unique<std::ofstream>(args.out, std::ios::binary);
        if (!*file) {
            spdlog::error("{}: cannot open for writing", args.out);
            return kExitFailure;
        }
    }
    std::ostream& out = file ? *file : std::cout;
    write_rewards(out, records, results, opt.collisions);
    out.flush();
    if (!out) {
        spdlog::error("{}: write failed", args.out.empty() ? "stdout" : args.out);
        return kExitFailure;
    }

    const BatchSummary s = summarize(results);
    for (size_t i = 0; i < results.size(); ++i)
        if (!results[i].ok) spdlog::warn("bad line: {}", results[i].error);
    std::fprintf(stderr,
                 "summary: %zu rollouts (%zu scored, %zu bad lines) | mean reward %.4f | pass rate %.1f%% | "
                 "format rate %.3f | spatial %.4f | collision-free %.4f (collisions %s) | %.0f rollouts/s "
                 "(%d threads, %s)\n",
                 s.rollouts, s.scored, s.bad, s.mean_reward, 100.0 * s.pass_rate, s.format_rate, s.mean_spatial,
                 s.mean_collision_free, opt.collisions.on ? "on" : "off", secs > 0 ? double(s.rollouts) / secs : 0.0,
                 args.threads > 0 ? args.threads : int(std::thread::hardware_concurrency()), device.detail.c_str());
    if (opt.collisions.on)
        std::fprintf(stderr, "sweeps: %llu moves, %llu poses on the dense schedule, %llu checked (%.1f%% skipped), %llu pair tests\n",
                     (unsigned long long)totals.sweeps.load(), (unsigned long long)totals.poses.load(),
                     (unsigned long long)totals.checked.load(),
                     totals.poses ? 100.0 * (1.0 - double(totals.checked) / double(totals.poses)) : 0.0,
                     (unsigned long long)totals.pair_tests.load());
    if (args.strict && s.bad > 0) {
        spdlog::error("--strict: {} bad lines", s.bad);
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace

Runner add_reward(CLI::App& app) {
    auto args = std::make_shared<RewardArgs>();
    app.add_option("--dataset", args->dataset, "Dataset folder (SPEC 2)");
    app.add_option("--rollouts", args->rollouts, "Rollouts JSONL (SPEC 9)");
    app.add_option("--out", args->out, "Rewards JSONL (default: stdout)");
    app.add_option("--eps", args->eps, "Collision tolerance eps")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--step", args->step, "Sweep step (default: eps)")->check(CLI::PositiveNumber);
    app.add_option("--collisions", args->collisions, "on|off")->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    app.add_option("--collide-with", args->collide_with, "placed|all")
        ->check(CLI::IsMember({"placed", "all"}))
        ->capture_default_str();
    app.add_option("--sweep", args->sweep, "skip (conservative advancement) | dense (every pose)")
        ->check(CLI::IsMember({"skip", "dense"}))
        ->capture_default_str();
    app.add_flag("--strict", args->strict, "Exit 1 when any line is bad");
    app.add_option("--device", args->device, "cpu|cuda|auto")->check(CLI::IsMember({"cpu", "cuda", "auto"}))->capture_default_str();
    app.add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    add_reward_flags(app, args->reward);
    return [args] { return run_reward(*args); };
}

}  // namespace cadmate::cli
