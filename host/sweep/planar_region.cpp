#include "sweep/planar_region.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace cadmate {
namespace {

using P2 = Eigen::Vector2d;

double cross2(const P2& o, const P2& a, const P2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain; returns the hull counter-clockwise without repeated points.
std::vector<P2> convex_hull(std::vector<P2> pts) {
    std::sort(pts.begin(), pts.end(), [](const P2& a, const P2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    if (pts.size() < 3) return pts;
    std::vector<P2> h(2 * pts.size());
    size_t k = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        while (k >= 2 && cross2(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
        h[k++] = pts[i];
    }
    for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross2(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
        h[k++] = pts[i - 1];
    }
    h.resize(k - 1);
    return h;
}

double polygon_area(const std::vector<P2>& p) {
    double a = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        const P2& q = p[i];
        const P2& r = p[(i + 1) % p.size()];
        a += q.x() * r.y() - r.x() * q.y();
    }
    return 0.5 * a;
}

double segment_distance_sq(const P2& p, const P2& a, const P2& b) {
    const P2 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * ab)).squaredNorm();
}

}  // namespace

PlanarRegion planar_region(const PartGeometry& g, uint32_t seed, const std::vector<uint32_t>& candidates) {
    PlanarRegion r;
    const Vec3& n = g.normal[seed];
    if (n.isZero()) return r;
    r.normal = n;
    r.origin = g.v[g.tri[seed][0]];
    r.u = (g.v[g.tri[seed][1]] - r.origin).normalized();
    r.w = n.cross(r.u);
    auto to2 = [&](const Vec3& x) { return P2((x - r.origin).dot(r.u), (x - r.origin).dot(r.w)); };

    // Coplanar: same normal and on the plane, up to float noise of the mesh.
    std::vector<uint32_t> members{seed};
    for (uint32_t t : candidates) {
        if (t == seed || g.normal[t].dot(n) < 1.0 - 1e-9) continue;
        bool on = true;
        for (int k = 0; k < 3 && on; ++k) on = std::abs((g.v[g.tri[t][k]] - r.origin).dot(n)) < 1e-6;
        if (on) members.push_back(t);
    }
    auto hull_of = [&](const std::vector<uint32_t>& ts, double* area_sum) {
        std::vector<P2> pts;
        *area_sum = 0;
        for (uint32_t t : ts) {
            const P2 a = to2(g.v[g.tri[t][0]]), b = to2(g.v[g.tri[t][1]]), c = to2(g.v[g.tri[t][2]]);
            pts.insert(pts.end(), {a, b, c});
            *area_sum += 0.5 * std::abs(cross2(a, b, c));
        }
        return convex_hull(pts);
    };
    double area = 0;
    std::vector<P2> hull = hull_of(members, &area);
    // The union is convex iff it fills its hull (mesh triangles do not overlap).
    if (members.size() > 1 && std::abs(polygon_area(hull) - area) > 1e-9 * std::max(1.0, area)) {
        members.assign(1, seed);
        hull = hull_of(members, &area);
    }
    if (hull.size() < 3) return r;
    r.hull = std::move(hull);
    r.valid = true;
    return r;
}

double distance_to_region(const PlanarRegion& r, const Vec3& x) {
    const double h = (x - r.origin).dot(r.normal);
    const P2 q((x - r.origin).dot(r.u), (x - r.origin).dot(r.w));
    bool in = true;
    double best = 1e300;
    for (size_t i = 0; i < r.hull.size(); ++i) {
        const P2& a = r.hull[i];
        const P2& b = r.hull[(i + 1) % r.hull.size()];
        if (cross2(a, b, q) < 0) in = false;
        best = std::min(best, segment_distance_sq(q, a, b));
    }
    return in ? std::abs(h) : std::sqrt(h * h + best);
}

}  // namespace cadmate
