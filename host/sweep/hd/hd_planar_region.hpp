// Distance bounds to a flat region of a mesh: when the triangles around a point that lie in
// one plane form a convex polygon (the two halves of a rectangular facet, a whole flat face),
// the distance to that polygon is convex, so its maximum over a patch is at the patch's
// vertices. The pair test uses it as an upper bound on the depth of a patch lying along a
// face of the other part. Fixed capacity: at most kMaxMembers coplanar triangles are joined
// (more only tighten the bound; fewer keep it valid).
#pragma once

#include "sweep/hd/hd_geometry.hpp"

namespace cadmate::hd {

constexpr int kMaxMembers = 32;
constexpr int kMaxHullPoints = 3 * kMaxMembers;

struct P2 {
    double x, y;
};

struct PlanarRegion {
    V3 origin, normal, u, w;    // plane frame: origin + a u + b w
    P2 hull[kMaxHullPoints];    // counter-clockwise convex polygon in (u, w)
    int hull_size = 0;
    bool valid = false;
};

CADMATE_HD double cross2(P2 o, P2 a, P2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }
CADMATE_HD bool p2_less(P2 a, P2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// Andrew's monotone chain over pts[0..n) (sorted in place); writes the hull counter-clockwise
// without repeated points to out and returns its size. n <= kMaxHullPoints.
CADMATE_HD int convex_hull(P2* pts, int n, P2* out) {
    // Insertion sort: n is small, and any correct sort gives the same sequence (total order).
    for (int i = 1; i < n; ++i) {
        const P2 key = pts[i];
        int j = i - 1;
        while (j >= 0 && p2_less(key, pts[j])) {
            pts[j + 1] = pts[j];
            --j;
        }
        pts[j + 1] = key;
    }
    int m = 0;  // unique
    for (int i = 0; i < n; ++i)
        if (m == 0 || !(pts[i].x == pts[m - 1].x && pts[i].y == pts[m - 1].y)) pts[m++] = pts[i];
    if (m < 3) {
        for (int i = 0; i < m; ++i) out[i] = pts[i];
        return m;
    }
    P2 h[2 * kMaxHullPoints];
    int k = 0;
    for (int i = 0; i < m; ++i) {
        while (k >= 2 && cross2(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
        h[k++] = pts[i];
    }
    for (int i = m - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross2(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
        h[k++] = pts[i - 1];
    }
    for (int i = 0; i < k - 1; ++i) out[i] = h[i];
    return k - 1;
}

CADMATE_HD double polygon_area(const P2* p, int n) {
    double a = 0;
    for (int i = 0; i < n; ++i) {
        const P2 q = p[i], r = p[(i + 1) % n];
        a += q.x * r.y - r.x * q.y;
    }
    return 0.5 * a;
}

CADMATE_HD double segment_distance_sq(P2 p, P2 a, P2 b) {
    const P2 ab{b.x - a.x, b.y - a.y};
    const double len2 = ab.x * ab.x + ab.y * ab.y;
    const double t = len2 > 0 ? dclamp(((p.x - a.x) * ab.x + (p.y - a.y) * ab.y) / len2, 0.0, 1.0) : 0.0;
    const double dx = p.x - (a.x + t * ab.x), dy = p.y - (a.y + t * ab.y);
    return dx * dx + dy * dy;
}

// The convex region formed by the triangles of candidates[0..n) coplanar with triangle `seed`
// (including it), or just the seed triangle when their union is not convex.
CADMATE_HD void planar_region(const GeomView& g, uint32_t seed, const uint32_t* candidates, uint32_t n, PlanarRegion& r) {
    r.valid = false;
    r.hull_size = 0;
    const V3 nrm = g.normal[seed];
    if (is_zero(nrm)) return;
    r.normal = nrm;
    r.origin = g.v[g.tri[seed].i[0]];
    r.u = normalized(g.v[g.tri[seed].i[1]] - r.origin);
    r.w = cross(nrm, r.u);
    auto to2 = [&](V3 x) { return P2{dot(x - r.origin, r.u), dot(x - r.origin, r.w)}; };

    // Coplanar: same normal and on the plane, up to float noise of the mesh.
    uint32_t members[kMaxMembers];
    int nm = 0;
    members[nm++] = seed;
    for (uint32_t i = 0; i < n && nm < kMaxMembers; ++i) {
        const uint32_t t = candidates[i];
        if (t == seed || dot(g.normal[t], nrm) < 1.0 - 1e-9) continue;
        bool on = true;
        for (int k = 0; k < 3 && on; ++k) on = fabs(dot(g.v[g.tri[t].i[k]] - r.origin, nrm)) < 1e-6;
        if (on) members[nm++] = t;
    }
    P2 pts[kMaxHullPoints];
    auto hull_of = [&](int count, double* area_sum) {
        *area_sum = 0;
        for (int m = 0; m < count; ++m) {
            const uint32_t t = members[m];
            const P2 a = to2(vert(g, t, 0)), b = to2(vert(g, t, 1)), c = to2(vert(g, t, 2));
            pts[3 * m] = a;
            pts[3 * m + 1] = b;
            pts[3 * m + 2] = c;
            *area_sum += 0.5 * fabs(cross2(a, b, c));
        }
        r.hull_size = convex_hull(pts, 3 * count, r.hull);
    };
    double area = 0;
    hull_of(nm, &area);
    // The union is convex iff it fills its hull (mesh triangles do not overlap).
    if (nm > 1 && fabs(polygon_area(r.hull, r.hull_size) - area) > 1e-9 * dmax(1.0, area)) hull_of(1, &area);
    if (r.hull_size < 3) return;
    r.valid = true;
}

// Exact distance from x to the region's polygon.
CADMATE_HD double distance_to_region(const PlanarRegion& r, V3 x) {
    const double h = dot(x - r.origin, r.normal);
    const P2 q{dot(x - r.origin, r.u), dot(x - r.origin, r.w)};
    bool in = true;
    double best = 1e300;
    for (int i = 0; i < r.hull_size; ++i) {
        const P2 a = r.hull[i], b = r.hull[(i + 1) % r.hull_size];
        if (cross2(a, b, q) < 0) in = false;
        best = dmin(best, segment_distance_sq(q, a, b));
    }
    return in ? fabs(h) : sqrt(h * h + best);
}

}  // namespace cadmate::hd
