// Issue 5 acceptance run on the device machine (a measurement, not a unit test): random
// rollouts (synth/random_rollout.hpp) over synthetic assemblies and optionally a dataset,
// swept by the CPU engine (all cores, default skipping sweep) and by the GPU engine; counts
// every move where they differ in the flag, the contact's action, s or part, or the depth's
// bits. With CADMATE_CHECK_DENSE=1 the CPU dense sweep runs too and is compared with the
// CPU default (issue 3's parity). Prints one JSON line per source.
//   sweep_gpu_check SEED COUNT PER_ASSEMBLY [DATASET_DIR PER_ASSEMBLY]
// CADMATE_CHECK_PARTS=MIN-MAX and CADMATE_CHECK_SEGMENTS=K shape the synthetic assemblies.
// CADMATE_CHECK_TUNINGS="1024,256,64,16,4,1/16;64,16,4,1/1" sweeps on the GPU once per
// setting (gpu::GpuSweepTuning: strides / certificate split), each compared with the CPU,
// with the rounds' times in the JSON (default: the built-in setting alone).
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "check_inputs.hpp"
#include "data/dataset_io.hpp"
#include "sweep/flat_moves.hpp"
#include "synth/random_rollout.hpp"
#include "synth/synth.hpp"
#if defined(CADMATE_HAVE_CUDA)
#include "kernels/sweep/gpu_sweep.hpp"
#endif

using namespace cadmate;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool same(const TurnCollision& x, const TurnCollision& y) {
    if (x.collided != y.collided) return false;
    if (!x.collided) return true;
    return x.contact->action == y.contact->action && x.contact->s == y.contact->s &&
           x.contact->with == y.contact->with && x.contact->depth == y.contact->depth;
}

#if defined(CADMATE_HAVE_CUDA)
// "S,S,.../K;..." -> the settings (bad text: std::invalid_argument naming it).
std::vector<gpu::GpuSweepTuning> tunings_from_env(const gpu::GpuSweepTuning& built_in) {
    const char* env = std::getenv("CADMATE_CHECK_TUNINGS");
    if (!env || !*env) return {built_in};
    std::vector<gpu::GpuSweepTuning> out;
    const std::string all = env;
    for (size_t at = 0; at <= all.size();) {
        const size_t end = std::min(all.find(';', at), all.size());
        out.push_back(gpu::parse_sweep_tuning(all.substr(at, end - at)));
        at = end + 1;
    }
    return out;
}

std::string rounds_json(const gpu::GpuSweepStats& st) {
    std::string out = "[";
    char buf[512];
    for (const gpu::GpuRoundStats& r : st.round_stats) {
        std::snprintf(buf, sizeof buf,
                      "%s{\"stride\": %u, \"items\": %llu, \"shallow\": %llu, \"deferred\": %llu, "
                      "\"test_ms\": %.1f, \"gpu_test_ms\": %.1f, "
                      "\"test_item_max_ms\": %.2f, \"test_item_sum_ms\": %.1f, \"cert_tries\": %llu, "
                      "\"cert_proven\": %llu, \"cert_pieces\": %llu, \"deferred_pieces\": %llu, \"cert_ms\": %.1f, \"piece_max_ms\": %.2f, "
                      "\"piece_sum_ms\": %.1f, \"handed\": %llu}",
                      out.size() > 1 ? ", " : "", r.stride, (unsigned long long)r.items, (unsigned long long)r.shallow,
                      (unsigned long long)r.deferred, r.test_ms, r.gpu_test_ms, r.test_item_max_ms, r.test_item_sum_ms, (unsigned long long)r.cert_tries,
                      (unsigned long long)r.cert_proven, (unsigned long long)r.cert_pieces,
                      (unsigned long long)r.deferred_pieces, r.cert_ms, r.piece_max_ms,
                      r.piece_sum_ms, (unsigned long long)r.handed);
        out += buf;
    }
    return out + "]";
}
#endif

int run(std::vector<Assembly> assemblies, size_t per, uint64_t seed, const char* source, bool dense) {
#if defined(CADMATE_HAVE_CUDA)
    GeometryCache cache;
    std::vector<std::shared_ptr<const AssemblyGeometry>> geometry(assemblies.size());
    tbb::parallel_for(size_t(0), assemblies.size(), [&](size_t i) { geometry[i] = cache.get(assemblies[i]); });
    std::vector<Execution> ex(assemblies.size() * per);
    for (size_t e = 0; e < ex.size(); ++e) {
        Rng rng = Rng::stream(seed, e / per, e % per);
        ex[e] = random_rollout(assemblies[e / per], rng);
    }
    std::vector<SweepMoveRef> refs;
    for (size_t e = 0; e < ex.size(); ++e)
        for (const ExecutedMove& mv : ex[e].moves) refs.push_back({&assemblies[e / per], geometry[e / per].get(), &mv});
    SweepOptions opt, dense_opt;
    dense_opt.dense = true;

    auto t0 = std::chrono::steady_clock::now();
    std::vector<TurnCollision> c(refs.size());
    tbb::parallel_for(size_t(0), refs.size(), [&](size_t i) {
        c[i] = sweep_move(*refs[i].assembly, *refs[i].geometry, *refs[i].move, opt);
    });
    const double cpu_s = seconds_since(t0);
    size_t collided = 0, dense_mismatches = 0;
    for (const TurnCollision& t : c) collided += t.collided;
    double dense_s = 0;
    if (dense) {
        t0 = std::chrono::steady_clock::now();
        std::vector<TurnCollision> d(refs.size());
        tbb::parallel_for(size_t(0), refs.size(), [&](size_t i) {
            d[i] = sweep_move(*refs[i].assembly, *refs[i].geometry, *refs[i].move, dense_opt);
        });
        dense_s = seconds_since(t0);
        for (size_t i = 0; i < refs.size(); ++i) dense_mismatches += !same(c[i], d[i]);
    }

    bool all_same = dense_mismatches == 0;
    const gpu::GpuSweepTuning built_in = gpu::sweep_tuning();
    for (const gpu::GpuSweepTuning& tuning : tunings_from_env(built_in)) {
        gpu::set_sweep_tuning(tuning);
        t0 = std::chrono::steady_clock::now();
        gpu::GpuSweepStats st;
        const std::vector<TurnCollision> g = gpu::sweep_moves_cuda(refs, opt, &st);
        const double gpu_s = seconds_since(t0);
        size_t mismatches = 0;
        for (size_t i = 0; i < refs.size(); ++i) {
            if (same(c[i], g[i])) continue;
            ++mismatches;
            if (mismatches <= 10)
                std::fprintf(stderr, "mismatch: %s move %zu part %s cpu %d gpu %d\n", refs[i].assembly->id.c_str(), i,
                             refs[i].assembly->parts[refs[i].move->part].id.c_str(), int(c[i].collided),
                             int(g[i].collided));
        }
        all_same = all_same && mismatches == 0;
        std::printf("{\"source\": \"%s\", \"tuning\": \"%s\", \"rollouts\": %zu, \"moves\": %zu, \"collided\": %zu, "
                    "\"gpu_cpu_mismatches\": %zu, \"cpu_dense_default_mismatches\": %s, \"gpu_seconds\": %.3f, "
                    "\"gpu_upload_ms\": %.1f, \"gpu_integrate_ms\": %.1f, \"gpu_sweep_ms\": %.1f, "
                    "\"gpu_download_ms\": %.1f, \"poses\": %llu, \"items\": %llu, \"items_tested\": %llu, "
                    "\"items_shallow\": %llu, \"chunks_proven\": %llu, \"chunk_tries\": %llu, \"cpu_moves\": %llu, "
                    "\"handed_moves\": %llu, \"stolen_moves\": %llu, \"cpu_wait_ms\": %.1f, \"cpu_seconds\": %.3f, "
                    "\"cpu_threads\": %d, \"cpu_dense_seconds\": %.3f, \"speedup\": %.2f, \"rounds\": %s}\n",
                    source, gpu::sweep_tuning_text(tuning).c_str(), ex.size(), refs.size(), collided, mismatches,
                    dense ? std::to_string(dense_mismatches).c_str() : "null", gpu_s, st.upload_ms, st.integrate_ms,
                    st.sweep_ms, st.download_ms, (unsigned long long)st.poses, (unsigned long long)st.items,
                    (unsigned long long)st.tested, (unsigned long long)st.shallow_tests,
                    (unsigned long long)st.chunks_proven, (unsigned long long)st.chunk_tries,
                    (unsigned long long)st.cpu_moves, (unsigned long long)st.handed_moves,
                    (unsigned long long)st.stolen_moves, st.cpu_wait_ms, cpu_s,
                    tbb::this_task_arena::max_concurrency(), dense_s, gpu_s > 0 ? cpu_s / gpu_s : 0.0,
                    rounds_json(st).c_str());
        std::fflush(stdout);
    }
    gpu::set_sweep_tuning(built_in);
    return all_same ? 0 : 1;
#else
    (void)assemblies, (void)per, (void)seed, (void)source, (void)dense;
    std::fprintf(stderr, "built without CUDA: nothing to compare\n");
    return 0;
#endif
}


}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: %s SEED COUNT PER_ASSEMBLY [DATASET_DIR PER_ASSEMBLY]\n", argv[0]);
        return 2;
    }
    const uint64_t seed = std::strtoull(argv[1], nullptr, 10);
    SynthOptions so;
    try {
        so = check::synth_options_from_env(seed, std::atoi(argv[2]));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    const bool dense = std::getenv("CADMATE_CHECK_DENSE") && std::string(std::getenv("CADMATE_CHECK_DENSE")) == "1";
    try {
        int rc = run(synth_dataset(so), size_t(std::atoi(argv[3])), seed, "synthetic", dense);
        if (argc >= 6) rc |= run(check::assemblies_with_order(argv[4]), size_t(std::atoi(argv[5])), seed, "real", dense);
        return rc;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
}
