// The fused Chamfer kernel (issue 5) against its brute-force CPU twin, the twin against the
// nanoflann chamfer_distance and place_points of the CPU metrics, and `eval` on the GPU
// against the CPU evaluation. GPU tests skip, saying why, in a build without CUDA or on a
// machine without a GPU; the CPU tests run everywhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/rng.hpp"
#include "device/device_select.hpp"
#include "gpu_test_util.hpp"
#include "metrics/chamfer.hpp"
#include "metrics/chamfer_twin.hpp"
#include "metrics/eval_metrics.hpp"
#include "metrics/evaluate.hpp"
#include "metrics/evaluate_gpu.hpp"
#include "metrics/surface_sampling.hpp"
#include "synth/synth.hpp"

#if CADMATE_HAVE_CUDA
#include "kernels/chamfer/chamfer_gpu.hpp"
#include "kernels/common/device_buffer.hpp"
#endif

using namespace cadmate;

namespace {


// A random batch: `parts`-part assemblies of `per_part` local points each (raw units, off
// the origin), clouds of single parts and of unions, random poses and normalisations.
struct Batch {
    std::vector<std::vector<double>> pools;  // one per assembly (3 doubles a point)
    std::vector<gpu::ChamferCloud> clouds;
    std::vector<gpu::PlaceTransform> tfs;
    std::vector<gpu::ChamferPair> pairs;
    std::vector<uint32_t> parts_of;  // parts of each cloud's assembly (for the checks)
};

Pose random_pose(Rng& rng, double spread) {
    return {rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-spread, spread),
            rng.uniform(-3.1, 3.1),       rng.uniform(-1.5, 1.5),       rng.uniform(-3.1, 3.1)};
}

Batch random_batch(uint64_t seed, const std::vector<uint32_t>& sizes, uint32_t parts) {
    Rng rng(seed);
    Batch b;
    for (uint32_t per_part : sizes) {
        std::vector<double> pool;
        for (uint32_t i = 0; i < per_part * parts; ++i)
            for (int k = 0; k < 3; ++k) pool.push_back(rng.uniform(-20.0, 20.0) + 5.0 * k);
        b.pools.push_back(std::move(pool));
    }
    for (size_t a = 0; a < sizes.size(); ++a) {
        const Vec3 centre(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
        const double side = rng.uniform(20.0, 80.0);
        // Two pose sets per assembly: each gives a union cloud and its part clouds.
        for (int set = 0; set < 2; ++set) {
            const uint32_t tf0 = uint32_t(b.tfs.size());
            for (uint32_t p = 0; p < parts; ++p) b.tfs.push_back(place_transform(random_pose(rng, 3.0), centre, side));
            const double* base = b.pools[a].data();
            b.clouds.push_back({base, sizes[a] * parts, sizes[a], tf0, 0});
            b.parts_of.push_back(parts);
            for (uint32_t p = 0; p < parts; ++p) {
                b.clouds.push_back({base + 3 * size_t(p) * sizes[a], sizes[a], sizes[a], tf0 + p, 0});
                b.parts_of.push_back(1);
            }
        }
    }
    // Every pair of clouds of nearby sizes, both orders, and self pairs (CD 0).
    for (uint32_t i = 0; i < b.clouds.size(); ++i)
        for (uint32_t j = 0; j < b.clouds.size(); ++j)
            if ((i + 3 * j) % 5 == 0 || i == j) b.pairs.push_back({i, j});
    return b;
}

double rel(double a, double b) { return a == b ? 0.0 : std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }

}  // namespace

// ---------------------------------------------------------------- the CPU twin (runs everywhere)

TEST(ChamferTwin, PlacesPointsExactlyAsPlacePoints) {
    Rng rng(3);
    const uint32_t n = 37, parts = 3;
    std::vector<Vec3> local[parts];
    std::vector<double> pool;
    for (uint32_t p = 0; p < parts; ++p)
        for (uint32_t i = 0; i < n; ++i) {
            local[p].emplace_back(rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-9, 9));
            pool.insert(pool.end(), {local[p].back().x(), local[p].back().y(), local[p].back().z()});
        }
    const Vec3 centre(1.5, -2.0, 0.25);
    const double side = 13.7;
    std::vector<gpu::PlaceTransform> tfs;
    Cloud expected;
    for (uint32_t p = 0; p < parts; ++p) {
        const Pose pose = random_pose(rng, 4.0);
        tfs.push_back(place_transform(pose, centre, side));
        place_points(local[p], pose, centre, side, expected);
    }
    const Cloud got = place_chamfer_cloud({pool.data(), n * parts, n, 0, 0}, tfs);
    ASSERT_EQ(got.size(), expected.size());
    for (size_t i = 0; i < got.size(); ++i)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(got[i][k], expected[i][k]) << i;  // the same float bits
}

TEST(ChamferTwin, MatchesTheNanoflannChamferOnRandomBatches) {
    const Batch b = random_batch(11, {1, 5, 64, 300}, 3);
    const std::vector<double> twin = chamfer_batch_cpu(b.clouds, b.tfs, b.pairs);
    ASSERT_EQ(twin.size(), b.pairs.size());
    for (size_t i = 0; i < b.pairs.size(); ++i) {
        const Cloud x = place_chamfer_cloud(b.clouds[b.pairs[i].x], b.tfs);
        const Cloud y = place_chamfer_cloud(b.clouds[b.pairs[i].y], b.tfs);
        const double ref = chamfer_distance(x, y);
        // Same float distances and minima; only the order of the double sums differs.
        EXPECT_LE(rel(twin[i], ref), 1e-12) << "pair " << i << ": " << twin[i] << " vs " << ref;
        if (b.pairs[i].x == b.pairs[i].y) {
            EXPECT_EQ(twin[i], 0.0);
        }
    }
}

TEST(ChamferTwin, RejectsBatchesTheKernelRejects) {
    std::vector<double> pool = {0, 0, 0, 1, 1, 1};
    std::vector<gpu::PlaceTransform> tfs = {place_transform({0, 0, 0, 0, 0, 0}, Vec3::Zero(), 1.0)};
    const gpu::ChamferCloud ok{pool.data(), 2, 2, 0, 0};
    EXPECT_THROW(chamfer_batch_cpu({ok, {pool.data(), 0, 2, 0, 0}}, tfs, {{0, 1}}), std::invalid_argument);
    EXPECT_THROW(chamfer_batch_cpu({ok}, tfs, {{0, 1}}), std::invalid_argument);
    EXPECT_THROW(chamfer_batch_cpu({{pool.data(), 2, 1, 0, 0}}, tfs, {{0, 0}}), std::invalid_argument);  // 2 transforms
    EXPECT_EQ(chamfer_batch_cpu({ok}, tfs, {{0, 0}}), std::vector<double>{0.0});
}

// ---------------------------------------------------------------- device selection

TEST(CudaDevice, SelectionFollowsTheBuildAndTheMachine) {
    const int n = cuda_gpus();  // never throws, 0 without driver or GPU
    EXPECT_GE(n, 0);
    EXPECT_EQ(select_device("cpu").device, Device::Cpu);
    const bool have = cuda_built() && n > 0;
    EXPECT_EQ(select_device("auto").device, have ? Device::Cuda : Device::Cpu);
    if (have) {
        EXPECT_EQ(select_device("cuda").device, Device::Cuda);
    } else {
        EXPECT_THROW(select_device("cuda"), DeviceUnavailable);
    }
    EXPECT_THROW(select_device("gpu"), std::invalid_argument);
}

// ---------------------------------------------------------------- the kernel (needs a GPU)

#if CADMATE_HAVE_CUDA
namespace {

// The batch with its pools on the device: the clouds' pointers moved there.
struct DeviceBatch {
    std::vector<gpu::DeviceBuffer> pools;
    std::vector<gpu::ChamferCloud> clouds;
    explicit DeviceBatch(const Batch& b) : clouds(b.clouds) {
        for (const auto& p : b.pools) pools.push_back(gpu::DeviceBuffer::from(p));
        for (auto& c : clouds)
            for (size_t a = 0; a < b.pools.size(); ++a) {
                const double* h = b.pools[a].data();
                if (c.points >= h && c.points < h + b.pools[a].size())
                    c.points = pools[a].as<const double>() + (c.points - h);
            }
    }
};

}  // namespace
#endif

TEST(ChamferGpu, MatchesTheTwinAcrossTileAndChunkBoundaries) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Sizes around the 256-point tile and the 2048-point chunk; 3-part unions reach 7k.
    const Batch b = random_batch(5, {1, 7, 255, 256, 257, 700, 2048, 2049}, 3);
    const DeviceBatch d(b);
    const std::vector<double> cpu = chamfer_batch_cpu(b.clouds, b.tfs, b.pairs);
    const std::vector<double> gpu1 = gpu::chamfer_batch_gpu(d.clouds, b.tfs, b.pairs);
    const std::vector<double> gpu2 = gpu::chamfer_batch_gpu(d.clouds, b.tfs, b.pairs);
    ASSERT_EQ(gpu1.size(), cpu.size());
    double worst = 0.0;
    for (size_t i = 0; i < cpu.size(); ++i) {
        EXPECT_LE(rel(gpu1[i], cpu[i]), 1e-5) << "pair " << i << ": gpu " << gpu1[i] << " cpu " << cpu[i];
        if (b.pairs[i].x == b.pairs[i].y) {
            EXPECT_EQ(gpu1[i], 0.0) << "self pair " << i;
        }
        worst = std::max(worst, rel(gpu1[i], cpu[i]));
    }
    EXPECT_EQ(gpu1, gpu2) << "two runs of one batch differ: a race";
    // The two-input minima (bench_chamfer_gpu's A/B baseline) take the same minima of the
    // same distances: identical CDs.
    gpu::ChamferGpu two_input;
    two_input.set_dpx_minima(false);
    two_input.set(d.clouds, b.tfs, b.pairs);
    two_input.launch();
    EXPECT_EQ(two_input.results(), gpu1) << "DPX and two-input minima differ";
    std::cout << "[ info ] " << cpu.size() << " pairs, worst relative difference " << worst << "\n";
#endif
}

// Small enough for compute-sanitizer (racecheck is slow), still crossing a tile (257),
// a chunk (2049) and several chunks (2-part unions of 4098 points: column minima merged
// across blocks).
TEST(ChamferGpu, SmallBatchForTheSanitizers) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    Batch b = random_batch(23, {1, 257, 2049}, 2);
    std::vector<gpu::ChamferPair> some;  // every k-th pair: all sizes, a few dozen pairs
    for (size_t i = 0; i < b.pairs.size(); i += std::max<size_t>(1, b.pairs.size() / 24)) some.push_back(b.pairs[i]);
    some.push_back({0, uint32_t(b.clouds.size() - 3)});  // 2 points vs 4098 (the last union)
    b.pairs = some;
    const DeviceBatch d(b);
    const std::vector<double> cpu = chamfer_batch_cpu(b.clouds, b.tfs, b.pairs);
    const std::vector<double> gpu = gpu::chamfer_batch_gpu(d.clouds, b.tfs, b.pairs);
    ASSERT_EQ(gpu.size(), cpu.size());
    for (size_t i = 0; i < cpu.size(); ++i) EXPECT_LE(rel(gpu[i], cpu[i]), 1e-5) << "pair " << i;
#endif
}

TEST(ChamferGpu, ManySmallPairsAndAnInvalidBatch) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const Batch b = random_batch(9, std::vector<uint32_t>(40, 33), 2);  // 240 clouds, ~11.5k pairs
    const DeviceBatch d(b);
    const std::vector<double> cpu = chamfer_batch_cpu(b.clouds, b.tfs, b.pairs);
    const std::vector<double> gpu = gpu::chamfer_batch_gpu(d.clouds, b.tfs, b.pairs);
    ASSERT_EQ(gpu.size(), cpu.size());
    for (size_t i = 0; i < cpu.size(); ++i) EXPECT_LE(rel(gpu[i], cpu[i]), 1e-5) << "pair " << i;
    std::vector<gpu::ChamferPair> bad = {{0, uint32_t(d.clouds.size())}};
    EXPECT_THROW(gpu::chamfer_batch_gpu(d.clouds, b.tfs, bad), std::invalid_argument);
    EXPECT_TRUE(gpu::chamfer_batch_gpu(d.clouds, b.tfs, {}).empty());
#endif
}

// ---------------------------------------------------------------- eval on the GPU

namespace {

Dataset synthetic(uint64_t seed, size_t count) {
    SynthOptions so;
    so.seed = seed;
    so.count = count;
    so.min_parts = 2;
    so.max_parts = 12;
    so.segments = 8;
    Dataset ds;
    ds.assemblies = synth_dataset(so);
    ds.reindex();
    return ds;
}

// Per assembly: a perturbed candidate, the GT, and another perturbed one.
EvalInputs perturbed_inputs(const Dataset& ds, uint64_t seed) {
    EvalInputs in;
    in.per_assembly.resize(ds.assemblies.size());
    Rng rng(seed);
    size_t line = 0;
    for (size_t i = 0; i < ds.assemblies.size(); ++i) {
        const Assembly& a = ds.assemblies[i];
        std::vector<Pose> gt;
        for (const auto& p : a.parts) gt.push_back(p.final_pose);
        for (int c = 0; c < 3; ++c) {
            std::vector<Pose> p = gt;
            if (c != 1)
                for (size_t k = 0; k < p.size(); ++k)
                    if (int(k) != a.base_index())
                        for (int j = 0; j < 6; ++j) p[k][size_t(j)] += rng.uniform(-0.2, 0.2) * (j < 3 ? 1.0 : 0.3);
            in.per_assembly[i].push_back({++line, p, {}});
        }
    }
    return in;
}

}  // namespace

TEST(EvalGpu, MatchesTheCpuEvaluationForFirstAndBest) {
    REQUIRE_GPU();
    const Dataset ds = synthetic(17, 7);
    const EvalInputs in = perturbed_inputs(ds, 4);
    SampleCache cache(64u << 20);
    for (Pick pick : {Pick::First, Pick::Best}) {
        EvalOptions opt;
        opt.points = 300;
        opt.pick = pick;
        const EvalReport cpu = evaluate(ds, in, opt);
        GpuEvalStats st;
        const EvalReport gpu = evaluate_gpu(ds, in, opt, cache, &st);
        ASSERT_EQ(gpu.rows.size(), cpu.rows.size());
        for (size_t r = 0; r < cpu.rows.size(); ++r) {
            const EvalRow &c = cpu.rows[r], &g = gpu.rows[r];
            EXPECT_EQ(g.id, c.id);
            EXPECT_EQ(g.line, c.line) << c.id;
            EXPECT_LE(rel(g.cd, c.cd), 1e-5) << c.id;
            EXPECT_EQ(g.pa, c.pa) << c.id;
            ASSERT_EQ(g.part_cd.size(), c.part_cd.size());
            for (size_t p = 0; p < c.part_cd.size(); ++p) EXPECT_LE(rel(g.part_cd[p].second, c.part_cd[p].second), 1e-5);
            EXPECT_LE(rel(g.mmd_cd, c.mmd_cd), 1e-5) << c.id;
            EXPECT_EQ(g.mmd_match, c.mmd_match) << c.id;
        }
        EXPECT_LE(rel(gpu.mmd, cpu.mmd), 1e-5);
        // The second pass finds every assembly's samples in the cache.
        if (pick == Pick::Best) {
            EXPECT_EQ(st.assemblies_uploaded, 0u);
            EXPECT_EQ(st.cache_hits, cpu.rows.size());
        }
    }
}

TEST(EvalGpu, UnavailableWithoutCuda) {
    if (cuda_built()) GTEST_SKIP() << "built with CUDA; this checks the CPU-only build's error";
    const Dataset ds = synthetic(1, 1);
    SampleCache cache(1u << 20);
    EXPECT_THROW(evaluate_gpu(ds, perturbed_inputs(ds, 1), EvalOptions{}, cache), DeviceUnavailable);
}
