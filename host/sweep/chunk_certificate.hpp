// Chunk certificates for the CPU sweep: one proof that covers a run of consecutive checked
// poses of a contact phase (a peg sliding down its hole, a washer down its shaft), where
// conservative advancement has no separation to skip by and every pose would otherwise need
// its own pair test.
//
// Claim proven, for the moving part X over s in [s0, s1] of one Euler-linear action and a
// fixed part Y (both watertight): every surface point of X is at most kChunkShift * eps deep
// in Y, and every surface point of Y at most that deep in X, at every s. Then P <= eps at
// every pose of the chunk, so test_pair can only clear there on its surfaces' part (its lower
// bounds are depths of surface points) and its verdict is test_pair_shallow_surfaces' (the
// broad phase and D's probes): the skipping sweep stays identical to the dense one.
//
// How (the swept form of the pair test's shifted-patch certificate):
//  - chord bound: along an Euler-linear action t is linear and |d2/ds2 R(s) p| <= w^2 |p|
//    (w = |drx| + |dry| + |drz|), so every point of X at s lies within
//    mu = w^2 radius (s1 - s0)^2 / 8 of the segment between its positions at s0 and s1, and a
//    triangle of X at s lies in the hull of its six end vertices grown by mu;
//  - a patch (a BVH leaf's triangles) moved by v, |v| <= kChunkShift * eps, that a separating
//    axis proves disjoint from every triangle of the other part over the whole chunk (the
//    static triangle against the swept hull grown by mu) never meets the other part's
//    surface; the moved patch is connected, so it stays on one side (watertight: the winding
//    number is constant off the surface, also as the surface moves), and one point outside at
//    one s puts all of it outside at every s: every point of the patch is within |v| of free
//    space, its depth at most |v|;
//  - BVH nodes whose swept ball stays farther than its radius from the other surface, with
//    its centre outside, are outside at every s and are not opened.
// Any failure only means no certificate: the sweep then tests the pose as before.
#pragma once

#include <cstdint>

#include "sweep/hd/hd_geometry.hpp"
#include "sweep/hd/hd_pose.hpp"

namespace cadmate {

// Depth bound the certificate proves, in units of eps: below 1 so that the pair test's
// rounded depths (exact point-triangle distances, ~1e-15 relative) cannot pass eps there.
constexpr double kChunkShift = 0.99;

// X over [s0, s1] of one action, in Y's frame.
struct ChunkMotion {
    hd::M3 R0, R1;  // X-local -> Y-local at s0 and s1
    hd::V3 t0, t1;
    double mu = 0;      // chord bound: how far a point of X strays from its end-to-end segment
    double travel = 0;  // how far a point of X moves from its position at s0
};

// `start`: X's pose when the action starts; `action`: its 6 deltas; TY: Y's fixed transform;
// radius: X's bounding radius about its origin (the sweep's).
ChunkMotion chunk_motion(const hd::Rigid& TY, const double start[6], const double action[6], double s0, double s1,
                         double radius);

// true: the claim above holds over the chunk (both directions). eps: the sweep's tolerance.
bool surfaces_shallow_over_chunk(const hd::GeomView& X, const hd::GeomView& Y, const ChunkMotion& m, double eps);

}  // namespace cadmate
