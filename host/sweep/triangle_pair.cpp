#include "sweep/triangle_pair.hpp"

#include <algorithm>
#include <cmath>

#include "sweep/surface_queries.hpp"

namespace cadmate {
namespace {

// True when `axis` separates the projections of a and b by more than tau * |axis|.
inline bool separates(const Vec3& axis, const Vec3 a[3], const Vec3 b[3], double tau) {
    const double len2 = axis.squaredNorm();
    if (!(len2 > 1e-30)) return false;  // a near-zero axis (parallel edges) proves nothing
    const double pa0 = a[0].dot(axis), pa1 = a[1].dot(axis), pa2 = a[2].dot(axis);
    const double pb0 = b[0].dot(axis), pb1 = b[1].dot(axis), pb2 = b[2].dot(axis);
    const double margin = tau * std::sqrt(len2);
    const double amin = std::min({pa0, pa1, pa2}), amax = std::max({pa0, pa1, pa2});
    const double bmin = std::min({pb0, pb1, pb2}), bmax = std::max({pb0, pb1, pb2});
    return amax + margin < bmin || bmax + margin < amin;
}

}  // namespace

bool triangles_separated(const Vec3 a[3], const Vec3 b[3], double tau) {
    const Vec3 ea[3] = {a[1] - a[0], a[2] - a[1], a[0] - a[2]};
    const Vec3 eb[3] = {b[1] - b[0], b[2] - b[1], b[0] - b[2]};
    const Vec3 na = ea[0].cross(-ea[2]), nb = eb[0].cross(-eb[2]);
    // Face normals first: they decide most pairs that are not in contact.
    if (separates(na, a, b, tau) || separates(nb, a, b, tau)) return true;
    for (const Vec3& u : ea)
        for (const Vec3& w : eb)
            if (separates(u.cross(w), a, b, tau)) return true;
    // Coplanar (or nearly) triangles: in-plane edge normals.
    for (const Vec3& u : ea)
        if (separates(na.cross(u), a, b, tau)) return true;
    for (const Vec3& w : eb)
        if (separates(nb.cross(w), a, b, tau)) return true;
    return false;
}

double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
    const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    double s = 0, t = 0;
    if (a <= 1e-300 && e <= 1e-300) return r.norm();
    if (a <= 1e-300) {
        t = std::clamp(f / e, 0.0, 1.0);
    } else {
        const double c = d1.dot(r);
        if (e <= 1e-300) {
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = d1.dot(d2), denom = a * e - b * b;
            s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return ((p0 + d1 * s) - (q0 + d2 * t)).norm();
}

double disjoint_triangle_distance(const Vec3 a[3], const Vec3 b[3]) {
    double best = 1e300;
    for (int k = 0; k < 3; ++k) {
        best = std::min(best, point_triangle_distance(a[k], b[0], b[1], b[2]));
        best = std::min(best, point_triangle_distance(b[k], a[0], a[1], a[2]));
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            best = std::min(best, segment_distance(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
    return best;
}

}  // namespace cadmate
