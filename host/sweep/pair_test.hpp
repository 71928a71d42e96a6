// The collision test of SPEC 5 for two parts at fixed poses.
//
// With d_X the depth inside solid X (0 outside; inside = winding number >= 0.5):
//   P(A,B) = max(sup_{p in dA} d_B(p), sup_{q in dB} d_A(q)),  D(A,B) = sup_x min(d_A(x), d_B(x)).
// A and B collide iff max(P, D) > eps. Accuracy contract: reported colliding whenever
// max(P, D) >= eps + delta, never when max(P, D) <= eps - delta.
//
// Method (branch and bound): each part's BVH is walked in the other part's frame; a node or
// (sub)triangle patch with bounding ball (c, rho) gets a lower bound on the depth of its
// surface points (the depth at one of its points) and upper bounds (depth(c) + rho; for a
// triangle also max over its vertices of the distance to the triangle of the other part
// closest to c, valid because distance to a convex set is convex). A patch is decided when
// its lower bound exceeds eps (collide: a depth above eps is found, so the exact verdict) or its
// upper bound is below eps + delta
// (clear); otherwise it is split (BVH children, then longest-edge bisection of triangles),
// which terminates once rho < delta. Patches above hd::kCertifyRadius * eps are split without
// trying the dearer upper bounds (docs/collisions.md). D is probed at the deep interior points
// of each part.
// The code is in sweep/hd/hd_pair_test.hpp, compiled for the CPU here and for the GPU by
// kernels/sweep/, so both engines reach bit-identical verdicts on identical transforms.
#pragma once

#include "core/pose.hpp"
#include "sweep/hd/hd_pair_test.hpp"  // PairTolerance, PairResult
#include "sweep/part_geometry.hpp"

namespace cadmate {

// A at pose TA, B at pose TB (part-local -> world).
PairResult test_pair(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B, const RigidTransform& TB,
                     const PairTolerance& tol);

// X at a sweep pose (6 numbers: hd::pose_rigid, as the GPU computes it) against Y at TY:
// the GPU sweep's deferred tests, run here with the CPU engine's compile options.
PairResult test_pair_at_pose(const PartGeometry& X, const double pose[6], const PartGeometry& Y, const hd::Rigid& TY,
                             const PairTolerance& tol);

// One piece of a split pair test (hd::run_pair_piece) under the CPU engine's compile options:
// the GPU's deferred pieces run here and give the kernel's result.
hd::PieceResult pair_piece(const PartGeometry& A, const PartGeometry& B, const hd::PairSplit& split,
                           const PairTolerance& tol, int direction, hd::PairEntry entry);

}  // namespace cadmate
