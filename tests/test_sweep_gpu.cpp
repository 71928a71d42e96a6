// The GPU sweep (kernels/sweep/) against its CPU twins: pose integration bit for bit, and
// whole sweeps of random rollouts over synthetic (and, when present, real) assemblies:
// identical flags, contacts' action, s and part, and bit-identical depths (the pair test is
// one source compiled for both). Skips with a message where no GPU can run.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "data/dataset_io.hpp"
#include "sweep/flat_moves.hpp"
#include "synth/random_rollout.hpp"
#include "synth/synth.hpp"
#if defined(CADMATE_HAVE_CUDA)
#include "kernels/common/device_info.hpp"
#include "kernels/sweep/gpu_sweep.hpp"
#endif

using namespace cadmate;

namespace {

#if defined(CADMATE_HAVE_CUDA)
#define SKIP_WITHOUT_GPU()                                                                       \
    do {                                                                                         \
        if (gpu::cuda_device_count() == 0) GTEST_SKIP() << "no CUDA device: GPU sweep not run"; \
    } while (0)
#else
#define SKIP_WITHOUT_GPU() GTEST_SKIP() << "built without CUDA: GPU sweep not run"
#endif

struct Batch {
    std::vector<Assembly> assemblies;
    GeometryCache cache;
    std::vector<std::shared_ptr<const AssemblyGeometry>> geometry;
    std::vector<Execution> executions;
    std::vector<SweepMoveRef> refs;
};

void make_batch(Batch& b, std::vector<Assembly> assemblies, size_t per_assembly, uint64_t seed) {
    b.assemblies = std::move(assemblies);
    b.executions.reserve(b.assemblies.size() * per_assembly);
    for (size_t i = 0; i < b.assemblies.size(); ++i) {
        b.geometry.push_back(b.cache.get(b.assemblies[i]));
        for (size_t k = 0; k < per_assembly; ++k) {
            Rng rng = Rng::stream(seed, i, k);
            b.executions.push_back(random_rollout(b.assemblies[i], rng));
        }
    }
    for (size_t e = 0; e < b.executions.size(); ++e) {
        const size_t i = e / per_assembly;
        for (const ExecutedMove& mv : b.executions[e].moves)
            b.refs.push_back({&b.assemblies[i], b.geometry[i].get(), &mv});
    }
}

std::vector<Assembly> small_synthetic(uint64_t seed, int count) {
    SynthOptions so;
    so.seed = seed;
    so.count = count;
    so.min_parts = 2;
    so.max_parts = 6;
    so.segments = 8;
    return synth_dataset(so);
}

void expect_same(const TurnCollision& cpu, const TurnCollision& gpu, size_t i) {
    ASSERT_EQ(cpu.collided, gpu.collided) << "move " << i;
    if (!cpu.collided) return;
    EXPECT_EQ(cpu.contact->action, gpu.contact->action) << "move " << i;
    EXPECT_EQ(cpu.contact->s, gpu.contact->s) << "move " << i;
    EXPECT_EQ(cpu.contact->with, gpu.contact->with) << "move " << i;
    EXPECT_EQ(cpu.contact->depth, gpu.contact->depth) << "move " << i;  // bit-identical
}

}  // namespace

TEST(GpuSweep, PoseIntegrationMatchesCpuTwinBitForBit) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Batch b;
    make_batch(b, small_synthetic(21, 12), 8, 5);
    SweepOptions opt;
    FlatMoves cpu_f = flatten_moves(b.refs, opt), gpu_f = flatten_moves(b.refs, opt);
    const auto cpu = integrate_poses_cpu(cpu_f, opt.step);
    const auto gpu = gpu::integrate_poses_cuda(gpu_f, opt.step);
    ASSERT_GT(cpu.size(), 100u);
    ASSERT_EQ(cpu.size(), gpu.size());
    for (size_t i = 0; i < cpu.size(); ++i) {
        ASSERT_EQ(std::memcmp(cpu[i].pose, gpu[i].pose, sizeof(cpu[i].pose)), 0) << i;
        ASSERT_EQ(cpu[i].s, gpu[i].s) << i;
        ASSERT_EQ(cpu[i].step, gpu[i].step) << i;
        ASSERT_EQ(cpu[i].cum, gpu[i].cum) << i;
        ASSERT_EQ(cpu[i].move, gpu[i].move) << i;
        ASSERT_EQ(cpu[i].action, gpu[i].action) << i;
        ASSERT_EQ(cpu[i].local, gpu[i].local) << i;
    }
    for (size_t m = 0; m < cpu_f.moves.size(); ++m) {
        EXPECT_EQ(cpu_f.moves[m].first_pose, gpu_f.moves[m].first_pose);
        EXPECT_EQ(cpu_f.moves[m].num_poses, gpu_f.moves[m].num_poses);
    }
#endif
}

TEST(GpuSweep, MatchesCpuSweepOnRandomSyntheticRollouts) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Batch b;
    make_batch(b, small_synthetic(22, 16), 8, 6);
    for (bool all : {false, true}) {
        SweepOptions opt;
        opt.collide_with_all = all;
        gpu::GpuSweepStats st;
        const auto gpu = gpu::sweep_moves_cuda(b.refs, opt, &st);
        ASSERT_EQ(gpu.size(), b.refs.size());
        size_t collided = 0;
        for (size_t i = 0; i < b.refs.size(); ++i) {
            const TurnCollision cpu = sweep_move(*b.refs[i].assembly, *b.refs[i].geometry, *b.refs[i].move, opt);
            collided += cpu.collided;
            expect_same(cpu, gpu[i], i);
        }
        // The rollouts must exercise both outcomes, or the comparison proves little.
        EXPECT_GT(collided, b.refs.size() / 10);
        EXPECT_LT(collided, b.refs.size());
        EXPECT_GT(st.tested, 0u);
        EXPECT_LT(st.tested, st.items);  // conservative advancement skipped some items
    }
#endif
}

TEST(GpuSweep, GeometryCacheReusesUploadsAcrossBatches) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Batch b;
    make_batch(b, small_synthetic(23, 4), 2, 7);
    SweepOptions opt;
    gpu::set_geometry_cache_bytes(size_t(1) << 30);
    gpu::GpuSweepStats first, second;
    const auto r1 = gpu::sweep_moves_cuda(b.refs, opt, &first);
    const auto r2 = gpu::sweep_moves_cuda(b.refs, opt, &second);
    EXPECT_GT(first.cache_misses, 0u);
    EXPECT_EQ(second.cache_misses, 0u);
    EXPECT_EQ(second.cache_hits, first.cache_misses + first.cache_hits);
    for (size_t i = 0; i < r1.size(); ++i) expect_same(r1[i], r2[i], i);
    // A bound of zero keeps nothing: every batch uploads again, with the same results.
    gpu::set_geometry_cache_bytes(0);
    gpu::GpuSweepStats third;
    const auto r3 = gpu::sweep_moves_cuda(b.refs, opt, &third);
    EXPECT_EQ(third.cache_hits, 0u);
    for (size_t i = 0; i < r1.size(); ++i) expect_same(r1[i], r3[i], i);
    gpu::set_geometry_cache_bytes(size_t(1) << 30);
#endif
}

TEST(GpuSweep, MatchesCpuSweepOnRealAssemblies) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    // CADMATE_REAL_DATA overrides the build-time path (the device machine gets a copy).
    const char* env = std::getenv("CADMATE_REAL_DATA");
    const std::string dir = env ? env : CADMATE_REAL_DATA_DIR;
    if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no real data at " << dir;
    Dataset d = load_dataset(dir);
    std::vector<Assembly> kept;
    for (auto& a : d.assemblies)
        if (a.has_order && kept.size() < 6) kept.push_back(std::move(a));
    Batch b;
    make_batch(b, std::move(kept), 2, 8);
    SweepOptions opt;
    const auto gpu = gpu::sweep_moves_cuda(b.refs, opt);
    for (size_t i = 0; i < b.refs.size(); ++i)
        expect_same(sweep_move(*b.refs[i].assembly, *b.refs[i].geometry, *b.refs[i].move, opt), gpu[i], i);
#endif
}
