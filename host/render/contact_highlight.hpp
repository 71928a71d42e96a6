// Where to paint a collision red: the triangles of each of the two colliding parts that
// reach into the other by more than half the tolerance (SPEC 5's inside test, through the
// sweep's part geometry; only triangles with edges up to a quarter of the part's radius,
// so a coarse mesh does not turn a whole face red), and surface points inside the other
// part. The points matter
// because a penetration is, by definition, hidden inside the other solid: the renderer
// draws them on top of everything (an X-ray marker), while the red triangles show where
// the surfaces cross.
#pragma once

#include <cstdint>
#include <vector>

#include "core/pose.hpp"
#include "sweep/part_geometry.hpp"

namespace cadmate {

struct ContactMasks {
    std::vector<uint8_t> a, b;  // per triangle of each part: 1 = red
    bool fallback = false;      // no point measurably inside: the (small) triangles of A
                                // within 2 eps of B's surface are marked instead (flush
                                // or coincident surfaces, SPEC 5's D case)
    std::vector<Vec3> points;   // world points of either surface inside the other
};

// `samples`: area-uniform surface samples per part tested for `points` (deterministic).
ContactMasks contact_masks(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B,
                           const RigidTransform& TB, double eps, int samples = 4000);

}  // namespace cadmate
