// Point and triangle queries against one part's surface, in its local frame, shared by the
// CPU engine and the CUDA kernels: closest point (exact point-triangle distance, BVH
// nearest-first), the hierarchical generalised winding number, inside-ness by pseudo-normals,
// triangles near a point or touching a triangle, and two-triangle separation and distance.
// Every function is iterative with fixed-size stacks and caller-provided output buffers.
#pragma once

#include "sweep/hd/hd_geometry.hpp"

namespace cadmate::hd {

constexpr int kBvhStack = 128;  // Embree's builder is capped at depth 64
// Rounding margin of the separating-axis test, far below delta: coordinates are O(1-10).
constexpr double kSeparationTau = 1e-9;

struct Hit {
    double dist = 1e300;  // distance to the closest surface point (1e300: none within the cap)
    uint32_t tri = UINT32_MAX;
    V3 point{0, 0, 0};
    int feature = 0;  // 0 face, 1..3 vertex a/b/c, 4..6 edge ab/bc/ca of `tri`
};

CADMATE_HD double box_distance_sq(const BvhNode& n, V3 x) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
        const double lo = n.lo[k], hi = n.hi[k], xk = x[k];
        const double e = xk < lo ? lo - xk : (xk > hi ? xk - hi : 0.0);
        d2 += e * e;
    }
    return d2;
}

// The boxes [alo, ahi] and [blo, bhi] are more than `grow` apart along some axis.
CADMATE_HD bool boxes_apart(V3 alo, V3 ahi, V3 blo, V3 bhi, double grow) {
    for (int k = 0; k < 3; ++k)
        if (alo[k] > bhi[k] + grow || blo[k] > ahi[k] + grow) return true;
    return false;
}

// Depth-first walk shared by the unordered queries. enter(index, node) says whether to open
// a node; visit(triangle) returns false to stop the walk. Returns false when a visit stopped it.
template <class Enter, class Visit>
CADMATE_HD bool visit_bvh(const GeomView& g, Enter&& enter, Visit&& visit) {
    if (g.num_nodes == 0) return true;
    uint32_t stack[kBvhStack];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const uint32_t ni = stack[--sp];
        const BvhNode& n = g.nodes[ni];
        if (!enter(ni, n)) continue;
        if (n.leaf()) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i)
                if (!visit(g.prims[i])) return false;
            continue;
        }
        if (sp + 2 > kBvhStack) continue;
        stack[sp++] = n.first;
        stack[sp++] = n.first + 1;
    }
    return true;
}

// Exact distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
CADMATE_HD double point_triangle_distance(V3 p, V3 a, V3 b, V3 c, V3* closest = nullptr, int* feature = nullptr) {
    int f = 0;
    const V3 ab = b - a, ac = c - a, ap = p - a;
    V3 q;
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        q = a;
        f = 1;
    } else {
        const V3 bp = p - b;
        const double d3 = dot(ab, bp), d4 = dot(ac, bp);
        if (d3 >= 0 && d4 <= d3) {
            q = b;
            f = 2;
        } else {
            const double vc = d1 * d4 - d3 * d2;
            if (vc <= 0 && d1 >= 0 && d3 <= 0) {
                q = a + (d1 / (d1 - d3)) * ab;
                f = 4;
            } else {
                const V3 cp = p - c;
                const double d5 = dot(ab, cp), d6 = dot(ac, cp);
                if (d6 >= 0 && d5 <= d6) {
                    q = c;
                    f = 3;
                } else {
                    const double vb = d5 * d2 - d1 * d6;
                    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
                        q = a + (d2 / (d2 - d6)) * ac;
                        f = 6;
                    } else {
                        const double va = d3 * d6 - d5 * d4;
                        if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
                            q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
                            f = 5;
                        } else {
                            const double denom = va + vb + vc;
                            if (!(fabs(denom) > 0)) {
                                q = a;  // degenerate triangle: fall back to a vertex
                                f = 1;
                            } else {
                                const double v = vb / denom, w = vc / denom;
                                q = a + ab * v + ac * w;
                            }
                        }
                    }
                }
            }
        }
    }
    if (closest) *closest = q;
    if (feature) *feature = f;
    return norm(p - q);
}

// Lower bound on the distance from x to every triangle under a node with this slab (0 when
// it has none).
CADMATE_HD double slab_distance(const NodeSlab& s, V3 x) {
    if (is_zero(s.axis)) return 0.0;
    const double p = dot(x, s.axis);
    return dmax3(0.0, p - s.hi, s.lo - p);
}

// True when triangle (a, b, c) lies wholly beyond the slab by more than m along its axis:
// every triangle under the node is then farther than m from it. Call it only for a kept slab
// (nonzero axis). (A bool with early exits, not the gap itself: it is on the touched-triangle
// query's hot path, where computing the gap cost 11%.)
CADMATE_HD bool slab_beyond(const NodeSlab& s, V3 a, V3 b, V3 c, double m) {
    const double p0 = dot(a, s.axis), p1 = dot(b, s.axis), p2 = dot(c, s.axis);
    return dmin3(p0, p1, p2) > s.hi + m || dmax3(p0, p1, p2) < s.lo - m;
}

// Closest surface point to x among those within max_dist.
CADMATE_HD Hit closest_point(const GeomView& g, V3 x, double max_dist = 1e300) {
    Hit best;
    if (g.num_tri == 0) return best;
    double best_d2 = max_dist >= 1e150 ? 1e300 : max_dist * max_dist;
    // Nearest-first: push the farther child first so the nearer one pops next.
    uint32_t stack[kBvhStack];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const uint32_t ni = stack[--sp];
        const BvhNode& n = g.nodes[ni];
        if (box_distance_sq(n, x) > best_d2) continue;
        // The node's slab bounds the distance too (a triangle it prunes is strictly farther
        // than the best so far, so it could never be picked: the answer is the same).
        if (g.slabs) {
            const double s = slab_distance(g.slabs[ni], x);
            if (s * s > best_d2 * (1.0 + 1e-12)) continue;
        }
        if (n.leaf()) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                const uint32_t t = g.prims[i];
                V3 q;
                int f;
                const double d = point_triangle_distance(x, vert(g, t, 0), vert(g, t, 1), vert(g, t, 2), &q, &f);
                if (d * d <= best_d2) {
                    best_d2 = d * d;
                    best.dist = d;
                    best.tri = t;
                    best.point = q;
                    best.feature = f;
                }
            }
            continue;
        }
        const uint32_t l = n.first, r = n.first + 1;
        const double dl = box_distance_sq(g.nodes[l], x), dr = box_distance_sq(g.nodes[r], x);
        if (sp + 2 > kBvhStack) continue;  // cannot happen with maxDepth 64
        if (dl <= dr) {
            if (dr <= best_d2) stack[sp++] = r;
            if (dl <= best_d2) stack[sp++] = l;
        } else {
            if (dl <= best_d2) stack[sp++] = l;
            if (dr <= best_d2) stack[sp++] = r;
        }
    }
    return best;
}

// Writes to out[0..*count) every triangle within distance r of x; false (and a partial list)
// when more than cap would be listed.
CADMATE_HD bool triangles_within(const GeomView& g, V3 x, double r, uint32_t* out, uint32_t cap, uint32_t* count) {
    *count = 0;
    if (g.num_tri == 0) return true;
    const double r2 = r * r;
    return visit_bvh(
        g, [&](uint32_t, const BvhNode& n) { return box_distance_sq(n, x) <= r2; },
        [&](uint32_t t) {
            if (!(point_triangle_distance(x, vert(g, t, 0), vert(g, t, 1), vert(g, t, 2)) <= r)) return true;
            if (*count >= cap) return false;
            out[(*count)++] = t;
            return true;
        });
}

// True when `axis` separates the projections of a and b by more than tau * |axis|.
CADMATE_HD bool separates(V3 axis, const V3 a[3], const V3 b[3], double tau) {
    const double len2 = norm2(axis);
    if (!(len2 > 1e-30)) return false;  // a near-zero axis (parallel edges) proves nothing
    const double pa0 = dot(a[0], axis), pa1 = dot(a[1], axis), pa2 = dot(a[2], axis);
    const double pb0 = dot(b[0], axis), pb1 = dot(b[1], axis), pb2 = dot(b[2], axis);
    const double amin = dmin3(pa0, pa1, pa2), amax = dmax3(pa0, pa1, pa2);
    const double bmin = dmin3(pb0, pb1, pb2), bmax = dmax3(pb0, pb1, pb2);
    // Overlapping projections cannot be separated by any margin >= 0 (x + m >= x in floating
    // point): skip the square root, the common case of touching triangles, same verdict.
    if (!(amax < bmin) && !(bmax < amin)) return false;
    const double margin = tau * sqrt(len2);
    return amax + margin < bmin || bmax + margin < amin;
}

// The axes of the separating-axis test below other than a's normal and a's in-plane edge
// normals: b's in-plane edge normals and the nine edge-edge cross products (b's normal nb is
// tried by the callers, first). ea, eb: the edges as triangles_separated forms them.
CADMATE_HD bool separated_on_b_and_shared_axes(const V3 a[3], const V3 b[3], double tau, V3 nb, const V3 ea[3],
                                               const V3 eb[3]) {
    for (int j = 0; j < 3; ++j)
        if (separates(cross(nb, eb[j]), a, b, tau)) return true;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (separates(cross(ea[i], eb[j]), a, b, tau)) return true;
    return false;
}

// Separating-axis test: true only when the triangles are provably disjoint (some axis among
// both face normals, the nine edge-edge cross products and the six in-plane edge normals
// leaves a gap wider than tau times its length). Touching, coplanar-overlapping and
// intersecting triangles give false.
CADMATE_HD bool triangles_separated(const V3 a[3], const V3 b[3], double tau) {
    const V3 ea[3] = {a[1] - a[0], a[2] - a[1], a[0] - a[2]};
    const V3 eb[3] = {b[1] - b[0], b[2] - b[1], b[0] - b[2]};
    const V3 na = cross(ea[0], -ea[2]), nb = cross(eb[0], -eb[2]);
    // Face normals first: they decide most pairs that are not in contact. Then the in-plane
    // edge normals, which separate the coplanar neighbours of flush faces (the bulk of the
    // pairs at contact poses, where all nine edge-edge axes are parallel to the common normal
    // and prove nothing), then the edge-edge axes. Any axis that separates is a proof, so the
    // order changes only the speed, never the verdict.
    if (separates(na, a, b, tau) || separates(nb, a, b, tau)) return true;
    for (int i = 0; i < 3; ++i)
        if (separates(cross(na, ea[i]), a, b, tau)) return true;
    return separated_on_b_and_shared_axes(a, b, tau, nb, ea, eb);
}

// Separating-axis test of segment p0-p1 against triangle b: true only when they are
// provably disjoint. The axes: b's normal, b's in-plane edge normals, the segment's normal
// within b's plane (the coplanar case) and the three segment-edge cross products.
CADMATE_HD bool segment_triangle_separated(V3 p0, V3 p1, const V3 b[3], double tau) {
    const V3 s[3] = {p0, p1, p1};
    const V3 d = p1 - p0;
    const V3 eb[3] = {b[1] - b[0], b[2] - b[1], b[0] - b[2]};
    const V3 nb = cross(eb[0], -eb[2]);
    if (separates(nb, s, b, tau) || separates(cross(nb, d), s, b, tau)) return true;
    for (int j = 0; j < 3; ++j)
        if (separates(cross(nb, eb[j]), s, b, tau) || separates(cross(d, eb[j]), s, b, tau)) return true;
    return false;
}

// Exact distance between segments p0-p1 and q0-q1 (Ericson 5.1.9).
CADMATE_HD double segment_distance(V3 p0, V3 p1, V3 q0, V3 q1) {
    const V3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = norm2(d1), e = norm2(d2), f = dot(d2, r);
    double s = 0, t = 0;
    if (a <= 1e-300 && e <= 1e-300) return norm(r);
    if (a <= 1e-300) {
        t = dclamp(f / e, 0.0, 1.0);
    } else {
        const double c = dot(d1, r);
        if (e <= 1e-300) {
            s = dclamp(-c / a, 0.0, 1.0);
        } else {
            const double b = dot(d1, d2), denom = a * e - b * b;
            s = denom > 0 ? dclamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = dclamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = dclamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return norm((p0 + d1 * s) - (q0 + d2 * t));
}

// Distance between two disjoint triangles: the least vertex-triangle or edge-edge distance.
CADMATE_HD double disjoint_triangle_distance(const V3 a[3], const V3 b[3]) {
    double best = 1e300;
    for (int k = 0; k < 3; ++k) {
        best = dmin(best, point_triangle_distance(a[k], b[0], b[1], b[2]));
        best = dmin(best, point_triangle_distance(b[k], a[0], a[1], a[2]));
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) best = dmin(best, segment_distance(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
    return best;
}

// One query triangle of the touched-triangle queries below, with what depends on it alone:
// its box (grown by tau) and four of the separating-axis test's axes, its normal and its three
// in-plane edge normals (the same vectors as triangles_separated's), with its projections. A
// node whose box lies beyond one of those axes by twice the test's margin holds only triangles
// the test separates (a box corner's projection bounds each vertex's; rounding is ~1e-15 of
// the coordinates against a margin of tau), so it is skipped with the same answer; each
// triangle is tried on the four axes before the whole test. Long thin triangles (a cylinder's
// sides) have boxes that overlap much of the other part: these prune most of it.
struct QueryTriangle {
    V3 t[3];
    V3 ea[3];  // edges as triangles_separated forms them
    V3 lo, hi;
    V3 axis[4];
    double amin[4], amax[4];
    double sep_margin[4];  // separates()'s margin on each axis: tau * |axis| (a node's: twice it)
    double margin_abs;     // tau: the test's margin along a unit axis
    bool usable[4];

    CADMATE_HD void set(V3 a, V3 b, V3 c, double tau) {
        t[0] = a, t[1] = b, t[2] = c;
        margin_abs = tau;
        const V3 lo0 = vmin(vmin(a, b), c), hi0 = vmax(vmax(a, b), c);
        lo = v3(lo0.x - tau, lo0.y - tau, lo0.z - tau);
        hi = v3(hi0.x + tau, hi0.y + tau, hi0.z + tau);
        ea[0] = b - a, ea[1] = c - b, ea[2] = a - c;
        const V3 na = cross(ea[0], -ea[2]);
        axis[0] = na;
        for (int i = 0; i < 3; ++i) axis[1 + i] = cross(na, ea[i]);
        for (int i = 0; i < 4; ++i) {
            const double p0 = dot(a, axis[i]), p1 = dot(b, axis[i]), p2 = dot(c, axis[i]);
            amin[i] = dmin3(p0, p1, p2);
            amax[i] = dmax3(p0, p1, p2);
            const double len2 = norm2(axis[i]);
            usable[i] = len2 > 1e-30;
            sep_margin[i] = tau * sqrt(len2);
        }
    }
    // separates(axis[j], t, s, tau), with this triangle's projections and the margin
    // precomputed (the same expressions, so the same bits).
    CADMATE_HD bool separates_on_own_axis(int j, const V3 s[3]) const {
        if (!usable[j]) return false;
        const double pb0 = dot(s[0], axis[j]), pb1 = dot(s[1], axis[j]), pb2 = dot(s[2], axis[j]);
        const double bmin = dmin3(pb0, pb1, pb2), bmax = dmax3(pb0, pb1, pb2);
        if (!(amax[j] < bmin) && !(bmax < amin[j])) return false;
        return amax[j] + sep_margin[j] < bmin || bmax + sep_margin[j] < amin[j];
    }

    // false: no triangle under node n can touch this one. `slab`: the node's (or nullptr).
    CADMATE_HD bool may_touch(const BvhNode& n, const NodeSlab* slab) const {
        for (int k = 0; k < 3; ++k)
            if (n.lo[k] > hi[k] || n.hi[k] < lo[k]) return false;
        // The node's own slab: this triangle wholly beyond it by twice the margin is disjoint
        // from every triangle under the node (a plane separates them), which is what the
        // separating-axis test proves too; it stands in for the test on a curved wall, where
        // the node's box and this triangle's four axes overlap the wall's faces.
        if (slab && !is_zero(slab->axis) && slab_beyond(*slab, t[0], t[1], t[2], 2.0 * margin_abs)) return false;
        const V3 centre = v3(0.5 * (n.lo[0] + n.hi[0]), 0.5 * (n.lo[1] + n.hi[1]), 0.5 * (n.lo[2] + n.hi[2]));
        const V3 half = v3(0.5 * (n.hi[0] - n.lo[0]), 0.5 * (n.hi[1] - n.lo[1]), 0.5 * (n.hi[2] - n.lo[2]));
        for (int i = 0; i < 4; ++i) {
            if (!usable[i]) continue;
            const double pc = dot(centre, axis[i]);
            const double r = half.x * fabs(axis[i].x) + half.y * fabs(axis[i].y) + half.z * fabs(axis[i].z);
            const double margin = 2.0 * sep_margin[i];
            if (pc - r > amax[i] + margin || pc + r < amin[i] - margin) return false;
        }
        return true;
    }
    // triangles_separated(t, s, tau) is false: s is not provably disjoint from this one. The
    // same axes, this triangle's four (precomputed) first, then the rest once.
    CADMATE_HD bool touches(const V3 s[3], double tau) const {
        for (int j = 0; j < 4; ++j)
            if (separates_on_own_axis(j, s)) return false;
        const V3 eb[3] = {s[1] - s[0], s[2] - s[1], s[0] - s[2]};
        const V3 nb = cross(eb[0], -eb[2]);
        if (separates(nb, t, s, tau)) return false;
        return !separated_on_b_and_shared_axes(t, s, tau, nb, ea, eb);
    }
};

// Calls on_touch(i) for every triangle i of g not provably disjoint from (a, b, c), in BVH
// order, except those skip(i) names (dropped before the axis test, so skipping costs
// nothing); false as soon as on_touch returns false.
template <class Skip, class OnTouch>
CADMATE_HD bool visit_triangles_touching(const GeomView& g, V3 a, V3 b, V3 c, double tau, Skip&& skip,
                                         OnTouch&& on_touch) {
    QueryTriangle q;
    q.set(a, b, c, tau);
    return visit_bvh(
        g, [&](uint32_t ni, const BvhNode& n) { return q.may_touch(n, g.slabs ? &g.slabs[ni] : nullptr); },
        [&](uint32_t i) {
            if (skip(i)) return true;
            const V3 s[3] = {vert(g, i, 0), vert(g, i, 1), vert(g, i, 2)};
            if (!q.touches(s, tau)) return true;
            return on_touch(i);
        });
}

// Writes to out every triangle of g not provably disjoint from (a, b, c); false once more
// than max_count would be listed (out holds at least max_count entries). On a mesh of
// integer winding number (every edge walked equally often each way) an empty list means the winding number is the same at every point of (a, b, c).
CADMATE_HD bool triangles_touching(const GeomView& g, V3 a, V3 b, V3 c, double tau, uint32_t* out, uint32_t* count,
                                   uint32_t max_count) {
    return visit_triangles_touching(
        g, a, b, c, tau, [](uint32_t) { return false; },
        [&](uint32_t i) {
            if (*count >= max_count) return false;
            out[(*count)++] = i;
            return true;
        });
}

// Distance from triangle (a, b, c) to g's surface, capped at `cap`; 0 when some triangle of
// g is not provably disjoint from it.
CADMATE_HD double surface_distance_to_triangle(const GeomView& g, V3 a, V3 b, V3 c, double cap, double tau) {
    const V3 t[3] = {a, b, c};
    const V3 lo = vmin(vmin(a, b), c), hi = vmax(vmax(a, b), c);
    double best = cap;
    auto box_gap_sq = [&](V3 l, V3 h) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
            const double e = dmax3(0.0, l[k] - hi[k], lo[k] - h[k]);
            d2 += e * e;
        }
        return d2;
    };
    const double margin = 2.0 * tau;  // the slab's gap is a plane's, proven with rounding to spare
    visit_bvh(
        g,
        [&](uint32_t ni, const BvhNode& n) {
            if (box_gap_sq(v3(n.lo[0], n.lo[1], n.lo[2]), v3(n.hi[0], n.hi[1], n.hi[2])) >= best * best) return false;
            // Every triangle under a node wholly beyond its slab is at least the gap away.
            if (g.slabs && !is_zero(g.slabs[ni].axis) && slab_beyond(g.slabs[ni], a, b, c, best + margin)) return false;
            return true;
        },
        [&](uint32_t i) {
            const V3 s[3] = {vert(g, i, 0), vert(g, i, 1), vert(g, i, 2)};
            if (box_gap_sq(vmin(vmin(s[0], s[1]), s[2]), vmax(vmax(s[0], s[1]), s[2])) >= best * best) return true;
            if (!triangles_separated(t, s, tau)) {
                best = 0;
                return false;
            }
            best = dmin(best, disjoint_triangle_distance(t, s));
            return true;
        });
    return best;
}

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983):
// 2 atan2(num, den) of these two.
CADMATE_HD void solid_angle_terms(V3 a, V3 b, V3 c, double* num, double* den) {
    const double la = norm(a), lb = norm(b), lc = norm(c);
    *num = dot(a, cross(b, c));
    *den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
}
CADMATE_HD double solid_angle(V3 a, V3 b, V3 c) {
    double num, den;
    solid_angle_terms(a, b, c, &num, &den);
    return 2.0 * atan2(num, den);
}

// A sum of angles atan2(y, x) with one atan2 in all instead of one a term: the terms
// multiplied as complex numbers x + iy (the product's argument is the sum modulo 2 pi) and
// the turns counted (a term turns the product by at most a half turn, so a whole turn shows
// as the product crossing the negative real axis). The sum is atan2's term by term, signed
// zeros included (y = -0 with x < 0 is -pi: for a solid angle, a point on the triangle);
// the product's own angle is taken in (-pi, pi], its negative real axis at +pi. Why: the
// winding number's atan2 per triangle was ~30% of scoring the real set (glibc also saves
// and restores the rounding mode in each call).
struct AngleSum {
    double re = 1, im = 0;  // the product, rescaled to keep its exponent in range
    int turns = 0;
    CADMATE_HD void add(double x, double y) {
        double mag = dmax(fabs(x), fabs(y));
        if (!(mag > 0)) return;  // atan2(0, 0) = 0
        if (mag < 1e-150 || mag > 1e150) {
            x /= mag;
            y /= mag;
        }
        const double r = re * x - im * y, i = re * y + im * x;
        const bool up = !(im < 0);  // argument in [0, pi]
        if (y == 0) {
            // x > 0: no turn. x < 0: +pi passes the axis unless the product was at angle 0;
            // -pi passes it from below, or from angle 0 (to -pi, taken as +pi).
            const bool at_zero = im == 0 && re > 0;
            if (x < 0 && !signbit(y) && up && !at_zero) ++turns;
            if (x < 0 && signbit(y) && (!up || at_zero)) --turns;
        } else if (y > 0) {
            if (up && i < 0) ++turns;
        } else if (!up && !(i < 0)) {
            --turns;
        }
        re = r;
        im = i;
        mag = fabs(re) + fabs(im);
        if (mag > 1e100 || mag < 1e-100) {
            re /= mag;
            im /= mag;
        }
    }
    CADMATE_HD double value() const { return atan2(im == 0 ? 0.0 : im, re) + 2.0 * kPi * turns; }
};

// Generalised winding number at x; a node whose centroid is farther than beta * radius
// uses its dipole term. The exact near terms' half solid angles sum in an AngleSum.
CADMATE_HD double winding_number(const GeomView& g, V3 x, double beta = 2.0) {
    if (g.num_tri == 0) return 0.0;
    double dipoles = 0;
    AngleSum half_angles;
    visit_bvh(
        g,
        [&](uint32_t ni, const BvhNode&) {
            const Moment& m = g.moments[ni];
            const V3 r = m.centroid - x;
            const double dist = norm(r);
            if (dist > beta * m.radius && m.radius > 0) {
                // Dipole far field: the node's triangles seen from far act as one area-weighted normal.
                dipoles += dot(m.normal_area, r) / (dist * dist * dist);
                return false;
            }
            return true;
        },
        [&](uint32_t t) {
            double num, den;
            solid_angle_terms(vert(g, t, 0) - x, vert(g, t, 1) - x, vert(g, t, 2) - x, &num, &den);
            half_angles.add(den, num);
            return true;
        });
    return (2.0 * half_angles.value() + dipoles) / (4.0 * kPi);
}

// Off the surface, the winding number's gradient is the Biot-Savart field of the surface's
// boundary chain (the unbalanced edges, GeomView::boundary): |grad w(x)| <= sum over edges of
// |m| * integral of dl / |x - l|^2 / (4 pi) <= sum of weight / dist(x, edge)^2. Every point of
// the ball (c, rho) is at least dist(c, edge) - rho from an edge, so this returns an upper
// bound of |grad w| over the ball: 0 on a surface of integer winding number, 1e300 when the
// ball reaches a boundary edge.
// A cluster of edges (centre q, radius r) seen from R = |c - q| - rho > 2 r takes its far
// field instead: with f(l) = (x - l) / |x - l|^3, whose derivative in l has norm 2 / |x - l|^3,
// f(l) = f(q) + (f(l) - f(q)), |f(l) - f(q)| <= 2 r / (R - r)^3, so the cluster's field is at most
// (|J| / R^2 + 2 S r / (R - r)^3) / (4 pi), J = sum of m (b - a), S = sum of |m| len. Where the
// edges come in opposite pairs (a crack's two rims) J is near 0 and the bound falls as 1/R^3,
// not 1/R^2: the magnitudes' sum alone ignores that the two rims' fields cancel.
CADMATE_HD double distance_to_edge(const BoundaryEdge& e, V3 c) {
    const V3 ab = e.b - e.a;
    const double len2 = norm2(ab);
    const double s = len2 > 0 ? dclamp(dot(c - e.a, ab) / len2, 0.0, 1.0) : 0.0;
    return norm(c - (e.a + s * ab));
}
CADMATE_HD double boundary_edge_bound(const BoundaryEdge& e, V3 c, double rho) {
    const double r = distance_to_edge(e, c) - rho;
    if (!(r > 0)) return 1e300;
    return e.weight / (r * r);
}
// Sum over the boundary chain of near(edge), a run of edges taking far(cluster, &value)
// instead where that applies; 1e300 as soon as one edge's term is (the ball reaches it).
// Without clusters (a guard: views with boundary edges always have them), every edge's term.
template <class Near, class Far>
CADMATE_HD double boundary_sum(const GeomView& g, Near near, Far far) {
    double sum = 0;
    const uint32_t runs = g.clusters ? g.num_clusters : 1u;
    for (uint32_t k = 0; k < runs; ++k) {
        uint32_t first = 0, count = g.num_boundary;
        if (g.clusters) {
            const BoundaryCluster& cl = g.clusters[k];
            double f = 0;
            if (far(cl, &f)) {
                sum += f;
                continue;
            }
            first = cl.first, count = cl.count;
        }
        for (uint32_t i = first; i < first + count; ++i) {
            const double t = near(g.boundary[i]);
            if (t >= 1e300) return 1e300;
            sum += t;
        }
    }
    return sum;
}

CADMATE_HD double winding_gradient_bound(const GeomView& g, V3 c, double rho) {
    return boundary_sum(
        g, [&](const BoundaryEdge& e) { return boundary_edge_bound(e, c, rho); },
        [&](const BoundaryCluster& cl, double* f) {
            const double R = norm(c - cl.centre) - rho;
            if (!(R > 2 * cl.radius)) return false;
            const double far = R - cl.radius;
            *f = cl.net / (R * R) + 2 * cl.weight * cl.radius / (far * far * far);
            return true;
        });
}

// The same bound integrated along the segments from c: every point of the ball (c, rho) that a
// straight segment from c reaches without crossing the surface has a winding number within
// rho * winding_change_bound(g, c, rho) of w(c). Along the segment the gradient at distance t
// from c is at most the bound over the ball of radius t, and integral_0^rho dt / (r - t)^2 =
// rho / (r (r - rho)) against rho / (r - rho)^2 for the bound over the whole ball: tighter by
// (r - rho) / r. (For balls reached from elsewhere, winding_gradient_bound.)
CADMATE_HD double boundary_edge_change(const BoundaryEdge& e, V3 c, double rho) {
    const double r = distance_to_edge(e, c);
    if (!(r - rho > 0)) return 1e300;
    return e.weight / (r * (r - rho));
}
CADMATE_HD double winding_change_bound(const GeomView& g, V3 c, double rho) {
    return boundary_sum(
        g, [&](const BoundaryEdge& e) { return boundary_edge_change(e, c, rho); },
        [&](const BoundaryCluster& cl, double* f) {
            const double R0 = norm(c - cl.centre);
            if (!(R0 - rho > 2 * cl.radius && rho > 0)) return false;
            // The far field above integrated over t in [0, rho], per unit of rho.
            const double a = R0 - cl.radius, b = R0 - rho - cl.radius;
            *f = (cl.net * (1 / (R0 - rho) - 1 / R0) + cl.weight * cl.radius * (1 / (b * b) - 1 / (a * a))) / rho;
            return true;
        });
}

// Slack for the hierarchical winding number's error against the exact one where the gradient
// bound is used: its largest error on 24,000 points near the four open real parts' surfaces
// (offsets 1e-5 to 1e-1 along the normal; bench/winding_number_error) was 0.080.
constexpr double kWindingSlack = 0.15;
// The exact winding number's rounding error (double sums of float vertices' solid angles).
constexpr double kExactWindingSlack = 1e-9;

// The exact generalised winding number at x: every triangle's solid angle, no dipoles. O(n):
// only for the points of a surface with a boundary whose hierarchical value is too near 0.5
// to give their side.
CADMATE_HD double exact_winding_number(const GeomView& g, V3 x) {
    AngleSum half_angles;
    for (uint32_t t = 0; t < g.num_tri; ++t) {
        double num, den;
        solid_angle_terms(vert(g, t, 0) - x, vert(g, t, 1) - x, vert(g, t, 2) - x, &num, &den);
        half_angles.add(den, num);
    }
    return 2.0 * half_angles.value() / (4.0 * kPi);
}

// A winding number and the error it may carry.
struct Winding {
    double w = 0;
    double err = kWindingSlack;
    CADMATE_HD bool inside() const { return w >= 0.5; }
    CADMATE_HD bool exact() const { return err < kWindingSlack; }
};

// The exact winding number at x in O(log n + boundary) instead of O(n): the cone from
// g.cap_apex over the boundary chain (a triangle (apex, b, a), mult times, for each boundary
// edge a -> b) closes the surface into a 2-cycle, whose winding number w + w_cap is an integer
// off both surfaces; the hierarchical w's error (at most 0.080 on 24,000 points near the open
// real parts, bench/winding_number_error) is far below the 0.5 that rounding tolerates, so
// round(w_hierarchical + w_cap) - w_cap is w (tests/test_winding_gradient.cpp checks it
// against the every-triangle sum). The cap's own solid angles are exact. w: the hierarchical
// winding number at x, when already known.
CADMATE_HD double capped_winding_number(const GeomView& g, V3 x, double w) {
    AngleSum cap;
    for (uint32_t i = 0; i < g.num_boundary; ++i) {
        const BoundaryEdge& e = g.boundary[i];
        double num, den;
        solid_angle_terms(g.cap_apex - x, e.b - x, e.a - x, &num, &den);
        for (double k = 0; k < e.mult; k += 1) cap.add(den, num);
    }
    const double w_cap = 2.0 * cap.value() / (4.0 * kPi);
    return round(w + w_cap) - w_cap;
}
CADMATE_HD double capped_winding_number(const GeomView& g, V3 x) { return capped_winding_number(g, x, winding_number(g, x)); }
// The exact value as a Winding (w_hierarchical: the hierarchical one at x, when known).
CADMATE_HD Winding exact_winding(const GeomView& g, V3 x, double w_hierarchical) {
    return {g.num_boundary ? capped_winding_number(g, x, w_hierarchical) : exact_winding_number(g, x), kExactWindingSlack};
}

// The winding number at x that inside-ness (>= 0.5) is read from: the hierarchical one, or
// the exact one where g's is not an integer off the surface and the hierarchical value lies
// within its error of 0.5 (near the 0.5 level set spanning a hole, whose side must not hang on
// the approximation). On a surface of integer winding number the value off the surface is 0,
// 1, ... and the hierarchical one always suffices.
CADMATE_HD Winding resolved_winding(const GeomView& g, V3 x) {
    const double w = winding_number(g, x);
    if (g.integer_winding || fabs(w - 0.5) >= kWindingSlack) return {w, kWindingSlack};
    return exact_winding(g, x, w);
}

// Every point of the ball (c, rho) that a path in the ball joins to c without crossing g's
// surface has a winding number below 0.5 (is outside g), given w, the winding number at c,
// below 0.5 - its error by more than the ball's gradient bound allows to change.
// grad: winding_gradient_bound over a ball holding (c, rho).
CADMATE_HD bool off_surface_ball_outside(Winding w, double rho, double grad) {
    return w.w + rho * grad < 0.5 - w.err;
}
CADMATE_HD bool off_surface_ball_outside(double w, double rho, double grad) {
    return off_surface_ball_outside(Winding{w, kWindingSlack}, rho, grad);
}
// The same for inside: every such point has a winding number >= 0.5.
CADMATE_HD bool off_surface_ball_inside(Winding w, double rho, double grad) {
    return w.w - rho * grad >= 0.5 + w.err;
}

// Which side of g the ball (c, rho) lies on, where it does not reach g's surface (d, the
// distance from c to the surface, > rho), so every point of it is joined to c by the ball's
// radius: -1 outside, +1 inside, 0 not proven (the gradient bound lets the winding number
// cross 0.5 in the ball). On a surface of integer winding number the side is c's (`w`
// is not read). The boundary edges lie on the surface, so every one is at least d from c:
// the total weight over (d - rho)^2 bounds the gradient at once; the sum over the edges only
// when that does not decide (the verdict is the sum's either way).
CADMATE_HD int off_surface_ball_side(const GeomView& g, Winding w, V3 c, double rho, double d) {
    if (g.integer_winding) return w.inside() ? 1 : -1;
    const double r = d - rho;
    if (!(r > 0)) return 0;
    const double quick = g.boundary_weight / (r * r);
    if (off_surface_ball_outside(w, rho, quick)) return -1;
    if (off_surface_ball_inside(w, rho, quick)) return 1;
    if (fabs(w.w - 0.5) <= w.err) return 0;  // the sum is no help at the level set
    const double grad = winding_change_bound(g, c, rho);
    if (off_surface_ball_outside(w, rho, grad)) return -1;
    if (off_surface_ball_inside(w, rho, grad)) return 1;
    return 0;
}

// Inside-ness of SPEC 5 (winding number >= 0.5) with the closest point already known
// (hit = closest_point(g, x) without a cap). On closed, consistently oriented meshes the
// winding number is 0 or 1 off the surface and equals the side given by the angle-weighted
// pseudo-normal of the closest feature (Baerentzen & Aanaes 2005).
CADMATE_HD bool inside_given_closest(const GeomView& g, V3 x, const Hit& hit) {
    if (g.closed && hit.tri != UINT32_MAX && hit.dist > 1e-9) {
        // Snap the feature: a closest point numerically at a vertex (or on an edge) must use
        // that vertex's (edge's) pseudo-normal, or the sign can flip at saddle vertices.
        const Tri3& tr = g.tri[hit.tri];
        const double snap = 1e-9 * (1.0 + hit.dist);
        int feature = hit.feature;
        for (int k = 0; k < 3; ++k)
            if (norm(hit.point - g.v[tr.i[k]]) <= snap) feature = 1 + k;
        if (feature == 0) {
            for (int k = 0; k < 3; ++k) {
                const V3 a = g.v[tr.i[k]], b = g.v[tr.i[(k + 1) % 3]];
                const V3 e = b - a;
                const double len2 = norm2(e);
                if (len2 > 0 && norm((hit.point - a) - e * (dot(hit.point - a, e) / len2)) <= snap) feature = 4 + k;
            }
        }
        V3 n;
        bool reliable;
        if (feature == 0) {
            n = g.normal[hit.tri];
            reliable = g.edge_reliable[3 * size_t(hit.tri)] && g.edge_reliable[3 * size_t(hit.tri) + 1];
        } else if (feature <= 3) {
            n = g.vertex_normal[tr.i[feature - 1]];
            reliable = g.vertex_reliable[tr.i[feature - 1]];
        } else {
            n = g.edge_normal[3 * size_t(hit.tri) + size_t(feature - 4)];
            reliable = g.edge_reliable[3 * size_t(hit.tri) + size_t(feature - 4)];
        }
        if (!reliable) return resolved_winding(g, x).inside();
        const V3 dir = x - hit.point;
        const double cosine = dot(dir, n) / (norm(dir) * dmax(norm(n), 1e-300));
        // Trust the sign only when it is clear; grazing cases go to the winding number.
        if (fabs(cosine) > 1e-3) return cosine < 0;
    }
    return resolved_winding(g, x).inside();
}

CADMATE_HD bool inside(const GeomView& g, V3 x) {
    if (g.closed) return inside_given_closest(g, x, closest_point(g, x));
    return resolved_winding(g, x).inside();
}

// Inside-ness of a patch moved by v (its points pts[0..np) before the move) that is
// connected and meets no triangle of g: all of it lies on one side of g's surface, so any of
// its points decides. The one taken is the moved point nearest a triangle of g known to be
// near (the hint), and its closest-point query is capped at that distance: the closest point
// is within the cap, so the capped query finds it and prunes from the start (a patch's centre
// can be far from g when the patch is long: a cylinder's side faces).
CADMATE_HD bool moved_patch_inside(const GeomView& g, const V3* pts, int np, V3 v, uint32_t hint) {
    if (!g.closed || hint == UINT32_MAX) return inside(g, pts[0] + v);
    V3 x = pts[0] + v;
    double cap = 1e300;
    for (int k = 0; k < np; ++k) {
        const V3 p = pts[k] + v;
        const double d = point_triangle_distance(p, vert(g, hint, 0), vert(g, hint, 1), vert(g, hint, 2));
        if (d < cap) cap = d, x = p;
    }
    Hit hit = closest_point(g, x, cap * (1.0 + 1e-9) + 1e-300);
    if (hit.tri == UINT32_MAX) hit = closest_point(g, x);
    return inside_given_closest(g, x, hit);
}

// The common way out of touched triangles: the normalised sum of normal(0..count), when every
// one of them leans along it (n . n_i > 0.05; else a crease, no common direction).
template <class Normal>
CADMATE_HD bool lean_direction(uint32_t count, Normal&& normal, V3* dir) {
    V3 n{0, 0, 0};
    for (uint32_t i = 0; i < count; ++i) n += normal(i);
    if (!(norm(n) > 1e-9)) return false;
    n = normalized(n);
    for (uint32_t i = 0; i < count; ++i)
        if (dot(normal(i), n) <= 0.05) return false;
    *dir = n;
    return true;
}

// Splits triangles tris[0..count) of g (count <= 32) into groups connected through shared
// vertices: groups[0..return) are bit masks, the lowest-index remaining triangle's group
// first. A moved group that meets no triangle of another surface is connected, so one of its
// points decides its side.
CADMATE_HD int connected_groups(const GeomView& g, const uint32_t* tris, uint32_t count, uint32_t* groups) {
    uint32_t left = count >= 32 ? 0xffffffffu : (1u << count) - 1;
    int n = 0;
    while (left) {
        uint32_t group = left & (~left + 1);
        for (bool grew = true; grew;) {
            grew = false;
            for (uint32_t i = 0; i < count; ++i) {
                if (!(left >> i & 1) || (group >> i & 1)) continue;
                for (uint32_t j = 0; j < count && !(group >> i & 1); ++j) {
                    if (!(group >> j & 1)) continue;
                    for (int a = 0; a < 3; ++a)
                        for (int b = 0; b < 3; ++b)
                            if (g.tri[tris[i]].i[a] == g.tri[tris[j]].i[b]) group |= 1u << i;
                }
                grew = grew || (group >> i & 1);
            }
        }
        groups[n++] = group;
        left &= ~group;
    }
    return n;
}

}  // namespace cadmate::hd
