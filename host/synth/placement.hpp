// Initial poses and ground-truth trajectories (paper A.2, SPEC 5 placed-set semantics).
//
// Sequentially over the ground-truth order, with G_t = the base at its final pose plus
// the parts already initialised, at their INITIAL poses:
//  1. A.2: start at the final pose and step t <- t + lambda v while the part overlaps G_t
//     by the projection-distance criterion (and, stricter than the paper, while it
//     overlaps any single member of G_t), at most max_iter steps;
//  2. push further along v until the part's bounding sphere (centre t, radius = largest
//     local vertex norm) lies in {x : x.v > h + margin}, h = max x.v over the PLACED set
//     (base + earlier parts at FINAL poses): the pre-insertion pose;
//  3. initial pose = pre-insertion + a sideways offset perpendicular to v and, for a
//     share of parts, a rotation; stepped along v again while it overlaps G_t.
// Trajectory = [approach: pre-insertion - initial, insertion: final - pre-insertion].
// The approach stays in the (convex) half-space whatever the rotation does, the
// placed set stays outside it, so it cannot collide; the insertion is the template's
// collision-free slide along -v.
#pragma once

#include <vector>

#include "core/pose.hpp"
#include "synth/assemble.hpp"
#include "synth/rng.hpp"

namespace cadmate::synth {

struct PlacementOptions {
    double alpha = 0.55;        // A.2 relaxation factor
    double lambda = 0.25;       // A.2 step along v
    int max_iter = 400;         // A.2 iteration cap
    double margin = 0.2;        // half-space margin beyond the placed set
    double offset_min = 0.5, offset_max = 3.0;  // sideways perturbation length
    double rotation_share = 0.3;                // share of parts with a rotated initial pose
    double rotation_max = 0.6;                  // each Euler angle in [-max, max]
    int fixup_iter = 4000;      // cap for step 3's re-check
};

struct PartPlacement {
    Pose initial{}, pre_insertion{}, final{};
    std::vector<Action> trajectory;  // empty for the base
};

// One entry per part (indices as in `parts`). Draws exactly the same number of random
// numbers per movable part whatever the geometry, so tessellation never shifts the stream.
std::vector<PartPlacement> place_parts(const std::vector<WorldPart>& parts, int base,
                                       const std::vector<int>& order, Rng& rng,
                                       const PlacementOptions& opt = {});

}  // namespace cadmate::synth
