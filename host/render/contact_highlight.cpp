// Per-triangle samples (corners, edge midpoints, centroid) tested against the other part.
#include "render/contact_highlight.hpp"

#include <algorithm>
#include <array>

#include "core/rng.hpp"
#include "sweep/surface_queries.hpp"

namespace cadmate {
namespace {

// `X` in its own frame, `Y` the other part; `rel` maps X-local points into Y-local ones.
// mode 0: sample deeper than `limit` inside Y; mode 1: sample within `limit` of Y's surface.
std::vector<uint8_t> mark(const PartGeometry& X, const PartGeometry& Y, const RigidTransform& rel, double limit, int mode,
                          bool& any) {
    std::vector<uint8_t> out(X.tri.size(), 0);
    Aabb reach = Y.box;
    reach.lo.array() -= limit;
    reach.hi.array() += limit;
    // Only triangles small against the part: painting a large face red would claim the
    // whole face collides (the surface points mark the spot on coarse meshes).
    const double max_edge = 0.25 * X.radius;
    for (size_t t = 0; t < X.tri.size(); ++t) {
        const Vec3 a = rel.apply(X.v[X.tri[t][0]]), b = rel.apply(X.v[X.tri[t][1]]), c = rel.apply(X.v[X.tri[t][2]]);
        if (std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()}) > max_edge) continue;
        const std::array<Vec3, 7> pts = {a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), (a + b + c) / 3.0};
        for (const Vec3& p : pts) {
            if ((p.array() < reach.lo.array()).any() || (p.array() > reach.hi.array()).any()) continue;
            const bool hit = mode == 0 ? depth_inside(Y, p) > limit : closest_point(Y, p, limit).dist <= limit;
            if (hit) {
                out[t] = 1;
                any = true;
                break;
            }
        }
    }
    return out;
}

RigidTransform relative(const RigidTransform& from, const RigidTransform& to) {
    // to^-1 * from: a point of `from`'s frame in `to`'s frame.
    RigidTransform r;
    r.R = to.R.transpose() * from.R;
    r.t = to.R.transpose() * (from.t - to.t);
    return r;
}

// Area-uniform samples of X's surface (X-local) that lie deeper than `limit` inside Y,
// returned in world coordinates (TX maps X-local to world).
void inside_points(const PartGeometry& X, const RigidTransform& TX, const PartGeometry& Y, const RigidTransform& rel,
                   double limit, int count, std::vector<Vec3>& out) {
    std::vector<double> cdf;
    double total = 0;
    for (const auto& t : X.tri) {
        total += 0.5 * (X.v[t[1]] - X.v[t[0]]).cross(X.v[t[2]] - X.v[t[0]]).norm();
        cdf.push_back(total);
    }
    if (!(total > 0)) return;
    Rng rng(0xC0117AC7ull);
    Aabb reach = Y.box;
    for (int s = 0; s < count; ++s) {
        const size_t k = std::min(size_t(std::upper_bound(cdf.begin(), cdf.end(), rng.unit() * total) - cdf.begin()),
                                  cdf.size() - 1);
        double a = rng.unit(), b = rng.unit();
        if (a + b > 1) a = 1 - a, b = 1 - b;
        const auto& t = X.tri[k];
        const Vec3 p = X.v[t[0]] + a * (X.v[t[1]] - X.v[t[0]]) + b * (X.v[t[2]] - X.v[t[0]]);
        const Vec3 q = rel.apply(p);
        if ((q.array() < reach.lo.array()).any() || (q.array() > reach.hi.array()).any()) continue;
        if (depth_inside(Y, q) > limit) out.push_back(TX.apply(p));
    }
}

}  // namespace

ContactMasks contact_masks(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B,
                           const RigidTransform& TB, double eps, int samples) {
    ContactMasks m;
    bool any = false;
    m.a = mark(A, B, relative(TA, TB), 0.5 * eps, 0, any);
    m.b = mark(B, A, relative(TB, TA), 0.5 * eps, 0, any);
    inside_points(A, TA, B, relative(TA, TB), 0.5 * eps, samples, m.points);
    inside_points(B, TB, A, relative(TB, TA), 0.5 * eps, samples, m.points);
    if (!any && m.points.empty()) {
        m.fallback = true;
        m.a = mark(A, B, relative(TA, TB), 2.0 * eps, 1, any);
    }
    return m;
}

}  // namespace cadmate
