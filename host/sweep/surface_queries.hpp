// Point queries against one part's surface, in its local frame: closest point (exact
// point-triangle distance, BVH nearest-first) and the generalised winding number
// (hierarchical: exact solid angles near the point, a dipole approximation for far nodes).
#pragma once

#include "sweep/part_geometry.hpp"

namespace cadmate {

struct ClosestHit {
    double dist = 1e300;  // distance to the closest surface point (1e300: none within max_dist)
    uint32_t tri = UINT32_MAX;
    Vec3 point = Vec3::Zero();
    int feature = 0;  // 0 face, 1..3 vertex a/b/c, 4..6 edge ab/bc/ca of `tri`
};

// Closest surface point to x among those within max_dist.
ClosestHit closest_point(const PartGeometry& g, const Vec3& x, double max_dist = 1e300);

// Appends to `out` every triangle whose distance to x is at most r.
void triangles_within(const PartGeometry& g, const Vec3& x, double r, std::vector<uint32_t>& out);

// Appends to `out` every triangle of g not provably disjoint from triangle (a, b, c)
// (separating axes with rounding margin tau; see triangle_pair.hpp). Stops and
// returns false once more than max_count would be listed. On a mesh of integer winding number, an empty
// list means the winding number is the same at every point of (a, b, c).
bool triangles_touching(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double tau,
                        std::vector<uint32_t>& out, size_t max_count);

// Distance from triangle (a, b, c) to g's surface, capped at `cap`; 0 when some triangle of
// g is not provably disjoint from it (touching or crossing, see triangles_separated).
double surface_distance_to_triangle(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double cap,
                                    double tau);

// Exact distance from x to triangle (a, b, c) and the closest point on it.
double point_triangle_distance(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* closest = nullptr,
                               int* feature = nullptr);

// Generalised winding number at x; a node whose centroid is farther than beta * radius
// uses its dipole term (error O((radius / distance)^2) relative to that node's term).
double winding_number(const PartGeometry& g, const Vec3& x, double beta = 2.0);
// Exact sum of solid angles over every triangle (reference; O(triangles)).
double winding_number_exact(const PartGeometry& g, const Vec3& x);

// Inside-ness of SPEC 5 (winding number >= 0.5). For closed, consistently oriented meshes
// it is decided exactly and cheaply by the pseudo-normal at the closest point.
bool inside(const PartGeometry& g, const Vec3& x);
// Same with the closest point already known (hit = closest_point(g, x) without a radius cap).
bool inside_given_closest(const PartGeometry& g, const Vec3& x, const ClosestHit& hit);

// SPEC 5's d_X(x): distance to the surface for x inside, 0 outside.
double depth_inside(const PartGeometry& g, const Vec3& x);

}  // namespace cadmate
