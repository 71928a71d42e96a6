// The GPU sweep (kernels/sweep/) against its CPU twins: pose integration bit for bit, and
// whole sweeps of random rollouts over synthetic (and, when present, real) assemblies:
// identical flags, contacts' action, s and part, and bit-identical depths (the pair test is
// one source compiled for both). The chunk certificates alone against the CPU's on random
// near-contact motions, and sweeps of insertions (contact phases, where certificates cover
// poses) against the dense CPU sweep. Skips with a message where no GPU can run.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "chunk_motions.hpp"
#include "core/rng.hpp"
#include "data/dataset_io.hpp"
#include "mesh_builders.hpp"
#include "sweep/chunk_certificate.hpp"
#include "sweep/part_geometry.hpp"
#include "test_assemblies.hpp"
#include "sweep/flat_moves.hpp"
#include "sweep/move_reuse.hpp"
#include "sweep/sweep_rollout.hpp"
#include "data/embedded_default.hpp"
#include "parse/rollout_reader.hpp"
#include "rollout_records.hpp"
#include "sweep_batch.hpp"
#include "execute/execute.hpp"
#include "synth/random_rollout.hpp"
#include "synth/synth.hpp"
#if defined(CADMATE_HAVE_CUDA)
#include "kernels/common/device_info.hpp"
#include "kernels/sweep/gpu_sweep.hpp"
#endif

using namespace cadmate;

namespace {

using test::Batch;
using test::expect_same;
using test::make_batch;
using test::small_synthetic;

#if defined(CADMATE_HAVE_CUDA)
#define SKIP_WITHOUT_GPU()                                                                       \
    do {                                                                                         \
        if (gpu::cuda_device_count() == 0) GTEST_SKIP() << "no CUDA device: GPU sweep not run"; \
    } while (0)
#else
#define SKIP_WITHOUT_GPU() GTEST_SKIP() << "built without CUDA: GPU sweep not run"
#endif


#if defined(CADMATE_HAVE_CUDA)
// GPU schedules to compare with the CPU (results must not depend on them): the built-in one
// (CPU threads stealing moves and taking those of tests past 60 ms), the rounds of the
// twenty-third session without split certificates, deferred tests or CPU share (its full
// tests split into 16 pieces a direction), a fine split with long first strides in the
// kernels of 128 registers deferring every test (in 63 pieces) that runs past 1 ms to the CPU
// piece by piece, the twenty-sixth session's built-in one (whole tests past 20 ms deferred one
// by one), and the moves of tests (in 3 pieces) past 1 ms handed to CPU threads whole.
std::vector<gpu::GpuSweepTuning> tunings() {
    gpu::GpuSweepTuning plain, fine, deferring, handing;
    plain.strides = {64, 16, 4, 1};
    plain.cert_split = 1;
    plain.defer_ms = 0;  // every test on the GPU
    plain.cpu_share = 0;
    plain.pair_split = 16;
    fine.strides = {4096, 512, 32, 2, 1};
    fine.cert_split = 64;
    fine.test_min_blocks = 8;
    fine.defer_ms = 1;  // many tests given up and run again on the CPU
    fine.cpu_share = 0;
    fine.pair_split = 63;  // pieces deferred one by one
    deferring.defer_ms = 20;
    deferring.pair_split = 0;  // whole tests, one a thread
    deferring.cpu_share = 0;
    handing.defer_ms = 1;  // many moves handed over
    handing.cpu_share = 1;
    handing.pair_split = 3;
    return {gpu::GpuSweepTuning{}, plain, fine, deferring, handing};
}

// Every GPU result of b's moves against sweep_move's; returns how many collided.
size_t expect_gpu_matches_sweep_move(const Batch& b, const SweepOptions& opt, const std::vector<TurnCollision>& gpu) {
    size_t collided = 0;
    for (size_t i = 0; i < b.refs.size(); ++i) {
        const TurnCollision cpu = sweep_move(*b.refs[i].assembly, *b.refs[i].geometry, *b.refs[i].move, opt);
        collided += cpu.collided;
        expect_same(cpu, gpu[i], i);
    }
    return collided;
}

// Sets a tuning for one scope and puts the previous one back.
struct TuningScope {
    gpu::GpuSweepTuning before = gpu::sweep_tuning();
    explicit TuningScope(const gpu::GpuSweepTuning& t) { gpu::set_sweep_tuning(t); }
    ~TuningScope() { gpu::set_sweep_tuning(before); }
};
#endif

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

// A batch with nothing to sweep (no rollout moved a part: random weights write no parsable
// action) gives no results and no CUDA error. Found on the device machine on 2026-12-24:
// `cadmate rollout --score --device cuda` stopped on a zero-block launch.
TEST(GpuSweep, EmptyBatchesSweepNothing) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    const SweepOptions opt;
    gpu::GpuSweepStats st;
    EXPECT_TRUE(gpu::sweep_moves_cuda({}, opt, &st).empty());
    EXPECT_EQ(st.moves, 0u);
    EXPECT_EQ(st.poses, 0u);
    FlatMoves f = flatten_moves({}, opt);
    EXPECT_TRUE(gpu::integrate_poses_cuda(f, opt.step).empty());
#endif
}

TEST(GpuSweep, MatchesCpuSweepOnRandomSyntheticRollouts) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Batch b;
    make_batch(b, small_synthetic(22, 16), 8, 6);
    for (bool all : {false, true}) {
      for (const gpu::GpuSweepTuning& t : tunings()) {
        SCOPED_TRACE(gpu::sweep_tuning_text(t) + (all ? " all" : " placed"));
        const TuningScope scope(t);
        SweepOptions opt;
        opt.collide_with_all = all;
        gpu::GpuSweepStats st;
        const auto gpu = gpu::sweep_moves_cuda(b.refs, opt, &st);
        ASSERT_EQ(gpu.size(), b.refs.size());
        const size_t collided = expect_gpu_matches_sweep_move(b, opt, gpu);
        // The rollouts must exercise both outcomes, or the comparison proves little.
        EXPECT_GT(collided, b.refs.size() / 10);
        EXPECT_LT(collided, b.refs.size());
        EXPECT_GT(st.tested, 0u);
        EXPECT_LT(st.tested, st.items);  // conservative advancement skipped some items
        // (A CPU share may leave the last rounds nothing to test.)
        if (t.cpu_share == 0) EXPECT_EQ(st.round_stats.size(), t.strides.size());
        if (t.cpu_share == 1 && t.defer_ms == 1) {  // both processors gave results
            EXPECT_GT(st.handed_moves, 0u);
            EXPECT_LT(st.cpu_moves, st.moves);
        }
        if (t.cpu_share == 0) EXPECT_EQ(st.cpu_moves, 0u);
        EXPECT_EQ(st.cpu_moves, st.handed_moves + st.stolen_moves);  // none over-long here
      }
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

// The split full tests' kernels (split, pieces, combine; deferred pieces run on the CPU or
// their moves handed over) on a batch small enough for the sanitizers: every schedule's
// results against sweep_move. Short deadlines make pieces defer.
TEST(GpuSweep, SplitPairTestsMatchTheCpuOnASmallBatch) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Batch b;
    make_batch(b, small_synthetic(29, 4), 2, 11);
    SweepOptions opt;
    std::vector<gpu::GpuSweepTuning> schedules(3);
    schedules[0].pair_split = 16;
    schedules[0].defer_ms = 0;
    schedules[0].cpu_share = 0;
    schedules[1].pair_split = 3;
    schedules[1].defer_ms = 1;
    schedules[1].cpu_share = 0;
    schedules[2].pair_split = 63;
    schedules[2].defer_ms = 1;
    schedules[2].cpu_share = 1;
    size_t collided = 0;
    for (const gpu::GpuSweepTuning& t : schedules) {
        SCOPED_TRACE(gpu::sweep_tuning_text(t));
        const TuningScope scope(t);
        gpu::GpuSweepStats st;
        const auto gpu = gpu::sweep_moves_cuda(b.refs, opt, &st);
        ASSERT_EQ(gpu.size(), b.refs.size());
        uint64_t pieces = 0;
        for (const gpu::GpuRoundStats& r : st.round_stats) pieces += r.pair_pieces;
        EXPECT_GT(pieces, 0u);  // the split path ran
        collided += expect_gpu_matches_sweep_move(b, opt, gpu);
    }
    EXPECT_GT(collided, 0u);
#endif
}

#if defined(CADMATE_HAVE_CUDA)
// GPU against CPU on random rollouts of up to `max_kept` real assemblies that `keep` takes
// (and that have an order), `per_assembly` rollouts each.
template <class Keep>
void expect_gpu_matches_cpu_on_real(Keep&& keep, size_t max_kept, size_t per_assembly, uint64_t seed) {
    // CADMATE_REAL_DATA overrides the build-time path (the device machine gets a copy).
    const char* env = std::getenv("CADMATE_REAL_DATA");
    const std::string dir = env ? env : CADMATE_REAL_DATA_DIR;
    if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no real data at " << dir;
    Dataset d = load_dataset(dir);
    std::vector<Assembly> kept;
    for (auto& a : d.assemblies)
        if (a.has_order && kept.size() < max_kept && keep(a)) kept.push_back(std::move(a));
    ASSERT_FALSE(kept.empty()) << "no real assembly of the kind the test wants in " << dir;
    Batch b;
    make_batch(b, std::move(kept), per_assembly, seed);
    SweepOptions opt;
    const auto gpu = gpu::sweep_moves_cuda(b.refs, opt);
    for (size_t i = 0; i < b.refs.size(); ++i)
        expect_same(sweep_move(*b.refs[i].assembly, *b.refs[i].geometry, *b.refs[i].move, opt), gpu[i], i);
}
#endif

TEST(GpuSweep, MatchesCpuSweepOnRealAssemblies) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    expect_gpu_matches_cpu_on_real([](const Assembly&) { return true; }, 6, 2, 8);
#endif
}

// The real parts whose winding number is not an integer (open, misoriented or unpaired
// non-manifold edges: AutoMate 01132, 00117, 00192) go through the gradient-bound certificates
// (hd::winding_gradient_bound over the uploaded boundary edges): the GPU must agree there too.
TEST(GpuSweep, MatchesCpuSweepOnRealPartsWithBoundaryEdges) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    const auto open = [](const Assembly& a) {
        for (const auto& p : a.parts)
            if (!mesh_topology(*p.mesh).unbalanced.empty()) return true;
        return false;
    };
    expect_gpu_matches_cpu_on_real(open, 3, 3, 11);
#endif
}

// The certificate kernel against its CPU twin (the same hd source with the CPU's cache): random
// motions of a peg in and around its tight hole and of a block on a face, some proven, some
// refused; every verdict must match.
TEST(GpuSweep, ChunkCertificatesMatchTheCpuTwin) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    using namespace test_meshes;
    constexpr double kEps = 0.01;
    const std::vector<std::pair<Mesh, Mesh>> scenes = {
        {cylinder(0.2, 0.5, 24, Polygon::Inscribed), plate_with_hole(1.0, 0.2, 0.2, 24)},
        {box(0.4, 0.4, 0.2), box(2, 2, 0.5)}};
    Rng rng(2027);
    int proven = 0, refused = 0;
    for (size_t k = 0; k < scenes.size(); ++k) {
        const auto gx = build_part_geometry(scenes[k].first), gy = build_part_geometry(scenes[k].second);
        std::vector<hd::ChunkMotion> motions;
        std::vector<uint8_t> cpu;
        for (int i = 0; i < 48; ++i) {
            const chunk_motions::Motion mo = chunk_motions::random_motion(int(k), rng, kEps);
            const Pose &start = mo.start, &act = mo.act;
            const double s0 = mo.s0, s1 = mo.s1;
            const Pose origin{0, 0, 0, 0, 0, 0};
            motions.push_back(chunk_motion(hd::pose_rigid(origin.data()), start.data(), act.data(), s0, s1, gx->radius));
            cpu.push_back(surfaces_shallow_over_chunk(view(*gx), view(*gy), motions.back(), kEps) ? 1 : 0);
        }
        // One thread a direction, all on the GPU .. many pieces, those past 1 ms on the CPU.
        for (const auto& [split, defer] : {std::pair{1u, 0u}, std::pair{5u, 20u}, std::pair{64u, 1u}}) {
            gpu::GpuSweepTuning t;
            t.cert_split = split;
            t.defer_ms = defer;
            const TuningScope scope(t);
            const std::vector<uint8_t> gpu = gpu::chunk_certificates_cuda(gx, gy, motions, kEps);
            ASSERT_EQ(gpu.size(), cpu.size());
            for (size_t i = 0; i < cpu.size(); ++i)
                EXPECT_EQ(int(gpu[i]), int(cpu[i])) << "scene " << k << " motion " << i << " split " << split;
        }
        for (size_t i = 0; i < cpu.size(); ++i) (cpu[i] ? proven : refused) += 1;
    }
    EXPECT_GE(proven, 10);
    EXPECT_GE(refused, 10);
#endif
}

// Insertions (a peg lowered into its tight hole with small offsets, tilts and turns, some
// pressed into the wall): the GPU sweep, whose certificates cover contact poses, gives the
// dense CPU sweep's results, and the same with its certificates off.
TEST(GpuSweep, InsertionsKeepTheDenseVerdictsUnderChunkCertificates) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    using namespace test_meshes;
    constexpr double kEps = 0.01;
    const Assembly a = test_assemblies::two_parts("gpu-insertions", plate_with_hole(1.0, 0.2, 0.2, 24),
                                                  cylinder(0.2, 0.5, 24, Polygon::Inscribed), {0, 0, 0.5, 0, 0, 0});
    GeometryCache cache;
    const auto g = cache.get(a);
    Rng rng(8);
    std::vector<ExecutedMove> moves(40);
    for (size_t i = 0; i < moves.size(); ++i) moves[i] = chunk_motions::random_insertion(a, int(i), rng, kEps);
    std::vector<SweepMoveRef> refs;
    for (const ExecutedMove& mv : moves) refs.push_back({&a, g.get(), &mv});
    SweepOptions dense;
    dense.dense = true;
    size_t collided = 0;
    for (bool chunks : {true, false})
      for (const gpu::GpuSweepTuning& t : tunings()) {
        SCOPED_TRACE(gpu::sweep_tuning_text(t));
        const TuningScope scope(t);
        SweepOptions opt;
        opt.chunk_certificates = chunks;
        gpu::GpuSweepStats st;
        const auto out = gpu::sweep_moves_cuda(refs, opt, &st);
        ASSERT_EQ(out.size(), refs.size());
        collided = 0;
        for (size_t i = 0; i < refs.size(); ++i) {
            const TurnCollision cpu = sweep_move(a, *g, moves[i], dense);
            collided += cpu.collided;
            expect_same(cpu, out[i], i);
        }
        std::cout << "[ gpu insertions ] " << gpu::sweep_tuning_text(t) << " chunks " << (chunks ? "on" : "off") << ": " << collided << "/" << refs.size()
                  << " collided, tested " << st.tested << " (shallow " << st.shallow_tests << "), chunks "
                  << st.chunks_proven << "/" << st.chunk_tries << "\n";
        if (chunks && t.cpu_share == 0) {  // (with a share the CPU's sweeps certify most contacts)
            EXPECT_GT(st.chunks_proven, 0u);
            EXPECT_GT(st.shallow_tests, 0u);
        } else if (!chunks) {
            EXPECT_EQ(st.chunk_tries, 0u);
            EXPECT_EQ(st.shallow_tests, 0u);
        }
      }
    EXPECT_GE(collided, 5u);
    EXPECT_LE(collided, 35u);
#endif
}

// The GPU batch function sweeps each distinct move once (sweep/move_reuse.hpp) and copies its
// result to the identical ones: same results as the CPU sweep of every move, same reuse
// count as the CPU batch function's, the same with reuse off (nothing reused).
TEST(GpuSweep, BatchFunctionSweepsIdenticalMovesOnce) {
    SKIP_WITHOUT_GPU();
#if defined(CADMATE_HAVE_CUDA)
    Dataset d;
    d.root = "<test>";
    d.assemblies = small_synthetic(29, 3);
    d.reindex();
    const ExecutedBatch batch = execute_for_sweeps(d, test::records_of(rollouts_around_gt(d, 8, 23)));
    const auto& assemblies = batch.assemblies;
    const auto& executions = batch.executions;
    const std::vector<const Execution*> eptr = batch.pointers();

    GeometryCache cache;
    SweepOptions so;
    SweepTotals cpu_totals;
    const auto expect = make_cpu_batch_sweep_function(cache, so, &cpu_totals)(assemblies, eptr, {});
    ASSERT_GT(cpu_totals.reused.load(), 0u);
    // The CPU batch itself against the plain per-move sweep.
    for (size_t i = 0; i < executions.size(); ++i)
        for (size_t m = 0; m < executions[i].moves.size(); ++m)
            expect_same(sweep_move(*assemblies[i], *cache.get(*assemblies[i]), executions[i].moves[m], so), expect[i][m], i);

    for (bool reuse : {true, false}) {
        SweepOptions go = so;
        go.reuse_identical_moves = reuse;
        SweepTotals totals;
        const auto got = make_gpu_batch_sweep_function(cache, go, &totals)(assemblies, eptr, {});
        ASSERT_EQ(got.size(), expect.size());
        for (size_t i = 0; i < got.size(); ++i) {
            ASSERT_EQ(got[i].size(), expect[i].size());
            for (size_t m = 0; m < got[i].size(); ++m) expect_same(expect[i][m], got[i][m], i);
        }
        EXPECT_EQ(totals.sweeps.load(), cpu_totals.sweeps.load());
        EXPECT_EQ(totals.reused.load(), reuse ? cpu_totals.reused.load() : 0u) << "reuse " << reuse;
    }
#endif
}

// The schedule's text form (CADMATE_GPU_SWEEP_TUNING, sweep_gpu_check's CADMATE_CHECK_TUNINGS):
// round trip, and every malformed or invalid setting refused with the text in the message.
// No GPU needed; only the CUDA build has the kernels' library.
TEST(GpuSweepTuning, TextRoundTripsAndBadSettingsAreRefused) {
#if defined(CADMATE_HAVE_CUDA)
    const gpu::GpuSweepTuning t = gpu::parse_sweep_tuning("1024,256,64,16,4,1/16");
    EXPECT_EQ(t.strides, (std::vector<uint32_t>{1024, 256, 64, 16, 4, 1}));
    EXPECT_EQ(t.cert_split, 16u);
    EXPECT_EQ(t.test_min_blocks, 1u);
    const gpu::GpuSweepTuning built_in;
    EXPECT_EQ(t.defer_ms, built_in.defer_ms);  // the defaults for the fields left out
    EXPECT_EQ(t.cpu_share, built_in.cpu_share);
    EXPECT_EQ(t.pair_split, built_in.pair_split);
    const std::string tail = "/" + std::to_string(built_in.defer_ms) + "/" + std::to_string(built_in.cpu_share) + "/" +
                             std::to_string(built_in.pair_split);
    EXPECT_EQ(gpu::sweep_tuning_text(t), "1024,256,64,16,4,1/16/1" + tail);
    EXPECT_EQ(gpu::sweep_tuning_text(gpu::parse_sweep_tuning("1/1")), "1/1/1" + tail);
    EXPECT_EQ(gpu::sweep_tuning_text(gpu::parse_sweep_tuning("8,1/2/8/20/0")),
              "8,1/2/8/20/0/" + std::to_string(built_in.pair_split));
    EXPECT_EQ(gpu::sweep_tuning_text(gpu::parse_sweep_tuning("8,1/2/8/20/0/0")), "8,1/2/8/20/0/0");
    EXPECT_EQ(gpu::parse_sweep_tuning("8,1/2/8/20/0/63").pair_split, 63u);
    const gpu::GpuSweepTuning all = gpu::parse_sweep_tuning("64,1/4/8/0/2/5");
    EXPECT_EQ(all.test_min_blocks, 8u);
    EXPECT_EQ(all.defer_ms, 0u);
    EXPECT_EQ(all.cpu_share, 2u);
    EXPECT_EQ(all.pair_split, 5u);
    EXPECT_EQ(gpu::sweep_tuning_text(all), "64,1/4/8/0/2/5");
    EXPECT_EQ(gpu::parse_sweep_tuning("64,1/4/8/0/0").cpu_share, 0u);
    EXPECT_EQ(gpu::sweep_tuning_text(gpu::parse_sweep_tuning(gpu::sweep_tuning_text(gpu::GpuSweepTuning{}))),
              gpu::sweep_tuning_text(gpu::GpuSweepTuning{}));
    for (const char* bad : {"", "64,16,4,1", "64,16,4/8", "64,16,4,1/0", "64,16,4,1/65", "16,64,1/4", "64,64,1/4",
                            "64,,1/4", "64,-4,1/4", "64,16,1/x", "1e3,1/4", "9999999999,1/4", "64,16,4,1/16/2",
                            "64,16,4,1/16/", "64,16,4,1/16/8/8/8", "64,16,4,1//8", "64,1/4/1/60001",
                            "64,1/4/1/-1", "64,1/4/1/1234567", "64,1/4/1/20/3", "64,1/4/1/20/12",
                            "64,1/4/1/20/", "64,1/4/1/20/x", "64,1/4/1/20/1/64", "64,1/4/1/20/1/",
                            "64,1/4/1/20/1/1234", "64,1/4/1/20/1/x", "64,1/4/1/20/1/1/1"}) {
        try {
            gpu::parse_sweep_tuning(bad);
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
        }
    }
    gpu::GpuSweepTuning wrong;
    wrong.strides = {8, 2};
    EXPECT_THROW(gpu::set_sweep_tuning(wrong), std::invalid_argument);
#else
    GTEST_SKIP() << "built without CUDA: no GPU sweep library";
#endif
}
