// A batch of random rollouts' moves over small synthetic assemblies, for the sweep tests that
// compare a batch sweep (the GPU's, the CPU move pool's) with sweep_move move by move, and the
// comparison itself.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "core/rng.hpp"
#include "execute/execute.hpp"
#include "sweep/flat_moves.hpp"
#include "sweep/sweep.hpp"
#include "synth/random_rollout.hpp"
#include "synth/synth.hpp"

namespace cadmate::test {

struct Batch {
    std::vector<Assembly> assemblies;
    GeometryCache cache;
    std::vector<std::shared_ptr<const AssemblyGeometry>> geometry;
    std::vector<Execution> executions;
    std::vector<SweepMoveRef> refs;
};

inline void make_batch(Batch& b, std::vector<Assembly> assemblies, size_t per_assembly, uint64_t seed) {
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

inline std::vector<Assembly> small_synthetic(uint64_t seed, int count) {
    SynthOptions so;
    so.seed = seed;
    so.count = count;
    so.min_parts = 2;
    so.max_parts = 6;
    so.segments = 8;
    return synth_dataset(so);
}

// Same flag and, when colliding, the same contact: action, s, part and depth bit for bit (the
// pair test is one source for every engine). i names the move in the message.
inline void expect_same(const TurnCollision& want, const TurnCollision& got, size_t i) {
    ASSERT_EQ(want.collided, got.collided) << "move " << i;
    if (!want.collided) return;
    EXPECT_EQ(want.contact->action, got.contact->action) << "move " << i;
    EXPECT_EQ(want.contact->s, got.contact->s) << "move " << i;
    EXPECT_EQ(want.contact->with, got.contact->with) << "move " << i;
    EXPECT_EQ(want.contact->depth, got.contact->depth) << "move " << i;
}

}  // namespace cadmate::test
