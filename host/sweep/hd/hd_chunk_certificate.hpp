// Chunk certificates for the sweeps (CPU and GPU, one source): one proof that covers a run of consecutive checked
// poses of a contact phase (a peg sliding down its hole, a washer down its shaft), where
// conservative advancement has no separation to skip by and every pose would otherwise need
// its own pair test.
//
// Claim proven, for the moving part X over s in [s0, s1] of one Euler-linear action and a
// fixed part Y (both of integer winding number, PartGeometry::integer_winding): every surface point of X is at most kChunkShift * eps deep
// in Y, and every surface point of Y at most that deep in X, at every s. Then P <= eps at
// every pose of the chunk, so test_pair can only clear there on its surfaces' part (its lower
// bounds are depths of surface points) and its verdict is test_pair_shallow_surfaces' (the
// broad phase and D's probes): the skipping sweep stays identical to the dense one.
//
// How (the swept form of the pair test's shifted-patch certificate):
//  - chord bound: along an Euler-linear action t is linear and |d2/ds2 R(s) p| <= w^2 |p|
//    (w = |drx| + |dry| + |drz|), so every point of X at s lies within
//    mu = w^2 radius (s1 - s0)^2 / 8 of the segment between its positions at s0 and s1, and a
//    triangle of X at s lies in the hull of its six end vertices grown by mu;
//  - a patch (a BVH leaf's triangles) moved by v, |v| <= kChunkShift * eps, that a separating
//    axis proves disjoint from every triangle of the other part over the whole chunk (the
//    static triangle against the swept hull grown by mu) never meets the other part's
//    surface; the moved patch is connected, so it stays on one side (integer winding: the winding
//    number is constant off the surface, also as the surface moves), and one point outside at
//    one s puts all of it outside at every s: every point of the patch is within |v| of free
//    space, its depth at most |v|;
//  - inner BVH nodes whose swept ball stays farther than its radius from the other surface,
//    with its centre outside, are outside at every s and are not opened; a leaf reached is
//    always decided by its near list (an empty one: its side alone).
// Any failure only means no certificate: the sweep then tests the pose as before.
#pragma once

#include "sweep/hd/hd_pair_test.hpp"  // kSeparationTau, kMaxTouching; hd_queries.hpp
#include "sweep/hd/hd_pose.hpp"

namespace cadmate::hd {

// Depth bound the certificate proves, in units of eps: below 1 so that the pair test's
// rounded depths (exact point-triangle distances, ~1e-15 relative) cannot pass eps there.
constexpr double kChunkShift = 0.99;

// A pair whose last full test cleared it with less clearance than this many steps (in contact
// or near it: conservative advancement skips little) is worth a chunk try; the CPU and GPU
// sweeps use the same threshold.
constexpr double kChunkBelowSteps = 4.0;

// X over [s0, s1] of one action, in Y's frame.
struct ChunkMotion {
    M3 R0, R1;  // X-local -> Y-local at s0 and s1
    V3 t0, t1;
    double mu = 0;      // chord bound: how far a point of X strays from its end-to-end segment
    double travel = 0;  // how far a point of X moves from its position at s0
};

// `start`: X's pose when the action starts; `action`: its 6 deltas; TY: Y's fixed transform;
// radius: X's bounding radius about its origin (the sweep's).
CADMATE_HD ChunkMotion chunk_motion(const Rigid& TY, const double start[6], const double action[6], double s0,
                                    double s1, double radius) {
    double p0[6], p1[6];
    lerp_pose(start, action, s0, p0);
    lerp_pose(start, action, s1, p1);
    const Rigid T0 = pose_rigid(p0), T1 = pose_rigid(p1);
    const M3 RYt = transpose(TY.R);
    ChunkMotion m;
    m.R0 = RYt * T0.R;
    m.t0 = RYt * (T0.t - TY.t);
    m.R1 = RYt * T1.R;
    m.t1 = RYt * (T1.t - TY.t);
    const double w = fabs(action[3]) + fabs(action[4]) + fabs(action[5]);
    const double ds = s1 - s0;
    // 1e-9 absolute: the poses are rounded doubles (coordinates O(1-100), errors ~1e-14).
    m.mu = w * w * radius * ds * ds / 8.0 + 1e-9;
    m.travel = action_displacement_bound(action, radius) * ds + 1e-9;
    return m;
}

// A triangle over the chunk: its vertices at s0 (q[0..2]) and at s1 (q[3..5]), in the fixed
// part's frame. At any s in between it lies in their hull grown by the chord bound.
struct SweptTri {
    V3 q[6];
    V3 lo, hi;  // box of the six
};

// A BVH node of X over the chunk: every surface point under it, at every s, lies in this
// box (Y's frame). A box, not a ball: the nodes of long thin triangles (a rod's sides) are
// far longer than wide, and a ball around one meets every leaf of Y along the rod.
struct SweptBox {
    V3 lo, hi;
};

// Optional per-thread cache of X's swept nodes and triangles for one chunk try (entries whose
// stamp is `stamp` are valid; a new try bumps the stamp instead of clearing). The CPU sweep
// keeps one per thread; the GPU passes none and recomputes.
struct SweptCache {
    SweptBox* node;
    uint32_t* node_stamp;  // X.num_nodes each
    SweptTri* tri;
    uint32_t* tri_stamp;  // X.num_tri each
    uint32_t stamp;
};

namespace chunk_detail {

constexpr uint32_t kMaxNear = 1024;  // triangles of the other part near one leaf, else no certificate
constexpr uint32_t kMaxLeaf = 8;     // triangles of one BVH leaf (the builder makes <= 4)

CADMATE_HD SweptTri swept(const GeomView& g, uint32_t t, const ChunkMotion& m) {
    SweptTri s;
    for (int k = 0; k < 3; ++k) {
        const V3 p = vert(g, t, k);
        s.q[k] = m.R0 * p + m.t0;
        s.q[3 + k] = m.R1 * p + m.t1;
    }
    s.lo = s.hi = s.q[0];
    for (int k = 1; k < 6; ++k) s.lo = vmin(s.lo, s.q[k]), s.hi = vmax(s.hi, s.q[k]);
    return s;
}

// `axis` separates triangle p from hull(q) grown by r, with tau to spare.
CADMATE_HD bool apart_on(V3 axis, const V3 p[3], const V3 q[6], double r) {
    const double len2 = norm2(axis);
    if (!(len2 > 1e-30)) return false;
    const double p0 = dot(p[0], axis), p1 = dot(p[1], axis), p2 = dot(p[2], axis);
    const double pmin = dmin3(p0, p1, p2), pmax = dmax3(p0, p1, p2);
    double qmin = dot(q[0], axis), qmax = qmin;
    for (int k = 1; k < 6; ++k) {
        const double x = dot(q[k], axis);
        qmin = dmin(qmin, x);
        qmax = dmax(qmax, x);
    }
    const double margin = (r + kSeparationTau) * sqrt(len2);
    return pmax + margin < qmin || qmax + margin < pmin;
}

// Separating-axis proof that the static triangle p misses the swept triangle s grown by r.
// Any axis is a proof; these are the ones that decide flush and sliding contacts: both
// normals, both in-plane edge normals, the swept prism's side faces (edge x travel), and the
// edge-edge and edge-travel cross products. false: no proof found (not necessarily touching).
CADMATE_HD bool static_misses_swept(const V3 p[3], const SweptTri& s, double r) {
    V3 plo = vmin(vmin(p[0], p[1]), p[2]), phi = vmax(vmax(p[0], p[1]), p[2]);
    if (boxes_apart(plo, phi, s.lo, s.hi, r + kSeparationTau)) return true;
    const V3* q = s.q;
    const V3 ep[3] = {p[1] - p[0], p[2] - p[1], p[0] - p[2]};
    const V3 eq[3] = {q[1] - q[0], q[2] - q[1], q[0] - q[2]};
    const V3 np = cross(ep[0], -ep[2]), nq = cross(eq[0], -eq[2]);
    const V3 w = ((q[3] + q[4] + q[5]) - (q[0] + q[1] + q[2])) / 3.0;  // the triangle's travel
    if (apart_on(np, p, q, r) || apart_on(nq, p, q, r)) return true;
    if (apart_on(cross(q[4] - q[3], q[5] - q[3]), p, q, r)) return true;
    for (int i = 0; i < 3; ++i)
        if (apart_on(cross(np, ep[i]), p, q, r) || apart_on(cross(eq[i], w), p, q, r) ||
            apart_on(cross(nq, eq[i]), p, q, r))
            return true;
    for (int i = 0; i < 3; ++i) {
        if (apart_on(cross(ep[i], w), p, q, r)) return true;
        for (int j = 0; j < 3; ++j)
            if (apart_on(cross(ep[i], eq[j]), p, q, r)) return true;
    }
    return false;
}

// A cheaper filter for the near lists: the boxes and the two normals only (a triangle these
// separate by r could not meet the hull moved by up to r; the rest is listed and decided by
// the whole test).
CADMATE_HD bool quickly_apart(const V3 p[3], const SweptTri& s, double r) {
    V3 plo = vmin(vmin(p[0], p[1]), p[2]), phi = vmax(vmax(p[0], p[1]), p[2]);
    if (boxes_apart(plo, phi, s.lo, s.hi, r + kSeparationTau)) return true;
    const V3* q = s.q;
    return apart_on(cross(p[1] - p[0], p[2] - p[0]), p, q, r) || apart_on(cross(q[1] - q[0], q[2] - q[0]), p, q, r);
}

// A node still to visit in walk_near, with the nearest triangle of the other part that its
// parent's query found (UINT32_MAX: none): it caps the node's own query.
struct WalkEntry {
    uint32_t node = 0, near = UINT32_MAX;
};

// One inner node of walk_near, its ball (x, reach) in other's frame: -1 no proof (wholly
// inside), 0 decided (other's surface stays beyond: outside at every s), 1 its children are
// to visit, carrying *hit. An inner node that other's surface stays beyond (capped query
// first; the true closest point only for the side) is outside at every s.
CADMATE_HD int walk_inner(const GeomView& other, V3 x, double reach, uint32_t parent_hit, uint32_t* hit_tri) {
    Hit hit = closest_point(other, x, reach);
    if (hit.tri != UINT32_MAX) {
        *hit_tri = hit.tri;
        return 1;
    }
    if (parent_hit != UINT32_MAX) {
        const double cap = point_triangle_distance(x, vert(other, parent_hit, 0), vert(other, parent_hit, 1),
                                                   vert(other, parent_hit, 2));
        hit = closest_point(other, x, cap * (1.0 + 1e-9) + 1e-300);
    }
    if (hit.tri == UINT32_MAX) hit = closest_point(other, x);
    return inside_given_closest(other, x, hit) ? -1 : 0;
}

// Walks the BVH of `walked` from `from` (the root: the whole walk): ball(node, &reach) gives
// a point in `other`'s frame and a reach that holds the node's surface all chunk long; inner
// nodes go through walk_inner; every leaf reached must pass leaf(node, its point).
// deadline (GPU only, nullptr: none): once passed the walk gives up, false with
// deadline->passed set (no verdict: the caller runs it again without one).
template <class Ball, class Leaf>
CADMATE_HD bool walk_near(const GeomView& walked, const GeomView& other, Ball&& ball, Leaf&& leaf,
                          WalkEntry from = WalkEntry{}, Deadline* deadline = nullptr) {
    // Each entry carries its parent's nearest triangle of other: its distance from the node's
    // point caps the side query (the closest point is no farther), which then prunes from the
    // start instead of searching the whole of other.
    uint32_t stack[kBvhStack], near[kBvhStack];
    int sp = 0;
    stack[sp] = from.node, near[sp++] = from.near;
    while (sp > 0) {
        if (deadline && deadline->check()) return false;
        --sp;
        const BvhNode& n = walked.nodes[stack[sp]];
        double reach;
        const V3 x = ball(n, &reach);
        // A leaf lists the other surface near it anyway (and takes its hint from that list):
        // no closest-point query of its own.
        if (n.leaf()) {
            if (!leaf(n, x)) return false;
            continue;
        }
        uint32_t hit = UINT32_MAX;
        const int verdict = walk_inner(other, x, reach, near[sp], &hit);
        if (verdict < 0) return false;
        if (verdict == 0) continue;
        if (sp + 2 > kBvhStack) return false;  // cannot happen: the builder's depth is <= 64
        stack[sp] = n.first, near[sp++] = hit;
        stack[sp] = n.first + 1, near[sp++] = hit;
    }
    return true;
}

// Splits walk_near's walk into entries that run apart (the GPU gives each its own thread).
// Each entry's verdict depends on that entry alone, so the walk holds iff walk_near holds
// from every entry, in any order. Visits inner nodes breadth first until at least `want`
// entries (leaves among them) are pending or only leaves are; out holds want + 1 entries.
// false: the walk already failed (an inner node wholly inside); *count 0: already proven.
template <class Ball>
CADMATE_HD bool expand_near(const GeomView& walked, const GeomView& other, Ball&& ball, uint32_t want,
                            WalkEntry* out, uint32_t* count) {
    uint32_t n = 1, head = 0, leaves_in_a_row = 0;
    out[0] = WalkEntry{};
    while (n > 0 && n < want && leaves_in_a_row < n) {
        if (head >= n) head = 0;
        const WalkEntry e = out[head];
        const BvhNode& node = walked.nodes[e.node];
        if (node.leaf()) {
            ++head, ++leaves_in_a_row;
            continue;
        }
        leaves_in_a_row = 0;
        double reach;
        const V3 x = ball(node, &reach);
        uint32_t hit = UINT32_MAX;
        const int verdict = walk_inner(other, x, reach, e.near, &hit);
        if (verdict < 0) return false;
        if (verdict == 0) {
            out[head] = out[--n];
            continue;
        }
        out[head++] = WalkEntry{node.first, hit};
        out[n++] = WalkEntry{node.first + 1, hit};
    }
    *count = n;
    return true;
}

// The listed triangle of g nearest x (UINT32_MAX when none is listed): a leaf's hint, whose
// normal is the way out tried first and whose distance caps the query that decides a moved
// patch's side (any triangle is a sound cap; a near one prunes most).
CADMATE_HD uint32_t nearest_listed(const GeomView& g, const uint32_t* tris, uint32_t count, V3 x) {
    uint32_t best = UINT32_MAX;
    double best_d = 1e300;
    for (uint32_t k = 0; k < count; ++k) {
        const double d = point_triangle_distance(x, vert(g, tris[k], 0), vert(g, tris[k], 1), vert(g, tris[k], 2));
        if (d < best_d) best_d = d, best = tris[k];
    }
    return best;
}

// clear(group) holds for every connected group of the leaf's triangles.
template <class Clear>
CADMATE_HD bool every_group(const GeomView& g, const uint32_t* tris, uint32_t count, Clear&& clear) {
    uint32_t groups[kMaxLeaf];
    const int n = connected_groups(g, tris, count, groups);
    for (int i = 0; i < n; ++i)
        if (!clear(groups[i])) return false;
    return true;
}

// Tries the ways out of a contact that the touched triangles' normals suggest: their
// common direction when they all lean along it, else distinct normals one at a time, those
// that stay least opposed to every other touched normal first (a peg's side passing through
// a plate touches the hole's wall and both faces of the plate: the wall's normal, square to
// both, is the way out; a block flush on a face touches it with its bottom and the lower
// edges of its sides: the bottom's normal). `clear(dir)`: the shift along dir is a proof.
template <class Clear>
CADMATE_HD bool any_way_out(const V3* normals, uint32_t count, Clear&& clear) {
    V3 dir;
    if (lean_direction(count, [&](uint32_t i) { return normals[i]; }, &dir)) return clear(dir);
    V3 distinct[kMaxTouching];
    double score[kMaxTouching];
    uint32_t n = 0;
    for (uint32_t i = 0; i < count; ++i) {
        bool seen = false;
        for (uint32_t j = 0; j < n && !seen; ++j) seen = dot(distinct[j], normals[i]) > 0.999;
        if (seen) continue;
        double worst = 1;
        for (uint32_t j = 0; j < count; ++j) worst = dmin(worst, dot(normals[i], normals[j]));
        distinct[n] = normals[i];
        score[n++] = worst;
    }
    constexpr int kMaxTries = 3;
    for (int t = 0; t < kMaxTries; ++t) {
        uint32_t best = UINT32_MAX;
        for (uint32_t j = 0; j < n; ++j)
            if (score[j] > -2 && (best == UINT32_MAX || score[j] > score[best])) best = j;
        if (best == UINT32_MAX || score[best] <= -0.999) return false;  // every way out is blocked head-on
        score[best] = -3;
        if (clear(distinct[best])) return true;
    }
    return false;
}

// The moving part's surface over the chunk against the fixed part Y (Y's frame throughout).
class MovingInFixed {
public:
    CADMATE_HD MovingInFixed(const GeomView& X, const GeomView& Y, const ChunkMotion& m, double shift)
        : X_(X), Y_(Y), m_(m), shift_(shift) {}

    // The walk from `from` (the root: the whole direction); expand: expand_near's split.
    CADMATE_HD bool run(WalkEntry from = WalkEntry{}, Deadline* deadline = nullptr) {
        return walk_near(X_, Y_, [&](const BvhNode& n, double* reach) { return ball(n, reach); },
                         [&](const BvhNode& n, V3 x) { return leaf(n, x); }, from, deadline);
    }
    CADMATE_HD bool expand(uint32_t want, WalkEntry* out, uint32_t* count) {
        return expand_near(X_, Y_, [&](const BvhNode& n, double* reach) { return ball(n, reach); }, want, out, count);
    }

private:
    CADMATE_HD V3 ball(const BvhNode& n, double* reach) const {
        const V3 lo{n.lo[0], n.lo[1], n.lo[2]}, hi{n.hi[0], n.hi[1], n.hi[2]};
        const V3 c = 0.5 * (lo + hi);
        const V3 c0 = m_.R0 * c + m_.t0, c1 = m_.R1 * c + m_.t1;
        // Every surface point of the node, at every s, lies within rho + mu of the segment
        // c0-c1 (rigid motion keeps it within rho of the centre at both ends).
        *reach = 0.5 * norm(c1 - c0) + 0.5 * norm(hi - lo) + m_.mu;
        return 0.5 * (c0 + c1);
    }

    CADMATE_HD bool leaf(const BvhNode& n, V3 x) {
        if (n.count > kMaxLeaf) return false;
        const uint32_t* tris = X_.prims + n.first;
        SweptTri st[kMaxLeaf];
        V3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
        for (uint32_t i = 0; i < n.count; ++i) {
            st[i] = swept(X_, tris[i], m_);
            lo = vmin(lo, st[i].lo);
            hi = vmax(hi, st[i].hi);
        }
        // Y's triangles that a leaf moved by up to shift, over the chunk, could meet.
        const double grow = shift_ + m_.mu + kSeparationTau;
        near_count_ = 0;
        const bool listed = visit_bvh(
            Y_, [&](uint32_t, const BvhNode& b) { return !boxes_apart(lo, hi, v3(b.lo[0], b.lo[1], b.lo[2]), v3(b.hi[0], b.hi[1], b.hi[2]), grow); },
            [&](uint32_t t) {
                // Kept only when the leaf's swept hull grown by the largest shift may meet it.
                const V3 p[3] = {vert(Y_, t, 0), vert(Y_, t, 1), vert(Y_, t, 2)};
                bool may_meet = false;
                for (uint32_t i = 0; i < n.count && !may_meet; ++i) may_meet = !quickly_apart(p, st[i], shift_ + m_.mu);
                if (!may_meet) return true;
                if (near_count_ >= kMaxNear) return false;
                near_[near_count_++] = t;
                return true;
            });
        if (!listed) return false;
        const uint32_t hint = nearest_listed(Y_, near_, near_count_, x);
        return every_group(X_, tris, n.count, [&](uint32_t group) { return group_clear(st, n.count, group, hint); });
    }

    // The triangles of one connected group, moved by a common v, miss Y's surface all chunk
    // long and are outside Y.
    CADMATE_HD bool group_clear(const SweptTri* st, uint32_t count, uint32_t group, uint32_t hint) {
        if (hint != UINT32_MAX && !is_zero(Y_.normal[hint]) && moved_clear(st, count, group, shift_ * Y_.normal[hint], hint))
            return true;
        // The Y triangles the group touches unmoved give the way out (none: v = 0 will do).
        V3 normals[kMaxTouching];
        uint32_t touched = 0;
        for (uint32_t k = 0; k < near_count_; ++k) {
            const uint32_t t = near_[k];
            const V3 p[3] = {vert(Y_, t, 0), vert(Y_, t, 1), vert(Y_, t, 2)};
            bool hits = false;
            for (uint32_t i = 0; i < count && !hits; ++i)
                if (group >> i & 1) hits = !static_misses_swept(p, st[i], m_.mu);
            if (!hits) continue;
            if (touched >= kMaxTouching || is_zero(Y_.normal[t])) return false;
            normals[touched++] = Y_.normal[t];
        }
        if (touched == 0) return outside(st, count, group, V3{0, 0, 0}, hint);
        return any_way_out(normals, touched, [&](V3 dir) { return moved_clear(st, count, group, shift_ * dir, hint); });
    }

    CADMATE_HD bool moved_clear(const SweptTri* st, uint32_t count, uint32_t group, V3 v, uint32_t hint) {
        // Moving the group by v is moving Y's triangles by -v relative to it.
        for (uint32_t k = 0; k < near_count_; ++k) {
            const uint32_t t = near_[k];
            const V3 p[3] = {vert(Y_, t, 0) - v, vert(Y_, t, 1) - v, vert(Y_, t, 2) - v};
            for (uint32_t i = 0; i < count; ++i)
                if ((group >> i & 1) && !static_misses_swept(p, st[i], m_.mu)) return false;
        }
        return outside(st, count, group, v, hint);
    }

    // One point of the moved group at s0 decides its side (hd::moved_patch_inside).
    CADMATE_HD bool outside(const SweptTri* st, uint32_t count, uint32_t group, V3 v, uint32_t hint) const {
        V3 pts[3 * kMaxLeaf];
        int np = 0;
        for (uint32_t i = 0; i < count; ++i)
            if (group >> i & 1)
                for (int k = 0; k < 3; ++k) pts[np++] = st[i].q[k];
        return !moved_patch_inside(Y_, pts, np, v, hint);
    }

    const GeomView& X_;
    const GeomView& Y_;
    const ChunkMotion& m_;
    double shift_;
    uint32_t near_[kMaxNear];
    uint32_t near_count_ = 0;
};

// The fixed part's surface against the moving part over the chunk (Y's frame throughout:
// Y's patches stay put, X's triangles are swept).
class FixedInMoving {
public:
    CADMATE_HD FixedInMoving(const GeomView& X, const GeomView& Y, const ChunkMotion& m, double shift,
                             SweptCache* cache)
        : X_(X), Y_(Y), m_(m), shift_(shift), R0t_(transpose(m.R0)), cache_(cache) {}

    CADMATE_HD bool run(WalkEntry from = WalkEntry{}, Deadline* deadline = nullptr) {
        return walk_near(Y_, X_, [&](const BvhNode& n, double* reach) { return ball(n, reach); },
                         [&](const BvhNode& n, V3 x) { return leaf(n, x); }, from, deadline);
    }
    CADMATE_HD bool expand(uint32_t want, WalkEntry* out, uint32_t* count) {
        return expand_near(Y_, X_, [&](const BvhNode& n, double* reach) { return ball(n, reach); }, want, out, count);
    }

private:
    CADMATE_HD V3 ball(const BvhNode& n, double* reach) const {
        const V3 lo{n.lo[0], n.lo[1], n.lo[2]}, hi{n.hi[0], n.hi[1], n.hi[2]};
        // X's surface moves at most `travel` from its place at s0, so a ball farther than
        // rho + travel from it at s0 never meets it in the chunk and keeps its side.
        *reach = 0.5 * norm(hi - lo) + m_.travel;
        return to_moving(0.5 * (lo + hi));
    }

    CADMATE_HD V3 to_moving(V3 y) const { return R0t_ * (y - m_.t0); }  // Y's frame -> X-local at s0

    // X's nodes and triangles over the chunk: from the cache when there is one (every leaf of
    // Y near X walks X's BVH again), else computed on the spot (the GPU: no per-thread room).
    CADMATE_HD SweptBox swept_node(uint32_t ni) const {
        if (cache_ && cache_->node_stamp[ni] == cache_->stamp) return cache_->node[ni];
        const BvhNode& b = X_.nodes[ni];
        const V3 blo{b.lo[0], b.lo[1], b.lo[2]}, bhi{b.hi[0], b.hi[1], b.hi[2]};
        const V3 c = 0.5 * (blo + bhi), h = 0.5 * (bhi - blo);
        // The node's box at s0 and at s1 (centre moved, half-widths |R| h); a point's path
        // between them stays within mu of its end-to-end segment, inside their joint box.
        const V3 c0 = m_.R0 * c + m_.t0, c1 = m_.R1 * c + m_.t1;
        const V3 h0 = abs_times(m_.R0, h), h1 = abs_times(m_.R1, h);
        const V3 grow{m_.mu, m_.mu, m_.mu};
        const SweptBox s{vmin(c0 - h0, c1 - h1) - grow, vmax(c0 + h0, c1 + h1) + grow};
        if (cache_) cache_->node[ni] = s, cache_->node_stamp[ni] = cache_->stamp;
        return s;
    }
    CADMATE_HD SweptTri swept_tri(uint32_t t) const {
        if (cache_ && cache_->tri_stamp[t] == cache_->stamp) return cache_->tri[t];
        const SweptTri s = swept(X_, t, m_);
        if (cache_) cache_->tri[t] = s, cache_->tri_stamp[t] = cache_->stamp;
        return s;
    }

    CADMATE_HD bool leaf(const BvhNode& n, V3 x) {
        if (n.count > kMaxLeaf) return false;
        const uint32_t* tris = Y_.prims + n.first;
        V3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
        for (uint32_t i = 0; i < n.count; ++i)
            for (int k = 0; k < 3; ++k) lo = vmin(lo, vert(Y_, tris[i], k)), hi = vmax(hi, vert(Y_, tris[i], k));
        // X's triangles whose swept hulls could meet the leaf moved by up to shift.
        const double grow = shift_ + kSeparationTau;
        near_count_ = 0;
        const bool listed = visit_bvh(
            X_,
            [&](uint32_t ni, const BvhNode&) {
                const SweptBox b = swept_node(ni);
                return !boxes_apart(lo, hi, b.lo, b.hi, grow);
            },
            [&](uint32_t t) {
                const SweptTri s = swept_tri(t);
                if (boxes_apart(lo, hi, s.lo, s.hi, m_.mu + grow)) return true;
                bool may_meet = false;
                for (uint32_t i = 0; i < n.count && !may_meet; ++i) {
                    const V3 p[3] = {vert(Y_, tris[i], 0), vert(Y_, tris[i], 1), vert(Y_, tris[i], 2)};
                    may_meet = !quickly_apart(p, s, shift_ + m_.mu);
                }
                if (!may_meet) return true;
                if (near_count_ >= kMaxNear) return false;
                near_[near_count_++] = t;
                return true;
            });
        if (!listed) return false;
        const uint32_t hint = nearest_listed(X_, near_, near_count_, x);
        return every_group(Y_, tris, n.count, [&](uint32_t group) { return group_clear(tris, n.count, group, hint); });
    }

    CADMATE_HD bool group_clear(const uint32_t* tris, uint32_t count, uint32_t group, uint32_t hint) {
        // Away from X: along X's outward normal there (mapped into Y's frame at s0).
        if (hint != UINT32_MAX && !is_zero(X_.normal[hint]) &&
            moved_clear(tris, count, group, shift_ * (m_.R0 * X_.normal[hint])))
            return true;
        V3 normals[kMaxTouching];
        uint32_t touched = 0;
        for (uint32_t k = 0; k < near_count_; ++k) {
            const SweptTri s = swept_tri(near_[k]);
            bool hits = false;
            for (uint32_t i = 0; i < count && !hits; ++i) {
                if (!(group >> i & 1)) continue;
                const V3 p[3] = {vert(Y_, tris[i], 0), vert(Y_, tris[i], 1), vert(Y_, tris[i], 2)};
                hits = !static_misses_swept(p, s, m_.mu);
            }
            if (!hits) continue;
            if (touched >= kMaxTouching || is_zero(X_.normal[near_[k]])) return false;
            normals[touched++] = m_.R0 * X_.normal[near_[k]];
        }
        if (touched == 0) return outside(tris, count, group, V3{0, 0, 0});
        return any_way_out(normals, touched, [&](V3 dir) { return moved_clear(tris, count, group, shift_ * dir); });
    }

    CADMATE_HD bool moved_clear(const uint32_t* tris, uint32_t count, uint32_t group, V3 v) {
        V3 p[kMaxLeaf][3];
        for (uint32_t i = 0; i < count; ++i)
            for (int k = 0; k < 3; ++k) p[i][k] = vert(Y_, tris[i], k) + v;
        for (uint32_t k = 0; k < near_count_; ++k) {
            const SweptTri s = swept_tri(near_[k]);
            for (uint32_t i = 0; i < count; ++i)
                if ((group >> i & 1) && !static_misses_swept(p[i], s, m_.mu)) return false;
        }
        return outside(tris, count, group, v);
    }

    // The moved group never meets X's surface in the chunk, so its side is the same for every
    // s and every point: one point at s0 decides.
    CADMATE_HD bool outside(const uint32_t* tris, uint32_t count, uint32_t group, V3 v) const {
        for (uint32_t i = 0; i < count; ++i)
            if (group >> i & 1) return !inside(X_, to_moving(vert(Y_, tris[i], 0) + v));
        return true;
    }

    const GeomView& X_;
    const GeomView& Y_;
    const ChunkMotion& m_;
    double shift_;
    M3 R0t_;
    SweptCache* cache_;
    uint32_t near_[kMaxNear];  // X's triangles near the current leaf of Y
    uint32_t near_count_ = 0;
};

}  // namespace chunk_detail

using chunk_detail::WalkEntry;

// Constant sides off the surface need integer winding numbers.
CADMATE_HD bool chunk_certificate_applies(const GeomView& X, const GeomView& Y) {
    return X.integer_winding && Y.integer_winding && X.num_tri > 0 && Y.num_tri > 0;
}

// true: the claim above holds over the chunk (both directions). eps: the sweep's tolerance;
// cache: nullptr or a SweptCache sized for X whose stamp no entry holds yet.
CADMATE_HD bool surfaces_shallow_over_chunk(const GeomView& X, const GeomView& Y, const ChunkMotion& m, double eps,
                                            SweptCache* cache) {
    if (!chunk_certificate_applies(X, Y)) return false;
    const double shift = kChunkShift * eps;
    // One direction at a time (each holds a near list of kMaxNear triangles).
    {
        chunk_detail::MovingInFixed a(X, Y, m, shift);
        if (!a.run()) return false;
    }
    chunk_detail::FixedInMoving b(X, Y, m, shift, cache);
    return b.run();
}

// The same claim in pieces that run apart (the GPU's threads): direction 0 walks X's surface
// against Y (MovingInFixed), 1 Y's against X (FixedInMoving). The certificate holds iff
// chunk_certificate_applies, expand_chunk_walk succeeds for both directions, and
// run_chunk_walk holds for every entry it gives: the same verdict as
// surfaces_shallow_over_chunk, whatever order the pieces run in. out: want + 1 entries.
CADMATE_HD bool expand_chunk_walk(int direction, const GeomView& X, const GeomView& Y, const ChunkMotion& m,
                                  double eps, uint32_t want, WalkEntry* out, uint32_t* count) {
    if (direction == 0) return chunk_detail::MovingInFixed(X, Y, m, kChunkShift * eps).expand(want, out, count);
    return chunk_detail::FixedInMoving(X, Y, m, kChunkShift * eps, nullptr).expand(want, out, count);
}

// deadline: as walk_near's (the GPU's deferred pieces).
CADMATE_HD bool run_chunk_walk(int direction, const GeomView& X, const GeomView& Y, const ChunkMotion& m, double eps,
                               WalkEntry from, Deadline* deadline = nullptr) {
    if (direction == 0) return chunk_detail::MovingInFixed(X, Y, m, kChunkShift * eps).run(from, deadline);
    return chunk_detail::FixedInMoving(X, Y, m, kChunkShift * eps, nullptr).run(from, deadline);
}

}  // namespace cadmate::hd
