// The sweep's results and work, move by move, for A/B runs of pair-test changes (a
// measurement, not a unit test): bench_sweep's workload (10-part synthetic assemblies of
// seed 4242 with ~2k triangles a part; each GT move and a noisy copy, same noise), swept one
// move at a time on one thread. One line per move: the collision flag, the contact (action,
// s, other part, the depth's bits), checked poses, pair tests and patches; then the total
// sweep time on stderr. Two builds that print the same lines (but for the patches, when a
// certificate changes) reach the same verdicts; their times are the speed-up.
//   sweep_fingerprint [ASSEMBLIES=1] [GT_MOVES_PER_ASSEMBLY=3] [TRIANGLES=2000] [MODE=0]
// MODE 0: the default sweep, 1: dense, 2: the default without chunk certificates.
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/rng.hpp"
#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "sweep/sweep.hpp"
#include "synth/synth.hpp"
#include "sweep_workload.hpp"

using namespace cadmate;

int main(int argc, char** argv) {
    const int count = argc > 1 ? std::atoi(argv[1]) : 1;
    const size_t max_moves = argc > 2 ? size_t(std::atoi(argv[2])) : 3;
    const int triangles = argc > 3 ? std::atoi(argv[3]) : 2000;
    const int mode = argc > 4 ? std::atoi(argv[4]) : 0;
    const bool dense = mode == 1;
    if (count < 1 || triangles < 12 || mode < 0 || mode > 2) {
        std::fprintf(stderr, "usage: sweep_fingerprint [ASSEMBLIES>=1] [GT_MOVES] [TRIANGLES>=12] [MODE 0 default|1 dense|2 no chunks]\n");
        return 2;
    }
    const std::vector<Assembly> assemblies = sweep_bench::assemblies(count, triangles);
    Rng rng(sweep_bench::kNoiseSeed);
    GeometryCache cache;
    double seconds = 0;
    for (size_t i = 0; i < assemblies.size(); ++i) {
        const Assembly& a = assemblies[i];
        const Execution gt = execute_rollout(a, parse_plain(gt_plain_text(a)));
        const auto geometry = cache.get(a);  // built outside the timed part
        for (size_t m = 0; m < gt.moves.size() && m < max_moves; ++m) {
            const ExecutedMove noisy = sweep_bench::jittered(gt.moves[m], rng);
            for (const ExecutedMove* move : {&gt.moves[m], static_cast<const ExecutedMove*>(&noisy)}) {
                SweepOptions opt;
                opt.dense = dense;
                opt.chunk_certificates = mode != 2;
                SweepStats stats;
                const auto t0 = std::chrono::steady_clock::now();
                const TurnCollision tc = sweep_move(a, *geometry, *move, opt, &stats);
                const double move_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                seconds += move_s;
                std::fprintf(stderr, "assembly %zu move %zu %s: %.3f s\n", i, m, move == &noisy ? "noisy" : "gt", move_s);
                uint64_t depth_bits = 0;
                if (tc.contact) std::memcpy(&depth_bits, &tc.contact->depth, sizeof depth_bits);
                std::printf("assembly %zu move %zu collided %d action %zu s %.17g with %s depth_bits %016" PRIx64
                            " checked %" PRIu64 " pair_tests %" PRIu64 " patches %" PRIu64 " chunks %" PRIu64
                            "/%" PRIu64 " shallow %" PRIu64 "\n",
                            i, m, int(tc.collided), tc.contact ? tc.contact->action : size_t(0),
                            tc.contact ? tc.contact->s : 0.0, tc.contact ? tc.contact->with.c_str() : "-", depth_bits,
                            stats.checked, stats.pair_tests, stats.patches, stats.chunks_proven, stats.chunk_tries,
                            stats.shallow_tests);
            }
        }
    }
    std::fprintf(stderr, "sweep_fingerprint: sweep time %.3f s (%s sweep, one thread)\n", seconds,
                 dense ? "dense" : (mode == 2 ? "default, no chunk certificates" : "default"));
    return 0;
}
