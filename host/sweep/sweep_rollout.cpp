#include "sweep/sweep_rollout.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "sweep/flat_moves.hpp"
#if defined(CADMATE_HAVE_CUDA)
#include "kernels/sweep/gpu_sweep.hpp"
#endif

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

BatchSweepFunction make_gpu_batch_sweep_function(GeometryCache& cache, const SweepOptions& options,
                                                 SweepTotals* totals) {
#if defined(CADMATE_HAVE_CUDA)
    return [&cache, options, totals](const std::vector<const Assembly*>& assemblies,
                                     const std::vector<const Execution*>& executions) {
        std::vector<std::shared_ptr<const AssemblyGeometry>> geometry(assemblies.size());
        std::vector<SweepMoveRef> refs;
        for (size_t i = 0; i < assemblies.size(); ++i) {
            geometry[i] = cache.get(*assemblies[i]);
            for (const ExecutedMove& mv : executions[i]->moves) refs.push_back({assemblies[i], geometry[i].get(), &mv});
        }
        gpu::GpuSweepStats stats;
        const std::vector<TurnCollision> flat = gpu::sweep_moves_cuda(refs, options, &stats);
        std::vector<std::vector<TurnCollision>> out(assemblies.size());
        size_t k = 0;
        for (size_t i = 0; i < assemblies.size(); ++i)
            for (size_t m = 0; m < executions[i]->moves.size(); ++m) out[i].push_back(flat[k++]);
        spdlog::info("gpu sweep: {} moves, {} dense poses, {} (pose, part) items, {} tested in {} rounds ({} under "
                     "chunk certificates, {}/{} proven) | upload {:.1f} ms ({} geometries new, {} cached), "
                     "integration {:.1f} ms, sweep {:.1f} ms, results {:.1f} ms{}",
                     stats.moves, stats.poses, stats.items, stats.tested, stats.rounds, stats.shallow_tests,
                     stats.chunks_proven, stats.chunk_tries, stats.upload_ms,
                     stats.cache_misses, stats.cache_hits, stats.integrate_ms, stats.sweep_ms, stats.download_ms,
                     stats.cpu_moves ? fmt::format(" ({} over-long moves on the CPU)", stats.cpu_moves) : "");
        if (totals) {
            totals->poses += stats.poses;
            totals->checked += stats.tested;  // (pose, part) items tested
            totals->pair_tests += stats.tested - stats.shallow_tests;
            totals->sweeps += refs.size();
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

}  // namespace cadmate
