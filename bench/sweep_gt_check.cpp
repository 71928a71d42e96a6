// Issue 3 acceptance run (a measurement, not a unit test: it takes minutes to hours):
// sweep the GT trajectory of every movable part of synthetic assemblies (or of a dataset
// with trajectories) with the collision engine, and the same trajectories shifted sideways
// by 3 eps during insertion; print one JSON line per assembly and a summary.
//   sweep_gt_check synth SEED COUNT [FIRST]     |     sweep_gt_check dataset DIR
// (FIRST: start at that assembly index, to resume a long run; the assemblies are the same.)
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

#include "check_inputs.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "sweep/sweep.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

// The GT move with its first action shifted by `lateral` (perpendicular to the last action,
// the insertion), so the whole insertion runs 3 eps off its axis.
ExecutedMove shifted(const ExecutedMove& mv, double amount) {
    ExecutedMove out = mv;
    if (out.actions.size() < 2) return out;
    const Action& ins = out.actions.back();
    Vec3 v(ins[0], ins[1], ins[2]);
    if (v.norm() == 0) return out;
    v.normalize();
    Vec3 side = v.cross(Vec3::UnitX());
    if (side.norm() < 0.5) side = v.cross(Vec3::UnitY());
    side = side.normalized() * amount;
    for (int k = 0; k < 3; ++k) out.actions.front()[k] += side[k];
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s synth SEED COUNT | dataset DIR\n", argv[0]);
        return 2;
    }
    std::vector<Assembly> assemblies;
    if (std::string(argv[1]) == "synth" && argc >= 4) {
        SynthOptions so;
        so.seed = std::strtoull(argv[2], nullptr, 10);
        so.count = std::atoi(argv[3]);
        const int first = argc >= 5 ? std::atoi(argv[4]) : 0;
        for (int i = std::max(0, first); i < so.count; ++i) assemblies.push_back(synth_assembly(so, i));
    } else {
        assemblies = check::assemblies_with_order(argv[2]);
    }
    const double eps = 0.01;
    SweepOptions opt;
    GeometryCache cache;
    std::mutex io;
    std::atomic<size_t> moves{0}, gt_collided{0}, shifted_moves{0}, shifted_caught{0};
    const auto t0 = std::chrono::steady_clock::now();
    tbb::parallel_for(size_t(0), assemblies.size(), [&](size_t i) {
        const Assembly& a = assemblies[i];
        const Execution ex = execute_rollout(a, parse_plain(gt_plain_text(a)));
        const auto g = cache.get(a);
        size_t n = 0, bad = 0, sh = 0, caught = 0;
        std::string first_bad;
        for (const ExecutedMove& mv : ex.moves) {
            ++n;
            const TurnCollision tc = sweep_move(a, *g, mv, opt);
            if (tc.collided) {
                ++bad;
                if (first_bad.empty())
                    first_bad = a.parts[mv.part].id + " with " + tc.contact->with + " depth " +
                                std::to_string(tc.contact->depth);
            }
            if (mv.actions.size() >= 2) {
                ++sh;
                caught += sweep_move(a, *g, shifted(mv, 3 * eps), opt).collided ? 1 : 0;
            }
        }
        moves += n;
        gt_collided += bad;
        shifted_moves += sh;
        shifted_caught += caught;
        std::lock_guard<std::mutex> lock(io);
        std::printf("{\"assembly\": \"%s\", \"moves\": %zu, \"gt_collided\": %zu, \"shifted\": %zu, \"shifted_caught\": %zu%s%s%s}\n",
                    a.id.c_str(), n, bad, sh, caught, first_bad.empty() ? "" : ", \"first\": \"", first_bad.c_str(),
                    first_bad.empty() ? "" : "\"");
        std::fflush(stdout);
    });
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("{\"summary\": {\"assemblies\": %zu, \"moves\": %zu, \"gt_collided\": %zu, \"shifted\": %zu, "
                "\"shifted_caught\": %zu, \"seconds\": %.1f}}\n",
                assemblies.size(), moves.load(), gt_collided.load(), shifted_moves.load(), shifted_caught.load(), secs);
    return 0;
}
