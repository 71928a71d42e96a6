#include "score/batch.hpp"

#include <chrono>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <memory>

#include "execute/execute.hpp"
#include "score/advantages.hpp"

namespace cadmate {

namespace {

// The record's assembly, or the reason it cannot be scored (in res.error).
const Assembly* find_assembly(const Dataset& dataset, const RolloutRecord& rec, RolloutResult& res) {
    if (!rec.error.empty()) {
        res.error = rec.error;
        return nullptr;
    }
    const Assembly* a = dataset.find(rec.assembly);
    if (!a) {
        auto f = dataset.failed.find(rec.assembly);
        res.error = f != dataset.failed.end()
                        ? "line " + std::to_string(rec.line) + ": assembly " + rec.assembly + " failed to load: " + f->second
                        : "line " + std::to_string(rec.line) + ": unknown assembly " + rec.assembly;
    }
    return a;
}

void finish(const Assembly& a, const Execution& ex, const std::vector<TurnCollision>* collisions,
            const BatchOptions& opt, RolloutResult& res) {
    res.score = score_rollout(a, ex, opt.config, opt.collisions.on ? collisions : nullptr);
    res.errors = ex.errors;
    res.ok = true;
}

// parse + execute everything, one batched sweep, then score (BatchOptions::batch_sweep).
void score_batch_phased(const Dataset& dataset, const std::vector<RolloutRecord>& rollouts, const BatchOptions& opt,
                        std::vector<RolloutResult>& results) {
    using clock = std::chrono::steady_clock;
    const auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
    const auto t0 = clock::now();
    std::vector<const Assembly*> assemblies(rollouts.size(), nullptr);
    std::vector<Execution> executions(rollouts.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rollouts.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            assemblies[i] = find_assembly(dataset, rollouts[i], results[i]);
            if (assemblies[i]) executions[i] = execute_rollout(*assemblies[i], parse_record(rollouts[i]));
        }
    });
    std::vector<const Assembly*> a_in;
    std::vector<const Execution*> e_in;
    std::vector<size_t> which;
    for (size_t i = 0; i < rollouts.size(); ++i)
        if (assemblies[i]) {
            a_in.push_back(assemblies[i]);
            e_in.push_back(&executions[i]);
            which.push_back(i);
        }
    // Progress counts rollouts whose sweeps are done (the rest of the work is milliseconds);
    // those that cannot be scored are done from the start.
    const size_t unscorable = rollouts.size() - which.size();
    SweepProgress progress;
    if (opt.progress) progress = [&](size_t swept) { opt.progress(unscorable + swept); };
    const auto t1 = clock::now();
    const std::vector<std::vector<TurnCollision>> swept = opt.batch_sweep(a_in, e_in, progress);
    const auto t2 = clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, which.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k != r.end(); ++k) finish(*a_in[k], *e_in[k], &swept[k], opt, results[which[k]]);
    });
    if (opt.progress) opt.progress(rollouts.size());
    if (opt.timings) {
        opt.timings->parse_execute_s = seconds(t0, t1);
        opt.timings->sweep_s = seconds(t1, t2);
        opt.timings->score_s = seconds(t2, clock::now());  // the advantages are added by the caller
    }
}

}  // namespace

RolloutResult score_record(const Dataset& dataset, const RolloutRecord& rec, const BatchOptions& opt) {
    RolloutResult res;
    const Assembly* a = find_assembly(dataset, rec, res);
    if (!a) return res;
    const ParsedResponse parsed = parse_record(rec);
    const Execution ex = execute_rollout(*a, parsed);
    std::vector<TurnCollision> collisions;
    if (opt.collisions.on) {
        if (opt.sweep) {
            collisions = opt.sweep(*a, ex);
        } else {
            collisions = opt.batch_sweep({a}, {&ex}, {}).front();
        }
    }
    finish(*a, ex, &collisions, opt, res);
    return res;
}

std::vector<RolloutResult> score_batch(const Dataset& dataset, const std::vector<RolloutRecord>& rollouts,
                                       const BatchOptions& opt) {
    std::vector<RolloutResult> results(rollouts.size());
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    const bool phased = opt.collisions.on && opt.batch_sweep;
    if (phased) {
        score_batch_phased(dataset, rollouts, opt, results);
    } else {
        std::atomic<size_t> done{0};
        // With sweeps one rollout is milliseconds to seconds of work: split down to single
        // rollouts so a small batch (a server's) still uses every core.
        const size_t grain = opt.collisions.on ? 1 : 64;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, rollouts.size(), grain), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) results[i] = score_record(dataset, rollouts[i], opt);
            const size_t d = done.fetch_add(r.size()) + r.size();
            if (opt.progress) opt.progress(d);
        });
    }

    std::vector<std::string> groups(rollouts.size());
    std::vector<double> rewards(rollouts.size(), 0.0);
    std::vector<char> valid(rollouts.size(), 0);
    for (size_t i = 0; i < rollouts.size(); ++i) {
        groups[i] = rollouts[i].group;
        rewards[i] = results[i].score.reward;
        valid[i] = results[i].ok;
    }
    const auto t_adv = std::chrono::steady_clock::now();
    const auto adv = batch_advantages(groups, rewards, valid, opt.config);
    for (size_t i = 0; i < results.size(); ++i) results[i].advantage = adv[i];
    if (opt.timings && phased)
        opt.timings->score_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_adv).count();
    return results;
}

BatchSummary summarize(const std::vector<RolloutResult>& results) {
    BatchSummary s;
    s.rollouts = results.size();
    for (const auto& r : results) {
        if (!r.ok) {
            ++s.bad;
            continue;
        }
        ++s.scored;
        s.mean_reward += r.score.reward;
        s.pass_rate += r.score.passed ? 1 : 0;
        s.format_rate += r.score.format;
        s.mean_spatial += r.score.spatial;
        s.mean_collision_free += r.score.collision_free;
    }
    if (s.scored) {
        const double n = double(s.scored);
        s.mean_reward /= n;
        s.pass_rate /= n;
        s.format_rate /= n;
        s.mean_spatial /= n;
        s.mean_collision_free /= n;
    }
    return s;
}

}  // namespace cadmate
