// Reward throughput with collisions off (issue 2): 100k rollouts of the embedded-default
// kinds (exact, noisy, malformed, missing parts) over synthetic assemblies of 2-15 parts.
//   BM_RewardEndToEnd: JSONL text -> records -> parse/execute/score -> rewards JSONL text
//   BM_ScoreOnly:      pre-read records -> parse/execute/score (no JSON in or out)
// Run: ./build/bench_reward [--benchmark_filter=...]; threads via CADMATE_BENCH_THREADS (default: all).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <sstream>

#include "data/embedded_default.hpp"
#include "report/rewards_writer.hpp"
#include "score/batch.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

constexpr size_t kRollouts = 100000;

struct Workload {
    Dataset dataset;
    std::string jsonl;
    std::vector<RolloutRecord> records;
};

const Workload& workload() {
    static const Workload w = [] {
        Workload w;
        SynthOptions so;
        so.seed = 99;
        so.count = 125;
        so.min_parts = 2;
        so.max_parts = 15;
        so.segments = 16;
        w.dataset.assemblies = synth_dataset(so);
        w.dataset.reindex();
        const auto lines = rollouts_around_gt(w.dataset, kRollouts / so.count, 7);
        for (const auto& l : lines) w.jsonl += l + "\n";
        std::istringstream in(w.jsonl);
        w.records = read_rollouts(in, "bench");
        return w;
    }();
    return w;
}

BatchOptions options() {
    BatchOptions o;
    if (const char* t = std::getenv("CADMATE_BENCH_THREADS")) o.threads = std::atoi(t);
    return o;
}

void BM_RewardEndToEnd(benchmark::State& state) {
    const Workload& w = workload();
    const BatchOptions opt = options();
    size_t bytes_out = 0;
    for (auto _ : state) {
        std::istringstream in(w.jsonl);
        const auto records = read_rollouts(in, "bench");
        const auto results = score_batch(w.dataset, records, opt);
        std::ostringstream out;
        write_rewards(out, records, results, opt.collisions);
        bytes_out = out.str().size();
        benchmark::DoNotOptimize(bytes_out);
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(w.records.size()));
    state.counters["rollouts"] = double(w.records.size());
    state.counters["MB_in"] = double(w.jsonl.size()) / 1e6;
    state.counters["MB_out"] = double(bytes_out) / 1e6;
}
BENCHMARK(BM_RewardEndToEnd)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_ScoreOnly(benchmark::State& state) {
    const Workload& w = workload();
    const BatchOptions opt = options();
    for (auto _ : state) {
        auto results = score_batch(w.dataset, w.records, opt);
        benchmark::DoNotOptimize(results.data());
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(w.records.size()));
}
BENCHMARK(BM_ScoreOnly)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
