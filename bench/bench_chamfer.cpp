// Chamfer distance and MMD throughput (issue 4): cloud pairs/s for 2048 vs 2048 points
// (k-d trees built per pair, and prebuilt), surface sampling, and MMD over N x N
// assemblies (N from CADMATE_BENCH_MMD_N, default 24) with and without the exact pruning.
// The MMD counters extrapolate to 1000 x 1000 by the N^2 pair count (exact for the
// unpruned scan, whose cost is pairs x cloud size; the pruned one depends on the data).
//
//   ./build-metrics/bench_chamfer --benchmark_filter=Pair
//   CADMATE_BENCH_MMD_N=48 ./build-metrics/bench_chamfer --benchmark_filter=Mmd
#include <benchmark/benchmark.h>

#include <oneapi/tbb/global_control.h>

#include <chrono>
#include <cstdlib>
#include <memory>

#include "core/rng.hpp"
#include "metrics/chamfer.hpp"
#include "metrics/eval_metrics.hpp"
#include "metrics/surface_sampling.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

int env_int(const char* name, int fallback) {
    const char* v = std::getenv(name);
    return v && std::atoi(v) > 0 ? std::atoi(v) : fallback;
}

// One synthetic part sampled twice: at its GT pose and slightly off (a typical prediction).
struct PartPair {
    Cloud gt, pred;
};
const PartPair& part_pair() {
    static const PartPair pp = [] {
        SynthOptions so;
        so.seed = 3;
        so.min_parts = so.max_parts = 4;
        const Assembly a = synth_assembly(so, 0);
        const AssemblySamples s = sample_assembly(a, 2048, 0);
        const Part& p = a.parts[1];
        PartPair out;
        place_points(s.local[1], p.final_pose, s.norm.centre, s.norm.side, out.gt);
        place_points(s.local[1], add(p.final_pose, {0.2, -0.1, 0.05, 0.02, 0, 0.05}), s.norm.centre, s.norm.side,
                     out.pred);
        return out;
    }();
    return pp;
}

void BM_ChamferPair2048(benchmark::State& state) {
    const PartPair& pp = part_pair();
    for (auto _ : state) benchmark::DoNotOptimize(chamfer_distance(pp.pred, pp.gt));  // two tree builds + CD
    state.SetItemsProcessed(state.iterations());
    state.counters["pairs_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ChamferPair2048)->Unit(benchmark::kMicrosecond);

void BM_ChamferPair2048Prebuilt(benchmark::State& state) {
    const PartPair& pp = part_pair();
    const CloudIndex a(pp.pred), b(pp.gt);
    for (auto _ : state) benchmark::DoNotOptimize(chamfer_distance(a, b));
    state.counters["pairs_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ChamferPair2048Prebuilt)->Unit(benchmark::kMicrosecond);

void BM_TreeBuild2048(benchmark::State& state) {
    const PartPair& pp = part_pair();
    for (auto _ : state) {
        CloudIndex a(pp.gt);
        benchmark::DoNotOptimize(a.size());
    }
}
BENCHMARK(BM_TreeBuild2048)->Unit(benchmark::kMicrosecond);

void BM_SampleSurface2048(benchmark::State& state) {
    SynthOptions so;
    so.seed = 3;
    so.min_parts = so.max_parts = 4;
    const Assembly a = synth_assembly(so, 0);
    const Mesh& m = *a.parts[1].mesh;
    for (auto _ : state) benchmark::DoNotOptimize(sample_surface(m, 2048, 1).data());
    state.counters["triangles"] = double(m.triangles.size());
}
BENCHMARK(BM_SampleSurface2048)->Unit(benchmark::kMicrosecond);

// N GT assemblies (synth, 2-15 parts) and N predictions (each movable part perturbed by up
// to 0.3 in translation and 0.1 rad per angle), 2048 points per part, union clouds.
struct MmdSets {
    std::vector<CloudIndex> gt, gen;
    double mean_points = 0;
};
const MmdSets& mmd_sets(int n) {
    static std::unique_ptr<MmdSets> sets;
    static int made = -1;
    if (made == n) return *sets;
    sets = std::make_unique<MmdSets>();
    SynthOptions so;
    so.seed = 17;
    so.count = n;
    so.min_parts = 2;
    so.max_parts = 15;
    Rng rng(99);
    double points = 0;
    for (int i = 0; i < n; ++i) {
        const Assembly a = synth_assembly(so, i);
        const AssemblySamples s = sample_assembly(a, 2048, 0);
        std::vector<Pose> pred;
        for (const Part& p : a.parts) {
            Pose q = p.final_pose;
            if (p.id != a.base)
                for (int k = 0; k < 6; ++k) q[size_t(k)] += k < 3 ? rng.uniform(-0.3, 0.3) : rng.uniform(-0.1, 0.1);
            pred.push_back(q);
        }
        sets->gt.emplace_back(union_of_parts(place_parts_gt(s, a)));
        sets->gen.emplace_back(union_of_parts(place_parts(s, pred)));
        points += double(sets->gt.back().size());
    }
    sets->mean_points = points / n;
    made = n;
    return *sets;
}

void BM_Mmd(benchmark::State& state) {
    const int n = env_int("CADMATE_BENCH_MMD_N", 24);
    const MmdSets& s = mmd_sets(n);
    MmdOptions o;
    o.prune = state.range(0) != 0;
    o.paired = o.prune;
    double secs = 0, tried = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto m = mmd_matches(s.gt, s.gen, o);
        secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        benchmark::DoNotOptimize(mmd_value(m));
        for (const auto& x : m) tried += double(x.tried);
    }
    tried /= double(state.iterations());
    secs /= double(state.iterations());
    const double pairs = double(n) * n;
    state.counters["N"] = n;
    state.counters["mean_union_points"] = s.mean_points;
    state.counters["queried_per_gt"] = tried / n;  // generated clouds past the coarse box bound
    state.counters["pairs_per_s"] = pairs / secs;
    state.counters["est_1000x1000_s"] = secs * (1000.0 * 1000.0) / pairs;
}
BENCHMARK(BM_Mmd)->ArgName("prune")->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
