// Fused Chamfer kernel throughput (issue 5): 2048 x 2048 cloud pairs per second and as a
// share of the card's FP32 ceiling (5 flops a distance, each distance computed once for
// both directions, and again with each direction's distances counted; SMs x 128 lanes x
// 2 flops x clock from the device), and the time of a
// 1000 x 1000 MMD (every pair of two sets of 2048-point clouds, min per GT cloud).
// A plain program (not Google Benchmark: one timed batch fills the GPU); prints a human
// summary on stderr and one JSON object on stdout. Built without CUDA or run without a
// GPU it says so in the JSON and exits 0.
//   bench_chamfer_gpu [--pairs 4096] [--points 2048] [--mmd 1000] [--reps 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/rng.hpp"
#include "device/device_select.hpp"
#include "metrics/chamfer_twin.hpp"

#if CADMATE_HAVE_CUDA
#include "kernels/chamfer/chamfer_gpu.hpp"
#include "kernels/common/device_buffer.hpp"
#include "kernels/common/device_info.hpp"
#endif

using namespace cadmate;

namespace {

struct Args {
    size_t pairs = 4096, points = 2048, mmd = 1000;
    int reps = 5;
};

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        const size_t v = std::strtoull(argv[i + 1], nullptr, 10);
        if (k == "--pairs") a.pairs = v;
        else if (k == "--points") a.points = v;
        else if (k == "--mmd") a.mmd = v;
        else if (k == "--reps") a.reps = int(v);
        else {
            std::fprintf(stderr, "bench_chamfer_gpu: unknown option %s\n", k.c_str());
            std::exit(2);
        }
    }
    return a;
}

}  // namespace

int main(int argc, char** argv) {
    const Args args = parse(argc, argv);
    nlohmann::ordered_json out;
    out["bench"] = "chamfer_gpu";
    (void)args;  // unused in a build without CUDA
    if (!cuda_built() || cuda_gpus() == 0) {
        out["skipped"] = cuda_built() ? "no CUDA device" : "built without CUDA";
        std::printf("%s\n", out.dump().c_str());
        std::fprintf(stderr, "bench_chamfer_gpu: %s; nothing to measure\n", out["skipped"].get<std::string>().c_str());
        return 0;
    }
#if CADMATE_HAVE_CUDA
    const gpu::DeviceProps props = gpu::cuda_device_props(0);
    const double peak = gpu::fp32_peak_flops(props);
    out["device"] = props.name;
    out["sms"] = props.sm_count;
    out["clock_mhz"] = props.clock_khz / 1000.0;
    out["fp32_peak_tflops"] = peak / 1e12;

    // A pool of distinct local clouds (raw units), each cloud of the batch one of them
    // under its own pose and normalisation.
    Rng rng(12345);
    const size_t n = args.points, distinct = 64;
    std::vector<double> pool(distinct * n * 3);
    for (double& v : pool) v = rng.uniform(-10.0, 10.0);
    gpu::DeviceBuffer dpool = gpu::DeviceBuffer::from(pool);
    auto batch = [&](size_t clouds_n, bool on_device) {
        std::vector<gpu::ChamferCloud> clouds;
        for (size_t c = 0; c < clouds_n; ++c) {
            const double* base = on_device ? dpool.as<const double>() : pool.data();
            clouds.push_back({base + 3 * n * (c % distinct), uint32_t(n), uint32_t(n), uint32_t(c), 0});
        }
        return clouds;
    };
    std::vector<gpu::PlaceTransform> tfs;
    const size_t max_clouds = std::max(2 * args.pairs, 2 * args.mmd);
    for (size_t c = 0; c < max_clouds; ++c)
        tfs.push_back(place_transform({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3),
                                       rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)},
                                      Vec3::Zero(), 20.0));

    // 1. Throughput: pairs (2i, 2i+1).
    {
        const auto clouds = batch(2 * args.pairs, true);
        std::vector<gpu::ChamferPair> pairs;
        for (uint32_t i = 0; i < args.pairs; ++i) pairs.push_back({2 * i, 2 * i + 1});
        gpu::ChamferGpu k;
        k.set(clouds, tfs, pairs);
        // A/B in one run: two-input minima first, then the default DPX ones (whose results
        // are checked below); both must give the same CDs bit for bit.
        k.set_dpx_minima(false);
        const double ms_two_input = k.time_ms(args.reps);
        const std::vector<double> got_two_input = k.results();
        k.set_dpx_minima(true);
        const double ms = k.time_ms(args.reps);
        const std::vector<double> got = k.results();
        const bool ab_identical = got == got_two_input;
        // Spot check against the CPU twin (a few pairs: the twin is brute force).
        const auto hclouds = batch(2 * args.pairs, false);
        std::vector<gpu::ChamferPair> some(pairs.begin(), pairs.begin() + long(std::min<size_t>(4, pairs.size())));
        const std::vector<double> ref = chamfer_batch_cpu(hclouds, tfs, some);
        double worst = 0.0;
        for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(got[i] - ref[i]) / std::abs(ref[i]));
        const double pairs_s = double(args.pairs) / (ms * 1e-3);
        const double flops = double(args.pairs) * double(n) * double(n) * 5.0 / (ms * 1e-3);
        out["pairs"] = args.pairs;
        out["points"] = n;
        out["chamfer_ms"] = ms;
        out["chamfer_pairs_per_s"] = pairs_s;
        out["chamfer_tflops_5_per_distance"] = flops / 1e12;
        out["chamfer_fraction_of_fp32_peak"] = flops / peak;
        // The same with each direction's distances counted (2 x n^2 x 5 flops a pair: the
        // count behind the "~1.4M cloud pairs/s on an H100"; docs/gpu.md).
        out["chamfer_fraction_of_fp32_peak_both_directions"] = 2.0 * flops / peak;
        out["chamfer_max_rel_diff_vs_cpu_twin"] = worst;
        out["chamfer_ms_two_input_minima"] = ms_two_input;
        out["chamfer_dpx_speedup"] = ms_two_input / ms;
        out["chamfer_dpx_results_identical"] = ab_identical;
        std::fprintf(stderr, "chamfer %zu x %zu: %zu pairs in %.3f ms = %.0f pairs/s, %.1f TFLOP/s (5/distance) = %.1f%% of %.1f (%s)\n",
                     n, n, args.pairs, ms, pairs_s, flops / 1e12, 100.0 * flops / peak, peak / 1e12, props.name.c_str());
        std::fprintf(stderr, "  worst relative difference to the CPU twin on %zu pairs: %.3g\n", ref.size(), worst);
        std::fprintf(stderr, "  two-input minima: %.3f ms (DPX %.2fx faster), results %s\n", ms_two_input,
                     ms_two_input / ms, ab_identical ? "identical" : "DIFFER");
    }

    // 2. MMD: G = S = args.mmd clouds; all G x S pairs, then the minimum per G (host).
    if (args.mmd > 0) {
        const size_t m = args.mmd;
        const auto clouds = batch(2 * m, true);
        const auto t0 = std::chrono::steady_clock::now();
        gpu::ChamferGpu k;
        double mmd = 0.0;
        const size_t rows_per_batch = std::max<size_t>(1, (size_t(1) << 22) / m);
        for (size_t g0 = 0; g0 < m; g0 += rows_per_batch) {
            const size_t g1 = std::min(m, g0 + rows_per_batch);
            std::vector<gpu::ChamferPair> pairs;
            for (size_t g = g0; g < g1; ++g)
                for (size_t s = 0; s < m; ++s) pairs.push_back({uint32_t(g), uint32_t(m + s)});
            k.set(clouds, tfs, pairs);
            k.launch();
            const std::vector<double> cd = k.results();
            for (size_t g = g0; g < g1; ++g) mmd += *std::min_element(cd.begin() + long((g - g0) * m), cd.begin() + long((g - g0 + 1) * m));
        }
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        out["mmd_sets"] = m;
        out["mmd_s"] = s;
        out["mmd_value"] = mmd / double(m);
        out["mmd_pairs_per_s"] = double(m) * double(m) / s;
        std::fprintf(stderr, "MMD %zu x %zu (%zu points): %.3f s end to end (%.0f pairs/s)\n", m, m, n, s, double(m * m) / s);
    }
    std::printf("%s\n", out.dump().c_str());
#endif
    return 0;
}
