// bench_sweep's workload, shared with sweep_fingerprint so both sweep the same moves: 10-part
// synthetic assemblies of seed 4242 with ~2k triangles a part, each GT move followed by a
// jittered copy drawn from one Rng(17) in move order.
#pragma once

#include <vector>

#include "core/rng.hpp"
#include "execute/execute.hpp"
#include "synth/synth.hpp"

namespace cadmate::sweep_bench {

inline std::vector<Assembly> assemblies(int count, int part_triangles = 2000) {
    SynthOptions so;
    so.seed = 4242;
    so.count = count;
    so.min_parts = so.max_parts = 10;
    so.part_triangles = part_triangles;
    return synth_dataset(so);
}

constexpr uint64_t kNoiseSeed = 17;

// The move with every action jittered: 0.05 in translation, 0.01 rad in rotation.
inline ExecutedMove jittered(const ExecutedMove& move, Rng& rng) {
    ExecutedMove noisy = move;
    for (Action& act : noisy.actions) {
        for (int k = 0; k < 3; ++k) act[k] += 0.05 * rng.normal();
        for (int k = 3; k < 6; ++k) act[k] += 0.01 * rng.normal();
    }
    return noisy;
}

}  // namespace cadmate::sweep_bench
