// `cadmate reward`: rollouts JSONL in, rewards JSONL out (SPEC 9, 11).
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <thread>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "cli/scoring_flags.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "report/rewards_writer.hpp"
#include "score/batch.hpp"

namespace cadmate::cli {
namespace {

struct RewardArgs {
    std::string dataset, rollouts, out;
    std::string shard;  // "K/N": score lines i with i mod N == K (0-based line numbers)
    bool strict = false;
    ScoringFlags scoring;
};

// --shard K/N -> (K, N); false when malformed or K >= N.
bool parse_shard(const std::string& s, size_t& k, size_t& n) {
    const size_t slash = s.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == s.size()) return false;
    try {
        size_t used_k = 0, used_n = 0;
        const unsigned long long kk = std::stoull(s.substr(0, slash), &used_k);
        const unsigned long long nn = std::stoull(s.substr(slash + 1), &used_n);
        if (used_k != slash || used_n != s.size() - slash - 1 || s[0] == '-' || s[slash + 1] == '-') return false;
        k = size_t(kk);
        n = size_t(nn);
    } catch (const std::exception&) {
        return false;
    }
    return n >= 1 && k < n;
}

int run_reward(const RewardArgs& args) {
    if (args.dataset.empty() != args.rollouts.empty()) {
        spdlog::error("give both --dataset and --rollouts, or neither for the embedded default");
        return kExitUsage;
    }
    size_t shard_k = 0, shard_n = 1;
    if (!args.shard.empty() && !parse_shard(args.shard, shard_k, shard_n)) {
        spdlog::error("--shard {}: expected K/N with 0 <= K < N (e.g. 0/8)", args.shard);
        return kExitUsage;
    }
    Scoring scoring;
    try {
        scoring = make_scoring(args.scoring);
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return kExitFailure;
    }
    const DeviceChoice& device = scoring.device;
    BatchOptions& opt = scoring.options;
    const SweepTotals& totals = *scoring.totals;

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
    if (shard_n > 1) {
        // Line i (0-based, blank lines counted) goes to shard i mod N; input order is kept.
        // Rollout indices were numbered over the whole file, so they match an unsharded run.
        std::vector<RolloutRecord> mine;
        for (RolloutRecord& r : records)
            if ((r.line - 1) % shard_n == shard_k) mine.push_back(std::move(r));
        spdlog::info("--shard {}/{}: {} of {} rollouts", shard_k, shard_n, mine.size(), records.size());
        records = std::move(mine);
    }
    spdlog::info("{} assemblies, {} rollouts ({:.2f} s to load)", dataset.assemblies.size(), records.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count());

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
                 opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency()), device.detail.c_str());
    if (opt.collisions.on)
        std::fprintf(stderr,
                     "sweeps: %llu moves (%llu identical to one already swept), %llu poses on the dense schedule, %llu "
                     "checked (%.1f%% skipped), %llu pair tests, %llu more under chunk certificates (%llu of %llu "
                     "tries proven); geometry %.2f s (part BVHs and surfaces, built once per assembly and process, "
                     "and the identical-move keys)\n",
                     (unsigned long long)totals.sweeps.load(), (unsigned long long)totals.reused.load(),
                     (unsigned long long)totals.poses.load(),
                     (unsigned long long)totals.checked.load(),
                     totals.poses ? 100.0 * (1.0 - double(totals.checked) / double(totals.poses)) : 0.0,
                     (unsigned long long)totals.pair_tests.load(), (unsigned long long)totals.shallow_tests.load(),
                     (unsigned long long)totals.chunks_proven.load(), (unsigned long long)totals.chunk_tries.load(),
                     double(totals.geometry_ns.load()) * 1e-9);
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
    app.add_option("--shard", args->shard,
                   "K/N: score only lines i with i mod N == K (0-based; offline scoring across ranks, docs/serve.md)");
    app.add_flag("--strict", args->strict, "Exit 1 when any line is bad");
    add_scoring_flags(app, args->scoring);
    return [args] { return run_reward(*args); };
}

}  // namespace cadmate::cli
