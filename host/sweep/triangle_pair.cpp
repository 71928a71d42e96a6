// Host entry points of the two-triangle queries (shared code: sweep/hd/hd_queries.hpp).
#include "sweep/triangle_pair.hpp"

#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"

namespace cadmate {

bool triangles_separated(const Vec3 a[3], const Vec3 b[3], double tau) {
    const hd::V3 x[3] = {to_hd(a[0]), to_hd(a[1]), to_hd(a[2])}, y[3] = {to_hd(b[0]), to_hd(b[1]), to_hd(b[2])};
    return hd::triangles_separated(x, y, tau);
}

bool segment_triangle_separated(const Vec3& p0, const Vec3& p1, const Vec3 b[3], double tau) {
    const hd::V3 y[3] = {to_hd(b[0]), to_hd(b[1]), to_hd(b[2])};
    return hd::segment_triangle_separated(to_hd(p0), to_hd(p1), y, tau);
}

double disjoint_triangle_distance(const Vec3 a[3], const Vec3 b[3]) {
    const hd::V3 x[3] = {to_hd(a[0]), to_hd(a[1]), to_hd(a[2])}, y[3] = {to_hd(b[0]), to_hd(b[1]), to_hd(b[2])};
    return hd::disjoint_triangle_distance(x, y);
}

double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
    return hd::segment_distance(to_hd(p0), to_hd(p1), to_hd(q0), to_hd(q1));
}

}  // namespace cadmate
