#include "sweep/sweep_rollout.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <numeric>
#include <unordered_map>
#include <stdexcept>

#include "sweep/flat_moves.hpp"
#include "sweep/move_reuse.hpp"
#if defined(CADMATE_HAVE_CUDA)
#include "kernels/sweep/gpu_sweep.hpp"
#endif

namespace cadmate {

namespace {

uint64_t elapsed_ns(std::chrono::steady_clock::time_point t0) {
    return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
}

// Every move of the batch, in execution order, and the distinct ones to sweep.
struct BatchMoves {
    std::vector<std::shared_ptr<const AssemblyGeometry>> geometry;  // kept alive for the refs
    std::vector<SweepMoveRef> refs;
    DistinctMoves distinct;
};

BatchMoves gather_moves(GeometryCache& cache, const SweepOptions& options, const std::vector<const Assembly*>& assemblies,
                        const std::vector<const Execution*>& executions, SweepTotals* totals) {
    const auto t0 = std::chrono::steady_clock::now();
    BatchMoves b;
    b.geometry.resize(assemblies.size());
    // A batch's new assemblies build in parallel (G rollouts share one: ask once per
    // assembly object, then look the rest up).
    std::vector<const Assembly*> unique;
    std::unordered_map<const Assembly*, size_t> first;
    for (const Assembly* a : assemblies)
        if (first.emplace(a, unique.size()).second) unique.push_back(a);
    std::vector<std::shared_ptr<const AssemblyGeometry>> got(unique.size());
    tbb::parallel_for(size_t(0), unique.size(), [&](size_t u) { got[u] = cache.get(*unique[u]); });
    for (size_t i = 0; i < assemblies.size(); ++i) {
        b.geometry[i] = got[first.at(assemblies[i])];
        for (const ExecutedMove& mv : executions[i]->moves) b.refs.push_back({assemblies[i], b.geometry[i].get(), &mv});
    }
    b.distinct = distinct_moves(b.refs, options.reuse_identical_moves, options.collide_with_all);
    if (totals) totals->geometry_ns += elapsed_ns(t0);
    return b;
}

// One vector per execution from the distinct moves' results.
std::vector<std::vector<TurnCollision>> scatter(const BatchMoves& b, const std::vector<const Execution*>& executions,
                                                const std::vector<TurnCollision>& swept) {
    std::vector<std::vector<TurnCollision>> out(executions.size());
    size_t k = 0;
    for (size_t i = 0; i < executions.size(); ++i)
        for (size_t m = 0; m < executions[i]->moves.size(); ++m, ++k) out[i].push_back(swept[b.distinct.of_ref[k]]);
    return out;
}

}  // namespace

SweepFunction make_sweep_function(GeometryCache& cache, const SweepOptions& options, SweepTotals* totals) {
    return [&cache, options, totals](const Assembly& a, const Execution& ex) {
        const auto geometry = cache.get(a);
        std::vector<TurnCollision> out;
        out.reserve(ex.moves.size());
        SweepStats stats;
        for (const ExecutedMove& mv : ex.moves) out.push_back(sweep_move(a, *geometry, mv, options, &stats));
        if (totals) {
            totals->add_work(stats);
            totals->sweeps += ex.moves.size();
        }
        return out;
    };
}

BatchSweepFunction make_cpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals) {
    return [&cache, options, totals](const std::vector<const Assembly*>& assemblies,
                                     const std::vector<const Execution*>& executions, const SweepProgress& progress) {
        const BatchMoves b = gather_moves(cache, options, assemblies, executions, totals);
        const size_t n = b.distinct.refs.size();
        // Per distinct move, the execution of each move that takes its result; per execution,
        // its moves not yet swept.
        std::vector<std::vector<uint32_t>> waiting(n);
        std::vector<std::atomic<uint32_t>> left(executions.size());
        size_t k = 0;
        for (size_t i = 0; i < executions.size(); ++i) {
            left[i] = uint32_t(executions[i]->moves.size());
            for (size_t m = 0; m < executions[i]->moves.size(); ++m, ++k) waiting[b.distinct.of_ref[k]].push_back(uint32_t(i));
        }
        std::atomic<size_t> done{0};
        for (size_t i = 0; i < executions.size(); ++i) done += left[i] == 0;
        if (progress && done) progress(done);

        // Longest first from one queue: a long move taken last would set the batch's tail
        // (greedy longest-processing-time; the result does not depend on the order).
        std::vector<double> cost(n);
        for (size_t d = 0; d < n; ++d) {
            const SweepMoveRef& ref = b.distinct.refs[d];
            cost[d] = sweep_cost_estimate(*ref.assembly, *ref.geometry, *ref.move, options);
        }
        std::vector<size_t> order(n);
        std::iota(order.begin(), order.end(), size_t(0));
        std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return cost[x] > cost[y]; });
        std::atomic<size_t> next{0};
        std::vector<TurnCollision> swept(n);
        const size_t workers = std::min<size_t>(n, size_t(tbb::this_task_arena::max_concurrency()));
        tbb::parallel_for(size_t(0), workers, [&](size_t) {
            for (size_t q; (q = next.fetch_add(1)) < n;) {
                const size_t d = order[q];
                const SweepMoveRef& ref = b.distinct.refs[d];
                SweepStats stats;
                swept[d] = sweep_move(*ref.assembly, *ref.geometry, *ref.move, options, &stats);
                if (totals) totals->add_work(stats);
                for (uint32_t e : waiting[d])
                    if (left[e].fetch_sub(1) == 1) {
                        const size_t now = done.fetch_add(1) + 1;
                        if (progress) progress(now);
                    }
            }
        });
        if (totals) {
            totals->sweeps += b.refs.size();
            totals->reused += b.refs.size() - n;
        }
        return scatter(b, executions, swept);
    };
}

BatchSweepFunction make_gpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals) {
#if defined(CADMATE_HAVE_CUDA)
    return [&cache, options, totals](const std::vector<const Assembly*>& assemblies,
                                     const std::vector<const Execution*>& executions, const SweepProgress& progress) {
        const BatchMoves b = gather_moves(cache, options, assemblies, executions, totals);
        gpu::GpuSweepStats stats;
        const std::vector<TurnCollision> swept = gpu::sweep_moves_cuda(b.distinct.refs, options, &stats);
        const std::vector<std::vector<TurnCollision>> out = scatter(b, executions, swept);
        if (progress) progress(executions.size());  // one launch: all at once
        spdlog::info("gpu sweep: {} moves ({} identical to an earlier one, not swept again), {} dense poses, "
                     "{} (pose, part) items, {} tested in {} rounds ({} under chunk certificates, {}/{} proven) | "
                     "upload {:.1f} ms ({} geometries new, {} cached), integration {:.1f} ms, sweep {:.1f} ms, "
                     "results {:.1f} ms{}{}",
                     b.refs.size(), b.refs.size() - b.distinct.refs.size(), stats.poses, stats.items, stats.tested,
                     stats.rounds, stats.shallow_tests, stats.chunks_proven, stats.chunk_tries, stats.upload_ms,
                     stats.cache_misses, stats.cache_hits, stats.integrate_ms, stats.sweep_ms, stats.download_ms,
                     stats.cpu_moves ? fmt::format(" ({} moves swept on the CPU: {} handed over, {} stolen, the rest "
                                                   "over-long)",
                                                   stats.cpu_moves, stats.handed_moves, stats.stolen_moves)
                                     : "",
                     stats.cpu_moves ? fmt::format(", waited {:.1f} ms for the CPU's moves", stats.cpu_wait_ms) : "");
        std::string rounds;
        for (const gpu::GpuRoundStats& r : stats.round_stats)
            rounds += fmt::format("{}stride {}: {} items ({} shallow, {} pair pieces, {} deferred to the CPU) {:.1f} ms "
                                  "({:.1f} on the GPU), longest item {:.2f} ms, piece {:.2f} ms; {} certificates ({} "
                                  "proven, {} pieces, {} deferred) {:.1f} ms, longest piece {:.2f} ms; {} moves handed "
                                  "to the CPU",
                                  rounds.empty() ? "" : " | ", r.stride, r.items, r.shallow, r.pair_pieces, r.deferred,
                                  r.test_ms, r.gpu_test_ms, r.test_item_max_ms, r.pair_piece_max_ms, r.cert_tries,
                                  r.cert_proven, r.cert_pieces, r.deferred_pieces, r.cert_ms, r.piece_max_ms, r.handed);
        spdlog::info("gpu sweep rounds ({}): {}", gpu::sweep_tuning_text(gpu::sweep_tuning()), rounds);
        if (totals) {
            totals->poses += stats.poses;
            // Tested: (pose, part) items on the GPU, poses in the moves the CPU swept (SweepStats).
            totals->checked += stats.tested + stats.cpu_work.checked;
            totals->pair_tests += stats.tested - stats.shallow_tests + stats.cpu_work.pair_tests;
            totals->chunk_tries += stats.chunk_tries + stats.cpu_work.chunk_tries;
            totals->chunks_proven += stats.chunks_proven + stats.cpu_work.chunks_proven;
            totals->shallow_tests += stats.shallow_tests + stats.cpu_work.shallow_tests;
            totals->sweeps += b.refs.size();
            totals->reused += b.refs.size() - b.distinct.refs.size();
            totals->upload_ns += uint64_t(stats.upload_ms * 1e6);
            totals->integrate_ns += uint64_t(stats.integrate_ms * 1e6);
            totals->device_sweep_ns += uint64_t(stats.sweep_ms * 1e6);
            totals->results_ns += uint64_t(stats.download_ms * 1e6);
        }
        return out;
    };
#else
    (void)cache;
    (void)options;
    (void)totals;
    throw std::runtime_error("this build has no CUDA kernels (configure with a CUDA toolkit for --device cuda)");
#endif
}

BatchSweepFunction make_batch_sweep_function(bool on_gpu, GeometryCache& cache, const SweepOptions& options,
                                             SweepTotals* totals) {
    return on_gpu ? make_gpu_batch_sweep_function(cache, options, totals)
                  : make_cpu_batch_sweep_function(cache, options, totals);
}

std::vector<const Execution*> ExecutedBatch::pointers() const {
    std::vector<const Execution*> p;
    p.reserve(executions.size());
    for (const Execution& e : executions) p.push_back(&e);
    return p;
}

ExecutedBatch execute_for_sweeps(const Dataset& dataset, const std::vector<RolloutRecord>& records) {
    ExecutedBatch b;
    for (const RolloutRecord& rec : records) {
        const Assembly* a = rec.error.empty() ? dataset.find(rec.assembly) : nullptr;
        if (!a) continue;
        b.assemblies.push_back(a);
        b.executions.push_back(execute_rollout(*a, parse_record(rec)));
    }
    return b;
}

}  // namespace cadmate
