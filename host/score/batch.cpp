#include "score/batch.hpp"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <memory>

#include "execute/execute.hpp"
#include "score/advantages.hpp"

namespace cadmate {

RolloutResult score_record(const Dataset& dataset, const RolloutRecord& rec, const BatchOptions& opt) {
    RolloutResult res;
    if (!rec.error.empty()) {
        res.error = rec.error;
        return res;
    }
    const Assembly* a = dataset.find(rec.assembly);
    if (!a) {
        auto f = dataset.failed.find(rec.assembly);
        res.error = f != dataset.failed.end()
                        ? "line " + std::to_string(rec.line) + ": assembly " + rec.assembly + " failed to load: " + f->second
                        : "line " + std::to_string(rec.line) + ": unknown assembly " + rec.assembly;
        return res;
    }
    const ParsedResponse parsed = parse_record(rec);
    const Execution ex = execute_rollout(*a, parsed);
    std::vector<TurnCollision> collisions;
    if (opt.collisions.on) collisions = opt.sweep(*a, ex);
    res.score = score_rollout(*a, ex, opt.config, opt.collisions.on ? &collisions : nullptr);
    res.errors = ex.errors;
    res.ok = true;
    return res;
}

std::vector<RolloutResult> score_batch(const Dataset& dataset, const std::vector<RolloutRecord>& rollouts,
                                       const BatchOptions& opt) {
    std::vector<RolloutResult> results(rollouts.size());
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    std::atomic<size_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rollouts.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) results[i] = score_record(dataset, rollouts[i], opt);
        const size_t d = done.fetch_add(r.size()) + r.size();
        if (opt.progress) opt.progress(d);
    });

    std::vector<std::string> groups(rollouts.size());
    std::vector<double> rewards(rollouts.size(), 0.0);
    std::vector<char> valid(rollouts.size(), 0);
    for (size_t i = 0; i < rollouts.size(); ++i) {
        groups[i] = rollouts[i].group;
        rewards[i] = results[i].score.reward;
        valid[i] = results[i].ok;
    }
    const auto adv = batch_advantages(groups, rewards, valid, opt.config);
    for (size_t i = 0; i < results.size(); ++i) results[i].advantage = adv[i];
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
