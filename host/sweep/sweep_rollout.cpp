#include "sweep/sweep_rollout.hpp"

namespace cadmate {

SweepFunction make_sweep_function(GeometryCache& cache, const SweepOptions& options, SweepTotals* totals) {
    return [&cache, options, totals](const Assembly& a, const Execution& ex) {
        const auto geometry = cache.get(a);
        std::vector<TurnCollision> out;
        out.reserve(ex.moves.size());
        SweepStats stats;
        for (const ExecutedMove& mv : ex.moves) out.push_back(sweep_move(a, *geometry, mv, options, &stats));
        if (totals) {
            totals->poses += stats.poses;
            totals->checked += stats.checked;
            totals->pair_tests += stats.pair_tests;
            totals->patches += stats.patches;
            totals->sweeps += ex.moves.size();
        }
        return out;
    };
}

}  // namespace cadmate
