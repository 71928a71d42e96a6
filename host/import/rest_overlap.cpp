#include "import/rest_overlap.hpp"

#include <algorithm>

#include "sweep/pair_test.hpp"

namespace cadmate::import {

double RestOverlaps::max_depth() const {
    double d = 0;
    for (const auto& p : pairs) d = std::max(d, p.depth);
    return d;
}

Aabb world_box(const PartGeometry& g, const Pose& pose) {
    const RigidTransform T = pose_transform(pose);
    Aabb out;
    for (int c = 0; c < 8; ++c) {
        const Vec3 x((c & 1) ? g.box.hi.x() : g.box.lo.x(), (c & 2) ? g.box.hi.y() : g.box.lo.y(),
                     (c & 4) ? g.box.hi.z() : g.box.lo.z());
        out.extend(T.apply(x));
    }
    return out;
}

namespace {

bool boxes_within(const Aabb& x, const Aabb& y, double gap) {
    return ((x.lo.array() - gap) <= y.hi.array()).all() && ((y.lo.array() - gap) <= x.hi.array()).all();
}

PairResult test_at(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B, const RigidTransform& TB,
                   double eps) {
    return test_pair(A, TA, B, TB, sweep_tolerance(eps, 0));
}

}  // namespace

RestOverlaps rest_overlaps(const Assembly& a, const AssemblyGeometry& g, double eps, double max_eps) {
    RestOverlaps out;
    out.eps = eps;
    const size_t n = a.parts.size();
    std::vector<Aabb> box(n);
    std::vector<RigidTransform> T(n);
    for (size_t i = 0; i < n; ++i)
        if (g[i]) {
            box[i] = world_box(*g[i], a.parts[i].final_pose);
            T[i] = pose_transform(a.parts[i].final_pose);
        }
    double worst_clear = 0;
    for (size_t i = 0; i < n; ++i)
        for (size_t j = i + 1; j < n; ++j) {
            if (!g[i] || !g[j] || !boxes_within(box[i], box[j], eps)) continue;
            ++out.pairs_tested;
            const PairResult r = test_at(*g[i], T[i], *g[j], T[j], eps);
            if (!r.collide) continue;
            PairOverlap po{int(i), int(j), r.depth, 0};
            if (max_eps > 0) {
                double e = std::max(eps, r.depth) * kRaiseFactor;
                while (e <= max_eps) {
                    const PairResult q = test_at(*g[i], T[i], *g[j], T[j], e);
                    if (!q.collide) {
                        po.clear_eps = e;
                        break;
                    }
                    e = std::max(e, q.depth) * kRaiseFactor;
                }
                if (po.clear_eps > 0) worst_clear = std::max(worst_clear, po.clear_eps);
                else out.raise_failed = true;
            }
            out.pairs.push_back(po);
        }
    if (max_eps > 0 && !out.raise_failed && worst_clear > 0) {
        out.raised_eps = std::min(max_eps, kRaiseMargin * worst_clear);
    }
    return out;
}

}  // namespace cadmate::import
