// Identical moves are swept once per batch. The G samples of one GRPO prompt often write the
// same turns (the same first part with the same actions; at low temperature whole
// responses), and a move's sweep is a deterministic function of what move_sweep_key
// records: the assembly and its geometry, the moving part, its start pose, its actions, and
// the poses of the parts it is checked against (SPEC 4's placed set, or every part with
// collide-with all). Equal keys -> equal TurnCollision, bit for bit, on either device.
#pragma once

#include <string>
#include <vector>

#include "execute/execute.hpp"
#include "sweep/flat_moves.hpp"
#include "sweep/sweep.hpp"

namespace cadmate {

// The bytes a sweep of `mv` reads (poses and actions by their bit patterns: -0.0 and 0.0 are
// different keys, which only costs a sweep).
std::string move_sweep_key(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& mv,
                           bool collide_with_all);

// Per input move: the index of the first move of the list with the same key (itself when
// it is the first), so a batch sweeps each distinct move once and copies the result.
std::vector<size_t> first_identical_move(const std::vector<std::string>& keys);

// The distinct moves of a batch: refs[d] is swept for each d, and input move r takes the
// result of refs[of_ref[r]]. reuse false: every move its own (of_ref[r] == r).
struct DistinctMoves {
    std::vector<SweepMoveRef> refs;
    std::vector<size_t> of_ref;
};
DistinctMoves distinct_moves(const std::vector<SweepMoveRef>& refs, bool reuse, bool collide_with_all);

}  // namespace cadmate
