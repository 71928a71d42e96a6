// Sweep throughput (issue 3): 10-part synthetic assemblies with ~2k triangles a part,
// eps 0.01, step = eps. Moves are the GT trajectories and noisy copies of them (actions
// jittered by 0.05 in translation, 0.01 rad in rotation), swept against the placed set.
//   BM_Sweep/0 = dense (every pose), BM_Sweep/1 = default (conservative advancement).
// Counters: sweeps/s, checked poses/s, dense-schedule poses, share of poses skipped.
// CADMATE_BENCH_SWEEP_ASSEMBLIES (default 2) and CADMATE_BENCH_SWEEP_MOVES (GT moves per
// assembly, default all) shrink the run.
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "core/rng.hpp"
#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "sweep/sweep.hpp"
#include "synth/synth.hpp"
#include "sweep_workload.hpp"

using namespace cadmate;

namespace {

struct Workload {
    std::vector<Assembly> assemblies;
    std::vector<std::pair<size_t, ExecutedMove>> moves;  // (assembly, move)
    GeometryCache cache;
};

Workload& workload() {
    static Workload w;
    static bool ready = [] {
        const int count =
            std::getenv("CADMATE_BENCH_SWEEP_ASSEMBLIES") ? std::atoi(std::getenv("CADMATE_BENCH_SWEEP_ASSEMBLIES")) : 2;
        const size_t max_moves =
            std::getenv("CADMATE_BENCH_SWEEP_MOVES") ? size_t(std::atoi(std::getenv("CADMATE_BENCH_SWEEP_MOVES"))) : 1000000;
        w.assemblies = sweep_bench::assemblies(count);
        Rng rng(sweep_bench::kNoiseSeed);
        for (size_t i = 0; i < w.assemblies.size(); ++i) {
            const Assembly& a = w.assemblies[i];
            const Execution gt = execute_rollout(a, parse_plain(gt_plain_text(a)));
            for (const ExecutedMove& mv : gt.moves) {
                if (w.moves.size() >= 2 * max_moves) break;
                w.moves.push_back({i, mv});
                w.moves.push_back({i, sweep_bench::jittered(mv, rng)});
            }
            w.cache.get(a);  // build geometry outside the timed loop
        }
        return true;
    }();
    (void)ready;
    return w;
}

void BM_Sweep(benchmark::State& state) {
    Workload& w = workload();
    SweepOptions opt;
    opt.dense = state.range(0) == 0;
    SweepStats stats;
    size_t collided = 0;
    for (auto _ : state) {
        stats = SweepStats{};
        collided = 0;
        for (const auto& [ai, mv] : w.moves) {
            const Assembly& a = w.assemblies[ai];
            collided += sweep_move(a, *w.cache.get(a), mv, opt, &stats).collided;
        }
    }
    const double n = double(state.iterations());
    state.counters["sweeps_per_s"] = benchmark::Counter(n * double(w.moves.size()), benchmark::Counter::kIsRate);
    state.counters["checked_poses_per_s"] = benchmark::Counter(n * double(stats.checked), benchmark::Counter::kIsRate);
    state.counters["dense_poses"] = double(stats.poses);
    state.counters["checked_poses"] = double(stats.checked);
    state.counters["skipped_share"] = stats.poses ? 1.0 - double(stats.checked) / double(stats.poses) : 0.0;
    state.counters["collided"] = double(collided);
    state.counters["moves"] = double(w.moves.size());
}
BENCHMARK(BM_Sweep)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
