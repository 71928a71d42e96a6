#include "sweep/surface_queries.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sweep/bvh_visit.hpp"
#include "sweep/triangle_pair.hpp"

namespace cadmate {
namespace {

inline double box_distance_sq(const BvhNode& n, const Vec3& x) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
        const double lo = n.lo[k], hi = n.hi[k];
        const double e = x[k] < lo ? lo - x[k] : (x[k] > hi ? x[k] - hi : 0.0);
        d2 += e * e;
    }
    return d2;
}

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983).
inline double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    return 2.0 * std::atan2(num, den);
}

}  // namespace

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* closest, int* feature) {
    int f = 0;
    // Ericson, Real-Time Collision Detection, 5.1.5: Voronoi regions of the triangle.
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    Vec3 q;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) {
        q = a;
        f = 1;
    } else {
        const Vec3 bp = p - b;
        const double d3 = ab.dot(bp), d4 = ac.dot(bp);
        if (d3 >= 0 && d4 <= d3) {
            q = b;
            f = 2;
        } else {
            const double vc = d1 * d4 - d3 * d2;
            if (vc <= 0 && d1 >= 0 && d3 <= 0) {
                q = a + (d1 / (d1 - d3)) * ab;
                f = 4;
            } else {
                const Vec3 cp = p - c;
                const double d5 = ab.dot(cp), d6 = ac.dot(cp);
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
                            if (!(std::abs(denom) > 0)) {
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
    return (p - q).norm();
}

ClosestHit closest_point(const PartGeometry& g, const Vec3& x, double max_dist) {
    ClosestHit best;
    if (g.tri.empty()) return best;
    double best_d2 = max_dist >= 1e150 ? 1e300 : max_dist * max_dist;
    // Nearest-first: push the farther child first so the nearer one pops next.
    uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const BvhNode& n = g.bvh.nodes[stack[--sp]];
        if (box_distance_sq(n, x) > best_d2) continue;
        if (n.leaf()) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                const uint32_t t = g.bvh.prims[i];
                const auto& tr = g.tri[t];
                Vec3 q;
                int f;
                const double d = point_triangle_distance(x, g.v[tr[0]], g.v[tr[1]], g.v[tr[2]], &q, &f);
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
        const double dl = box_distance_sq(g.bvh.nodes[l], x), dr = box_distance_sq(g.bvh.nodes[r], x);
        if (sp + 2 > 128) continue;  // cannot happen with maxDepth 64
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

void triangles_within(const PartGeometry& g, const Vec3& x, double r, std::vector<uint32_t>& out) {
    if (g.tri.empty()) return;
    const double r2 = r * r;
    visit_bvh(
        g.bvh, [&](uint32_t, const BvhNode& n) { return box_distance_sq(n, x) <= r2; },
        [&](uint32_t t) {
            const auto& tr = g.tri[t];
            if (point_triangle_distance(x, g.v[tr[0]], g.v[tr[1]], g.v[tr[2]]) <= r) out.push_back(t);
            return true;
        });
}

bool triangles_touching(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double tau,
                        std::vector<uint32_t>& out, size_t max_count) {
    const Vec3 t[3] = {a, b, c};
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c).array() - tau, hi = a.cwiseMax(b).cwiseMax(c).array() + tau;
    return visit_bvh(
        g.bvh,
        [&](uint32_t, const BvhNode& n) {
            for (int k = 0; k < 3; ++k)
                if (n.lo[k] > hi[k] || n.hi[k] < lo[k]) return false;
            return true;
        },
        [&](uint32_t i) {
            const auto& tr = g.tri[i];
            const Vec3 s[3] = {g.v[tr[0]], g.v[tr[1]], g.v[tr[2]]};
            for (int k = 0; k < 3; ++k)  // per-triangle box first: most leaf triangles miss
                if (std::min({s[0][k], s[1][k], s[2][k]}) > hi[k] || std::max({s[0][k], s[1][k], s[2][k]}) < lo[k])
                    return true;
            if (triangles_separated(t, s, tau)) return true;
            if (out.size() >= max_count) return false;
            out.push_back(i);
            return true;
        });
}

double surface_distance_to_triangle(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double cap,
                                    double tau) {
    const Vec3 t[3] = {a, b, c};
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    double best = cap;
    auto box_gap_sq = [&](const Vec3& l, const Vec3& h) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
            const double e = std::max({0.0, l[k] - hi[k], lo[k] - h[k]});
            d2 += e * e;
        }
        return d2;
    };
    visit_bvh(
        g.bvh,
        [&](uint32_t, const BvhNode& n) {
            return box_gap_sq(Vec3(n.lo[0], n.lo[1], n.lo[2]), Vec3(n.hi[0], n.hi[1], n.hi[2])) < best * best;
        },
        [&](uint32_t i) {
            const auto& tr = g.tri[i];
            const Vec3 s[3] = {g.v[tr[0]], g.v[tr[1]], g.v[tr[2]]};
            if (box_gap_sq(s[0].cwiseMin(s[1]).cwiseMin(s[2]), s[0].cwiseMax(s[1]).cwiseMax(s[2])) >= best * best)
                return true;
            if (!triangles_separated(t, s, tau)) {
                best = 0;
                return false;
            }
            best = std::min(best, disjoint_triangle_distance(t, s));
            return true;
        });
    return best;
}

double winding_number_exact(const PartGeometry& g, const Vec3& x) {
    double w = 0;
    for (const auto& t : g.tri) w += solid_angle(g.v[t[0]] - x, g.v[t[1]] - x, g.v[t[2]] - x);
    return w / (4.0 * M_PI);
}

double winding_number(const PartGeometry& g, const Vec3& x, double beta) {
    if (g.tri.empty()) return 0.0;
    double w = 0;
    visit_bvh(
        g.bvh,
        [&](uint32_t ni, const BvhNode&) {
            const WindingMoment& m = g.moments[ni];
            const Vec3 r = m.centroid - x;
            const double dist = r.norm();
            if (dist > beta * m.radius && m.radius > 0) {
                // Dipole far field: the node's triangles seen from far act as one area-weighted normal.
                w += m.normal_area.dot(r) / (dist * dist * dist);
                return false;
            }
            return true;
        },
        [&](uint32_t t) {
            const auto& tr = g.tri[t];
            w += solid_angle(g.v[tr[0]] - x, g.v[tr[1]] - x, g.v[tr[2]] - x);
            return true;
        });
    return w / (4.0 * M_PI);
}

bool inside_given_closest(const PartGeometry& g, const Vec3& x, const ClosestHit& hit) {
    // On a closed, consistently oriented mesh the winding number is 0 or 1 off the surface and
    // equals the side given by the angle-weighted pseudo-normal of the closest feature
    // (Baerentzen & Aanaes 2005), which costs nothing once the closest point is known.
    if (g.closed && hit.tri != UINT32_MAX && hit.dist > 1e-9) {
        // Snap the feature: a closest point numerically at a vertex (or on an edge) must use
        // that vertex's (edge's) pseudo-normal, or the sign can flip at saddle vertices.
        const auto& tr = g.tri[hit.tri];
        const double snap = 1e-9 * (1.0 + hit.dist);
        int feature = hit.feature;
        for (int k = 0; k < 3; ++k)
            if ((hit.point - g.v[tr[k]]).norm() <= snap) feature = 1 + k;
        if (feature == 0) {
            for (int k = 0; k < 3; ++k) {
                const Vec3 &a = g.v[tr[k]], &b = g.v[tr[(k + 1) % 3]];
                const Vec3 e = b - a;
                const double len2 = e.squaredNorm();
                if (len2 > 0 && ((hit.point - a) - e * ((hit.point - a).dot(e) / len2)).norm() <= snap) feature = 4 + k;
            }
        }
        const Vec3* n;
        bool reliable;
        if (feature == 0) {
            n = &g.normal[hit.tri];
            reliable = g.edge_reliable[3 * size_t(hit.tri)] && g.edge_reliable[3 * size_t(hit.tri) + 1];
        } else if (feature <= 3) {
            n = &g.vertex_normal[tr[feature - 1]];
            reliable = g.vertex_reliable[tr[feature - 1]];
        } else {
            n = &g.edge_normal[3 * size_t(hit.tri) + size_t(feature - 4)];
            reliable = g.edge_reliable[3 * size_t(hit.tri) + size_t(feature - 4)];
        }
        if (!reliable) return winding_number(g, x) >= 0.5;
        const Vec3 dir = x - hit.point;
        const double cosine = dir.dot(*n) / (dir.norm() * std::max(n->norm(), 1e-300));
        // Trust the sign only when it is clear; grazing cases go to the winding number.
        if (std::abs(cosine) > 1e-3) return cosine < 0;
    }
    return winding_number(g, x) >= 0.5;
}

bool inside(const PartGeometry& g, const Vec3& x) {
    if (g.closed) return inside_given_closest(g, x, closest_point(g, x));
    return winding_number(g, x) >= 0.5;
}

double depth_inside(const PartGeometry& g, const Vec3& x) {
    const ClosestHit hit = closest_point(g, x);
    return inside_given_closest(g, x, hit) ? hit.dist : 0.0;
}

}  // namespace cadmate
