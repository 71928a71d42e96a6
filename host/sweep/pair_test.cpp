#include "sweep/pair_test.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sweep/planar_region.hpp"
#include "sweep/surface_queries.hpp"

namespace cadmate {
namespace {

// Rounding margin of the separating-axis test, far below delta: coordinates are O(1-10).
constexpr double kSeparationTau = 1e-9;
// Shift of the touching-patch certificate, in units of eps: the depth bound it proves.
constexpr double kShift = 1.0;
// Clearance (in sweep steps) worth refining a separation bound for.
constexpr double kClearanceSteps = 4.0;
// Touching triangles beyond which the shift certificate is not tried (the patch is split).
constexpr size_t kMaxTouching = 16;

// One direction of P: the depth of X's surface inside Y, with X's points mapped into Y's
// frame by (R, t). Accumulates the separation of patches proven outside Y.
class SurfaceInside {
public:
    SurfaceInside(const PartGeometry& X, const PartGeometry& Y, const Mat3& R, const Vec3& t, const PairTolerance& tol)
        : X_(X), Y_(Y), R_(R), t_(t), tol_(tol) {}

    // true: some surface point of X is deeper than eps - delta inside Y (depth in `depth`).
    bool run() {
        if (X_.tri.empty() || Y_.tri.empty()) return false;
        uint32_t stack[128];
        int sp = 0;
        stack[sp++] = 0;
        while (sp > 0) {
            const BvhNode& n = X_.bvh.nodes[stack[--sp]];
            if (n.leaf()) {
                // Whole leaf first: if all its vertices lie in certified free space, so does
                // their convex hull, which holds every triangle of the leaf.
                Vec3 pts[24];
                int np = 0;
                Vec3 centre = Vec3::Zero();
                for (uint32_t i = n.first; i < n.first + n.count && np + 3 <= 24; ++i)
                    for (int k = 0; k < 3; ++k) centre += (pts[np++] = map(X_.v[X_.tri[X_.bvh.prims[i]][k]]));
                if (Y_.watertight && !separation_wanted() && n.count > 1 && np == int(3 * n.count) &&
                    leaf_outside(n, pts)) {
                    ++patches;
                    contact = true;
                    continue;
                }
                // (A watertight Y has the cheaper disjointness certificates.)
                if (!Y_.watertight && n.count > 1 && np == int(3 * n.count)) {
                    centre /= np;
                    double rho = 0;
                    for (int k = 0; k < np; ++k) rho = std::max(rho, (pts[k] - centre).norm());
                    ++patches;
                    // Only for leaves in contact: a leaf clear of Y goes to its triangles, which
                    // then record a separation for the clearance.
                    const bool touching = closest_point(Y_, centre, tol_.eps).dist <= tol_.eps;
                    if (touching && free_space(pts, np, centre, rho)) {
                        contact = true;
                        continue;
                    }
                }
                for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                    const auto& tr = X_.tri[X_.bvh.prims[i]];
                    if (triangle(map(X_.v[tr[0]]), map(X_.v[tr[1]]), map(X_.v[tr[2]]), 0)) return true;
                }
                continue;
            }
            for (uint32_t c = n.first; c < n.first + 2; ++c) {
                const BvhNode& ch = X_.bvh.nodes[c];
                const Vec3 lo(ch.lo[0], ch.lo[1], ch.lo[2]), hi(ch.hi[0], ch.hi[1], ch.hi[2]);
                const Vec3 centre = map(0.5 * (lo + hi));
                const double rho = 0.5 * (hi - lo).norm();
                const int verdict = node(centre, rho);
                if (verdict > 0) return true;
                if (verdict == 0 && sp < 128) stack[sp++] = c;
            }
        }
        return false;
    }

    double depth = 0;
    double separation = 1e300;  // min distance to Y's surface over patches proven outside Y
    bool contact = false;       // some patch was cleared by an upper bound, not by being outside
    double nearest = 1e300;     // smallest distance to Y's surface seen at a point of X's surface
    uint64_t patches = 0;

private:
    Vec3 map(const Vec3& p) const { return R_ * p + t_; }

    // A node (or, on a Y that is not watertight, a patch) far from Y's surface (d > eps) whose
    // ball still reaches it is split rather than cleared by a bound only when that can raise the
    // sweep's clearance enough to skip poses: its separation bound d - rho is below the goal.
    // The rules depend only on the pose and the tolerances, so dense and skipping sweeps, which
    // pass the same step, get the same verdicts.
    bool refine_separation(double d, double rho) const {
        if (!separation_wanted() || d <= tol_.eps || rho >= 8 * d) return false;
        return d - rho < std::min(separation_goal(), 0.5 * nearest);
    }
    // The separation matters only before any contact, and only while no point of X seen so far
    // is nearer than one step's worth of clearance (then no pose can be skipped anyway).
    bool separation_wanted() const {
        return !contact && tol_.step > 0 && nearest > tol_.step - (tol_.eps - tol_.delta);
    }
    // Separation worth proving: enough clearance for a few steps.
    double separation_goal() const { return kClearanceSteps * tol_.step - (tol_.eps - tol_.delta); }

    // Closest point of Y's surface to x. Uncapped while the separation is wanted (far patches
    // then report their true separation, which lets the sweep skip poses); after that, capped
    // at the patch's reach first, which prunes most of the search, and uncapped only when
    // nothing is that near (the far verdict needs the true distance and inside-ness).
    ClosestHit closest(const Vec3& x, double reach) const {
        if (!separation_wanted()) {
            const ClosestHit near = closest_point(Y_, x, reach);
            if (near.tri != UINT32_MAX) return near;
        }
        return closest_point(Y_, x);
    }

    // Ball test for a BVH node (its centre is not necessarily on X's surface).
    // Returns +1 collide, -1 decided clear, 0 descend.
    int node(const Vec3& c, double rho) {
        ++patches;
        const double reach = rho + tol_.eps + tol_.delta;
        const ClosestHit hit = closest(c, reach);
        if (hit.dist > reach) {
            // The ball is farther than eps + delta from Y's surface: wholly inside or outside.
            if (inside_given_closest(Y_, c, hit)) {
                depth = hit.dist - rho;
                return +1;
            }
            separation = std::min(separation, hit.dist - rho);
            return -1;
        }
        const double d = hit.dist;
        if (d > rho) {
            if (!inside_given_closest(Y_, c, hit)) {
                separation = std::min(separation, d - rho);
                return -1;
            }
            if (d - rho > tol_.eps) {
                depth = d - rho;
                return +1;
            }
        }
        if (refine_separation(d, rho)) return 0;
        if (d + rho < tol_.eps + tol_.delta) {
            contact = true;
            return -1;
        }
        return 0;
    }

    // Patch test for a (sub)triangle of X, already in Y's frame; splits by longest-edge bisection.
    bool triangle(const Vec3& a, const Vec3& b, const Vec3& c, int level) {
        ++patches;
        const Vec3 g = (a + b + c) / 3.0;
        const double rho = std::sqrt(std::max({(a - g).squaredNorm(), (b - g).squaredNorm(), (c - g).squaredNorm()}));
        const double reach = rho + tol_.eps + tol_.delta;
        const ClosestHit hit = closest(g, reach);
        if (hit.dist > reach) {
            if (inside_given_closest(Y_, g, hit)) {
                depth = hit.dist;  // g is on X's surface: its depth is exact
                return true;
            }
            separation = std::min(separation, hit.dist - rho);
            return false;
        }
        const double d = hit.dist;
        const bool g_inside = inside_given_closest(Y_, g, hit);
        if (d > rho) {
            // The patch does not reach Y's surface: all of it is on g's side.
            if (!g_inside) {
                separation = std::min(separation, d - rho);
                return false;
            }
            if (d > tol_.eps) {
                depth = d;
                return true;
            }
        } else if (d > tol_.eps && g_inside) {
            depth = d;
            return true;
        }
        nearest = std::min(nearest, d);
        if (Y_.watertight && !g_inside && separation_wanted()) {
            // Exact distance to Y's surface (capped at the goal): a positive one proves the
            // patch disjoint from the surface, hence outside like g, and is its separation.
            const double sep = surface_distance_to_triangle(Y_, a, b, c, separation_goal(), kSeparationTau);
            if (sep > 0) {
                separation = std::min(separation, sep);
                return false;
            }
        } else if (!Y_.watertight && refine_separation(d, rho)) {
            return split(a, b, c, level);
        }
        if (Y_.watertight && outside_certificate(a, b, c, g, g_inside)) {
            contact = true;
            return false;
        }
        {
            const Vec3 pts[3] = {a, b, c};
            if (free_space(pts, 3, g, rho)) {
                contact = true;
                return false;
            }
        }
        // Upper bounds on the depth of every point of the patch: the ball bound, and the
        // distance to the single triangle of Y nearest g (convex, so its max is at a vertex).
        // On a watertight Y the inside region ends at the surface, so a patch whose centre is
        // outside reaches no deeper than rho.
        double ub = (Y_.watertight && !g_inside ? 0.0 : d) + rho;
        if (ub >= tol_.eps + tol_.delta) {
            // near_ holds Y's triangles within reach of g (filled by free_space above).
            const PlanarRegion region = planar_region(Y_, hit.tri, near_);
            if (region.valid)
                ub = std::min(ub, std::max({distance_to_region(region, a), distance_to_region(region, b),
                                            distance_to_region(region, c)}));
        }
        if (ub < tol_.eps + tol_.delta) {
            contact = true;
            return false;
        }
        if (rho < tol_.delta || level > 40) {
            // Not reached for rho < delta (then d + rho >= eps + delta forces d > rho and a
            // verdict above); kept as a guard against pathological recursion.
            contact = true;
            return false;
        }
        return split(a, b, c, level);
    }

    // Outside certificate for a watertight Y. A patch that meets none of Y's triangles lies in
    // one piece of space off Y's surface, where the winding number is constant: g outside puts
    // the whole patch outside (depth 0). A patch that only touches Y (flush faces, an edge
    // resting on a face, a peg against its hole) is moved by v, |v| = kShift * eps, away from
    // the triangles it touches; if the moved patch meets none and its centre is outside, every
    // point of the patch is within |v| of a point outside Y, so its depth is at most |v| < eps + delta
    // (the depth is 1-Lipschitz). Either way the patch is clear.
    bool outside_certificate(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& g, bool g_inside) {
        touching_.clear();
        if (!triangles_touching(Y_, a, b, c, kSeparationTau, touching_, kMaxTouching)) return false;
        if (touching_.empty()) return !g_inside;
        Vec3 n = Vec3::Zero();
        for (uint32_t t : touching_) n += Y_.normal[t];
        if (!(n.norm() > 1e-9)) return false;
        n.normalize();
        for (uint32_t t : touching_)
            if (Y_.normal[t].dot(n) <= 0.05) return false;  // no common way out (a crease): split instead
        const Vec3 v = (kShift * tol_.eps) * n;
        touching_.clear();
        if (!triangles_touching(Y_, a + v, b + v, c + v, kSeparationTau, touching_, 0)) return false;
        return !inside(Y_, g + v);
    }

    // outside_certificate for a whole leaf at once (its triangles, mapped, in pts): when the
    // leaf's triangles are connected through shared vertices, surface-disjoint triangles (or
    // the leaf shifted by one common v) share one side of Y, so a single inside-ness query
    // decides the whole leaf instead of one closest-point query per triangle.
    bool leaf_outside(const BvhNode& n, const Vec3* pts) {
        const uint32_t count = n.count;
        // Connected: every triangle reaches the first through shared vertex indices.
        uint32_t reached = 1;  // bit mask
        for (bool grew = true; grew;) {
            grew = false;
            for (uint32_t i = 0; i < count; ++i) {
                if (reached >> i & 1) continue;
                const auto& ti = X_.tri[X_.bvh.prims[n.first + i]];
                for (uint32_t j = 0; j < count && !(reached >> i & 1); ++j) {
                    if (!(reached >> j & 1)) continue;
                    const auto& tj = X_.tri[X_.bvh.prims[n.first + j]];
                    for (int a = 0; a < 3; ++a)
                        for (int b = 0; b < 3; ++b)
                            if (ti[a] == tj[b]) reached |= 1u << i;
                }
                grew = grew || (reached >> i & 1);
            }
        }
        if (reached != (1u << count) - 1) return false;
        touching_.clear();
        for (uint32_t i = 0; i < count; ++i)
            if (!triangles_touching(Y_, pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], kSeparationTau, touching_,
                                    kMaxTouching))
                return false;
        const Vec3 g = (pts[0] + pts[1] + pts[2]) / 3.0;
        if (touching_.empty()) return !inside(Y_, g);
        Vec3 dir = Vec3::Zero();
        for (uint32_t t : touching_) dir += Y_.normal[t];
        if (!(dir.norm() > 1e-9)) return false;
        dir.normalize();
        for (uint32_t t : touching_)
            if (Y_.normal[t].dot(dir) <= 0.05) return false;
        const Vec3 v = (kShift * tol_.eps) * dir;
        for (uint32_t i = 0; i < count; ++i) {
            touching_.clear();
            if (!triangles_touching(Y_, pts[3 * i] + v, pts[3 * i + 1] + v, pts[3 * i + 2] + v, kSeparationTau,
                                    touching_, 0))
                return false;
        }
        return !inside(Y_, g + v);
    }

    // Longest-edge bisection keeps slivers from splitting along their short side.
    bool split(const Vec3& a, const Vec3& b, const Vec3& c, int level) {
        const double ab = (a - b).squaredNorm(), bc = (b - c).squaredNorm(), ca = (c - a).squaredNorm();
        if (ab >= bc && ab >= ca) {
            const Vec3 m = 0.5 * (a + b);
            return triangle(a, m, c, level + 1) || triangle(m, b, c, level + 1);
        }
        if (bc >= ca) {
            const Vec3 m = 0.5 * (b + c);
            return triangle(b, m, a, level + 1) || triangle(m, c, a, level + 1);
        }
        const Vec3 m = 0.5 * (c + a);
        return triangle(c, m, b, level + 1) || triangle(m, a, b, level + 1);
    }

    // Free-space certificate: S = Y's triangles within reach of the patch; S' = those with
    // every patch point on their outer side. C = ball n (outer half-spaces of S') is convex and
    // holds the patch. If every other triangle of S lies behind some plane of S', no surface of
    // Y enters C's interior, so C's interior is wholly inside or outside Y; one point of it
    // outside Y (winding number) proves the whole patch outside: depth 0 everywhere on it.
    bool free_space(const Vec3* pts, int npts, const Vec3& g, double rho) {
        constexpr double kTiny = 1e-6;  // float vertex noise on coplanar faces, << delta
        near_.clear();
        triangles_within(Y_, g, rho + tol_.eps + tol_.delta, near_);
        // First the patch's own plane: if Y's nearby surface is all on the patch's front side,
        // C = ball n (behind the patch) holds no surface of Y; a point just behind decides.
        if (npts == 3) {
            const Vec3 np = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
            if (np.norm() > 0) {
                const Vec3 n = np.normalized();
                bool front = true;
                for (size_t i = 0; i < near_.size() && front; ++i)
                    for (int k = 0; k < 3 && front; ++k) front = (Y_.v[Y_.tri[near_[i]][k]] - g).dot(n) >= -kTiny;
                if (front && !inside(Y_, g - 1e-5 * n)) return true;
            }
        }
        facing_.clear();
        is_facing_.assign(near_.size(), 0);
        for (size_t i = 0; i < near_.size(); ++i) {
            const uint32_t t = near_[i];
            const Vec3& n = Y_.normal[t];
            if (n.isZero()) continue;
            const Vec3& p0 = Y_.v[Y_.tri[t][0]];
            bool facing = true;
            for (int k = 0; k < npts && facing; ++k) facing = (pts[k] - p0).dot(n) >= -kTiny;
            if (facing) {
                facing_.push_back(t);
                is_facing_[i] = 1;
            }
        }
        if (facing_.empty()) return false;
        last_behind_ = 0;
        for (size_t i = 0; i < near_.size(); ++i) {
            const uint32_t t = near_[i];
            if (is_facing_[i] || Y_.normal[t].isZero()) continue;
            // Neighbouring triangles tend to hide behind the same plane: try the last one first.
            bool behind_some = false;
            for (size_t j = 0; j < facing_.size() && !behind_some; ++j) {
                const size_t fi = (last_behind_ + j) % facing_.size();
                const uint32_t f = facing_[fi];
                const Vec3& n = Y_.normal[f];
                const Vec3& p0 = Y_.v[Y_.tri[f][0]];
                bool behind = true;
                for (int k = 0; k < 3 && behind; ++k) behind = (Y_.v[Y_.tri[t][k]] - p0).dot(n) <= kTiny;
                if (behind) {
                    behind_some = true;
                    last_behind_ = fi;
                }
            }
            if (!behind_some) return false;
        }
        // A witness point strictly inside C: g itself, or g nudged off a plane it lies on.
        Vec3 y = g;
        double slack = 1e300;
        for (uint32_t f : facing_) slack = std::min(slack, (g - Y_.v[Y_.tri[f][0]]).dot(Y_.normal[f]));
        if (slack <= 1e-5) {
            Vec3 nsum = Vec3::Zero();
            for (uint32_t f : facing_) nsum += Y_.normal[f];
            if (nsum.norm() < 1e-9) return false;
            y = g + 1e-5 * nsum.normalized();
        }
        for (uint32_t f : facing_)
            if ((y - Y_.v[Y_.tri[f][0]]).dot(Y_.normal[f]) <= 0) return false;
        return !inside(Y_, y);
    }

    std::vector<uint32_t> near_, facing_, touching_;
    std::vector<char> is_facing_;
    size_t last_behind_ = 0;
    const PartGeometry& X_;
    const PartGeometry& Y_;
    Mat3 R_;
    Vec3 t_;
    PairTolerance tol_;
};

// World-frame AABB of a part's local box under T.
Aabb world_box(const PartGeometry& g, const RigidTransform& T) {
    Aabb out;
    for (int c = 0; c < 8; ++c) {
        const Vec3 corner((c & 1) ? g.box.hi.x() : g.box.lo.x(), (c & 2) ? g.box.hi.y() : g.box.lo.y(),
                          (c & 4) ? g.box.hi.z() : g.box.lo.z());
        out.extend(T.apply(corner));
    }
    return out;
}

double box_gap(const Aabb& a, const Aabb& b) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
        const double e = std::max({0.0, a.lo[k] - b.hi[k], b.lo[k] - a.hi[k]});
        d2 += e * e;
    }
    return std::sqrt(d2);
}

}  // namespace

PairResult test_pair(const PartGeometry& A, const RigidTransform& TA, const PartGeometry& B, const RigidTransform& TB,
                     const PairTolerance& tol) {
    PairResult res;
    const double margin = tol.eps - tol.delta;  // how far surfaces may move into each other and stay clear

    // Broad phase: boxes apart -> the surfaces are at least that far apart.
    const double gap = box_gap(world_box(A, TA), world_box(B, TB));
    if (gap > 0) {
        res.clearance = gap + margin;
        return res;
    }

    // A-local -> B-local and back.
    const Mat3 R_ab = TB.R.transpose() * TA.R;
    const Vec3 t_ab = TB.R.transpose() * (TA.t - TB.t);
    const Mat3 R_ba = R_ab.transpose();
    const Vec3 t_ba = -(R_ba * t_ab);

    // D: deep points of each part, probed inside the other.
    bool contained = false;
    auto probe = [&](const PartGeometry& X, const PartGeometry& Y, const Mat3& R, const Vec3& t) {
        for (const DeepPoint& dp : X.deep) {
            const Vec3 y = R * dp.p + t;
            if (!inside(Y, y)) continue;
            contained = true;
            const double dy = closest_point(Y, y).dist;
            const double shared = std::min(dp.depth, dy);
            if (shared > tol.eps) {
                res.collide = true;
                res.depth = std::max(res.depth, shared);
                return true;
            }
        }
        return false;
    };
    if (probe(A, B, R_ab, t_ab) || probe(B, A, R_ba, t_ba)) return res;

    // P, both directions.
    SurfaceInside a_in_b(A, B, R_ab, t_ab, tol);
    SurfaceInside b_in_a(B, A, R_ba, t_ba, tol);
    for (SurfaceInside* direction : {&a_in_b, &b_in_a}) {
        const bool hit = direction->run();
        res.patches += direction->patches;
        if (hit) {
            res.collide = true;
            res.depth = direction->depth;
            return res;
        }
    }

    // Conservative advancement: only when every patch of both surfaces was proven outside the
    // other part (no contact) and neither part holds the other, the solids are apart by at
    // least `sep`; moving by less than sep + eps - delta keeps max(P, D) < eps - delta.
    if (!a_in_b.contact && !b_in_a.contact && !contained) {
        const double sep = std::min(a_in_b.separation, b_in_a.separation);
        res.clearance = std::max(0.0, sep) + margin;
    }
    return res;
}

}  // namespace cadmate
