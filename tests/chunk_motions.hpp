// Random near-contact motions for the chunk-certificate tests (the CPU's soundness against
// brute force, the GPU's verdicts against the CPU's): kind 0 moves a peg in and around its
// tight hole (peg radius 0.2, plate 0.2 thick at the origin), kind 1 a 0.4 x 0.4 x 0.2 block
// on the top face of a 2 x 2 x 0.5 box; small offsets, tilts and turns, a chunk [s0, s1].
// And insertion moves for the sweep-level tests.
#pragma once

#include "core/pose.hpp"
#include "core/rng.hpp"
#include "data/assembly.hpp"
#include "execute/execute.hpp"

namespace cadmate::chunk_motions {

struct Motion {
    Pose start;
    Action act;
    double s0, s1;
};

inline Motion random_motion(int kind, Rng& rng, double eps) {
    Motion m;
    const double off = rng.uniform(-1.5, 1.5) * eps, tilt = rng.uniform(-1, 1) * 0.02;
    if (kind == 0) {
        m.start = {off, rng.uniform(-1, 1) * eps, rng.uniform(-0.1, 0.3), tilt, 0, rng.uniform(-0.5, 0.5)};
        m.act = {rng.uniform(-2, 2) * eps, rng.uniform(-2, 2) * eps, rng.uniform(-0.4, 0.1),
                 rng.uniform(-1, 1) * 0.03, rng.uniform(-1, 1) * 0.03, rng.uniform(-0.3, 0.3)};
    } else {
        m.start = {rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0.35 + off, tilt, 0, rng.uniform(-1, 1)};
        m.act = {rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-2, 2) * eps,
                 rng.uniform(-1, 1) * 0.03, rng.uniform(-1, 1) * 0.03, rng.uniform(-0.5, 0.5)};
    }
    m.s0 = rng.uniform(0, 0.5);
    m.s1 = m.s0 + rng.uniform(0.05, 0.5);
    return m;
}

// Move i of an insertion series: the peg (Part_1 of `a`, over its tight hole in Part_0 at the
// origin) lowered 0.45 then 0.1 through the plate with small offsets, tilts and turns; every
// 4th pressed sideways by 1-4 eps into the wall.
inline ExecutedMove random_insertion(const Assembly& a, int i, Rng& rng, double eps) {
    ExecutedMove mv;
    mv.part = 1;
    mv.start = {rng.uniform(-1, 1) * eps, rng.uniform(-1, 1) * eps, 0.5, 0, 0, rng.uniform(-0.3, 0.3)};
    mv.world = {a.parts[0].initial_pose, mv.start};
    mv.placed = {1, 0};
    const double press = i % 4 == 0 ? rng.uniform(1, 4) * eps : rng.uniform(-0.5, 0.5) * eps;
    mv.actions.push_back({press, 0, -0.45, rng.uniform(-1, 1) * 0.01, 0, rng.uniform(-0.2, 0.2)});
    mv.actions.push_back({0, 0, -0.1, 0, 0, 0});
    return mv;
}

}  // namespace cadmate::chunk_motions
