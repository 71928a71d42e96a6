// Distance bounds to a flat region of a mesh: when the triangles around a point that lie in
// one plane form a convex polygon (e.g. the two halves of a rectangular facet, a whole flat
// face), the distance to that polygon is a convex function, so its maximum over a patch is
// at the patch's vertices. pair_test uses it as an upper bound on the depth of a patch
// lying along a face of the other part.
#pragma once

#include <vector>

#include "sweep/part_geometry.hpp"

namespace cadmate {

struct PlanarRegion {
    Vec3 origin, normal, u, w;       // plane frame: origin + a u + b w
    std::vector<Eigen::Vector2d> hull;  // counter-clockwise convex polygon in (u, w)
    bool valid = false;
};

// The convex region formed by the triangles of `candidates` coplanar with triangle `seed`
// (including it), or just the seed triangle when their union is not convex.
PlanarRegion planar_region(const PartGeometry& g, uint32_t seed, const std::vector<uint32_t>& candidates);

// Exact distance from x to the region's polygon.
double distance_to_region(const PlanarRegion& r, const Vec3& x);

}  // namespace cadmate
