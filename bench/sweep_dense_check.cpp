// Issue 3 acceptance run (a measurement, not a unit test: it takes minutes): score rollouts
// with the dense sweep and with the default (skipping) sweep and count every move where the
// two disagree on the collision flag or on the contact (action, s, other part). The
// rollouts are the eight kinds of rollouts_around_gt (exact, small and large noise, broken
// and partial responses) over synthetic assemblies and, optionally, a dataset.
//   sweep_dense_check SEED COUNT PER_ASSEMBLY [DATASET_DIR PER_ASSEMBLY]
// (COUNT synthetic assemblies of seed SEED, default synth options; the environment variables
// CADMATE_CHECK_PARTS=MIN-MAX and CADMATE_CHECK_SEGMENTS=K make them smaller, so a 10k-rollout
// run fits a small machine: the skipping logic under test does not depend on mesh size.)
// Prints one JSON line per source and a summary line.
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "check_inputs.hpp"
#include "data/dataset_io.hpp"
#include "core/rng.hpp"
#include "execute/execute.hpp"
#include "sweep/sweep.hpp"
#include "synth/random_rollout.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

struct Counts {
    std::atomic<size_t> rollouts{0}, moves{0}, collided_dense{0}, collided_default{0}, mismatches{0};
    std::atomic<uint64_t> poses_dense{0}, poses_default{0};
    std::atomic<uint64_t> ns_dense{0}, ns_default{0};
};

bool same(const TurnCollision& x, const TurnCollision& y) {
    if (x.collided != y.collided) return false;
    if (!x.collided) return true;
    return x.contact->action == y.contact->action && x.contact->s == y.contact->s && x.contact->with == y.contact->with;
}

void run(const Dataset& d, size_t per_assembly, uint64_t seed, Counts& c, const char* source) {
    GeometryCache cache;
    SweepOptions dense, skipping;
    dense.dense = true;
    const size_t total = d.assemblies.size() * per_assembly;
    tbb::parallel_for(size_t(0), total, [&](size_t i) {
        const Assembly& a = d.assemblies[i / per_assembly];
        Rng rng = Rng::stream(seed, i, 0);
        const Execution ex = random_rollout(a, rng);
        const auto g = cache.get(a);
        ++c.rollouts;
        for (const ExecutedMove& mv : ex.moves) {
            ++c.moves;
            SweepStats sd, sk;
            const auto t0 = std::chrono::steady_clock::now();
            const TurnCollision x = sweep_move(a, *g, mv, dense, &sd);
            const auto t1 = std::chrono::steady_clock::now();
            const TurnCollision y = sweep_move(a, *g, mv, skipping, &sk);
            const auto t2 = std::chrono::steady_clock::now();
            c.ns_dense += uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
            c.ns_default += uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(t2 - t1).count());
            c.poses_dense += sd.checked;
            c.poses_default += sk.checked;
            c.collided_dense += x.collided;
            c.collided_default += y.collided;
            if (!same(x, y)) {
                ++c.mismatches;
                auto show = [](const TurnCollision& t) {
                    return t.contact ? "action " + std::to_string(t.contact->action) + " s " + std::to_string(t.contact->s) +
                                           " with " + t.contact->with + " depth " + std::to_string(t.contact->depth)
                                     : std::string("clear");
                };
                std::fprintf(stderr, "mismatch: %s %s rollout %zu part %s: dense %s, default %s\n", source, a.id.c_str(),
                             i % per_assembly, a.parts[mv.part].id.c_str(), show(x).c_str(), show(y).c_str());
            }
        }
    });
}

void print(const char* source, const Counts& c, double secs) {
    std::printf("{\"source\": \"%s\", \"rollouts\": %zu, \"moves\": %zu, \"collided_dense\": %zu, "
                "\"collided_default\": %zu, \"mismatches\": %zu, \"checked_poses_dense\": %llu, "
                "\"checked_poses_default\": %llu, \"sweep_seconds_dense\": %.2f, \"sweep_seconds_default\": %.2f, "
                "\"wall_seconds\": %.1f}\n",
                source, c.rollouts.load(), c.moves.load(), c.collided_dense.load(), c.collided_default.load(),
                c.mismatches.load(), (unsigned long long)c.poses_dense.load(), (unsigned long long)c.poses_default.load(),
                double(c.ns_dense.load()) * 1e-9, double(c.ns_default.load()) * 1e-9, secs);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: %s SEED COUNT PER_ASSEMBLY [DATASET_DIR PER_ASSEMBLY]\n", argv[0]);
        return 2;
    }
    const uint64_t seed = std::strtoull(argv[1], nullptr, 10);
    Dataset synth;
    SynthOptions so;
    try {
        so = check::synth_options_from_env(seed, std::atoi(argv[2]));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    synth.assemblies = synth_dataset(so);
    synth.reindex();
    Counts cs;
    auto t0 = std::chrono::steady_clock::now();
    run(synth, size_t(std::atoi(argv[3])), seed, cs, "synthetic");
    print("synthetic", cs, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (argc >= 6) {
        Dataset real;
        real.assemblies = check::assemblies_with_order(argv[4]);
        real.reindex();
        Counts cr;
        t0 = std::chrono::steady_clock::now();
        run(real, size_t(std::atoi(argv[5])), seed, cr, "real");
        print("real", cr, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return 0;
}
