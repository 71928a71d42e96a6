// Random rollouts around the ground truth, as executed moves, for the sweep checks (dense vs
// skipping, GPU vs CPU): every movable part in a random order, its GT displacement split
// into 1-3 actions with noise of one of four scales (0.02, 0.05, 0.1, 0.3 in translation,
// a tenth of that in radians), so some sweeps end clear, some in contact, some colliding.
#pragma once

#include "core/rng.hpp"
#include "data/assembly.hpp"
#include "execute/execute.hpp"

namespace cadmate {

Execution random_rollout(const Assembly& a, Rng& rng);

}  // namespace cadmate
