// Two-triangle queries in 3-D: a conservative separation test and the exact distance.
//
// triangles_separated (separating axis theorem) returns true only when the triangles are provably disjoint: some candidate axis (either
// face normal, the nine edge-edge cross products, and the six in-plane edge normals that
// separate coplanar triangles) leaves a gap wider than `tau` times the axis length between
// the two projections. `tau` absorbs rounding in the projections, so "true" survives any
// floating-point noise smaller than tau; touching, coplanar-overlapping and intersecting
// triangles return false. The axis set is complete: disjoint triangles farther apart than
// about tau are always reported disjoint.
#pragma once

#include "core/pose.hpp"

namespace cadmate {

bool triangles_separated(const Vec3 a[3], const Vec3 b[3], double tau);

// The same test for segment p0-p1 against triangle b (its axes: b's normal and in-plane edge
// normals, the segment's normal within b's plane, the three segment-edge cross products).
bool segment_triangle_separated(const Vec3& p0, const Vec3& p1, const Vec3 b[3], double tau);

// Distance between two disjoint triangles: the least of the six vertex-triangle and nine
// edge-edge distances (for disjoint triangles the closest pair always involves a vertex or
// two edges). Meaningless for intersecting triangles: test triangles_separated first.
double disjoint_triangle_distance(const Vec3 a[3], const Vec3 b[3]);

// Exact distance between segments p0-p1 and q0-q1 (Ericson, Real-Time Collision Detection 5.1.9).
double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

}  // namespace cadmate
