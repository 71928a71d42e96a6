// The collision test of SPEC 5 for two parts at fixed poses, one source for the CPU engine
// and the CUDA sweep kernel (see sweep/pair_test.hpp for the method and its certificates).
//
// With d_X the depth inside solid X (0 outside; inside = winding number >= 0.5):
//   P(A,B) = max(sup_{p in dA} d_B(p), sup_{q in dB} d_A(q)),  D(A,B) = sup_x min(d_A(x), d_B(x)).
// A and B collide iff max(P, D) > eps; reported colliding whenever max(P, D) >= eps + delta,
// never when max(P, D) <= eps - delta.
//
// Branch and bound: each part's BVH is walked in the other part's frame; a node or
// (sub)triangle patch with bounding ball (c, rho) gets a lower bound on the depth of its
// surface points and upper bounds; it is decided when the lower bound exceeds eps (collide:
// a depth above eps is found) or an upper bound is below eps + delta (clear), else split
// (BVH children, then longest-edge bisection of triangles, explicit stack, same order as a
// recursion). Scratch lists have fixed capacities; when one would overflow, the certificate
// that needed it is not used and the patch is split instead (slower, never a different
// semantics).
#pragma once

#include "sweep/hd/hd_free_space_bound.hpp"
#include "sweep/hd/hd_planar_region.hpp"
#include "sweep/hd/hd_queries.hpp"

namespace cadmate {

struct PairTolerance {
    double eps = 0.01;
    double delta = 0.0025;  // <= eps / 4
    // The sweep's displacement between checked poses: separation bounds are refined only as
    // far as they can let the sweep skip poses (0: the clearance is not wanted).
    double step = 0;
    // GPU only: a test still running when the device clock (%globaltimer, ns) passes this
    // gives up (PairResult::aborted) and the sweep runs it again on the CPU. 0: never. The
    // host has no such clock (hd::device_clock_ns() is 0 there): CPU tests always finish.
    unsigned long long deadline_ns = 0;
};

// The tolerances the sweeps test with: delta at its largest, eps / 4 (SPEC 5), and the
// sweep's `step`. One function for the CPU sweep, the GPU kernel and the GPU's tests run again
// on the CPU, so all three test with the same numbers.
CADMATE_HD PairTolerance sweep_tolerance(double eps, double step) {
    PairTolerance tol;
    tol.eps = eps;
    tol.delta = eps / 4;
    tol.step = step;
    return tol;
}

struct PairResult {
    bool collide = false;
    // collide: the depth found (a lower bound of max(P, D), > eps).
    double depth = 0;
    // !collide: every rigid motion of A (or B) that moves no point more than `clearance`
    // keeps max(P, D) < eps - delta (0 when the surfaces are in contact).
    double clearance = 0;
    // Work counters (for benchmarks).
    uint64_t patches = 0;
    // The deadline passed: nothing above holds; the test must run again without one.
    bool aborted = false;
};

}  // namespace cadmate

namespace cadmate::hd {

// Shift of the touching-patch certificate, in units of eps: the depth bound it proves.
constexpr double kShift = 1.0;
// Clearance (in sweep steps) worth refining a separation bound for.
constexpr double kClearanceSteps = 4.0;
// Touching triangles beyond which the shift certificate is not tried (the patch is split).
constexpr uint32_t kMaxTouching = 16;
// Triangles of Y near a patch that the free-space certificate looks at.
constexpr uint32_t kNearCap = 256;
// Patches of a larger radius (in units of eps) are split without trying the contact
// certificates (outside, free space, flat region, convex free space). A patch that reaches
// Y's surface and is this large almost never passes them, and each failed try lists the
// triangles of Y in its ball (hundreds, for a long sliver of a pin's side through a plate
// with many small wall facets): on issue 5's throughput batch such tries were half of a
// pressed pose's time (synth-1-000013's slide 5.9 -> 2.8 s). The cheap verdicts (far from Y,
// separation, depth at the centre) are still asked at every size.
constexpr double kCertifyRadius = 64.0;
// A verdict of node() (beside +1 collide, -1 clear, 0 descend) and triangle() (+1 collide,
// 0 clear, -1 split): cleared by its bound, but opened all the same to refine the separation,
// its pieces walked separation-only (PairEntry).
constexpr int kSplitForSeparation = -2;
// Bisection levels beyond which a split walk opens no triangle entry (PairEntry::path).
constexpr uint32_t kMaxSplitLevel = 60;
// Depth of the sub-triangle stack (a split pushes one sibling per level; level <= 41).
constexpr int kPatchStack = 48;

// A pending entry of a walk over X's BVH: the node, the triangle of Y closest to its parent's
// centre (a hint for the queries of its children) and whether the walk visits it only to
// refine the separation: an ancestor was already cleared by a bound (depth below
// eps + delta), so a depth found below it is recorded as contact, never as a collision. That
// keeps the verdict independent of whether the separation is wanted.
// An entry may also be one triangle of a leaf (prim: its position in X's prims, else
// UINT32_MAX), or a piece of one: `level` longest-edge bisections, child k of the level-k
// split taken by bit k of `path` (0: the half the walk visits first). size: its ball's
// radius (what the split opens first).
struct PairEntry {
    uint32_t node = 0, hint = UINT32_MAX, sep_only = 0, prim = UINT32_MAX, level = 0;
    uint64_t path = 0;
    double size = 1e300;
};

// One direction of P: the depth of X's surface inside Y, X's points mapped into Y's frame
// by (R, t). Accumulates the separation of patches proven outside Y.
class SurfaceInside {
public:
    CADMATE_HD SurfaceInside(const GeomView& X, const GeomView& Y, const M3& R, V3 t, const PairTolerance& tol)
        : X_(X), Y_(Y), R_(R), t_(t), tol_(tol), deadline_{tol.deadline_ns} {}

    // true: some surface point of X is deeper than eps inside Y (depth in `depth`).
    CADMATE_HD bool run() { return run_from(PairEntry{}); }

    // The walk from one entry (the whole walk from the root entry; a piece of it from an entry
    // of expand()).
    CADMATE_HD bool run_from(PairEntry from) {
        if (X_.num_tri == 0 || Y_.num_tri == 0) return false;
        if (from.prim != UINT32_MAX) {
            const SubTriangle t = entry_triangle(from);
            return patch(t.a, t.b, t.c, t.sep_only, t.level);
        }
        // Node entries only below the start (12 bytes a level, not PairEntry's 40: the GPU's
        // threads keep this stack in local memory).
        struct NodeEntry {
            uint32_t node, hint, sep_only;
        };
        NodeEntry stack[kBvhStack];
        int sp = 0;
        stack[sp++] = NodeEntry{from.node, from.hint, from.sep_only};
        while (sp > 0) {
            if (deadline_.check()) return false;
            const NodeEntry top = stack[--sp];
            PairEntry e;
            e.node = top.node, e.hint = top.hint, e.sep_only = top.sep_only;
            const BvhNode& n = X_.nodes[e.node];
            if (n.leaf()) {
                if (leaf(n, e)) return true;
                if (aborted()) return false;
                continue;
            }
            PairEntry kept[2];
            int nk = 0;
            if (children(n, e, kept, &nk)) return true;
            for (int k = 0; k < nk && sp < kBvhStack; ++k) stack[sp++] = NodeEntry{kept[k].node, kept[k].hint, kept[k].sep_only};
        }
        return false;
    }

    // Splits the walk into pieces for threads that run apart (the GPU's): out[0..*count) are
    // entries in the order the walk pops them, each the root of a subtree the walk visits
    // whole before the next, found by opening the largest entry walked for depth (not
    // separation alone): an inner node into its children, a leaf into its triangles, a
    // triangle into its halves, until `want` such entries are pending (or none can be opened,
    // or `cap` would be passed). The walk's verdict is then: the first piece (in order) whose
    // run_from finds a depth above eps, else the expansion's own hit (returned true, `depth`
    // set: an opened entry found one, and every entry the walk would pop after it is
    // dropped), else clear. The pair test's verdicts and depths do not depend on the walk's
    // state (docs/collisions.md "Split walks"), so each piece may start from a fresh object:
    // the result is run()'s, bit for bit; the clearance (contact, separation) is the union of
    // the pieces' and the expansion's.
    CADMATE_HD bool openable(const PairEntry& e) const {
        if (e.prim != UINT32_MAX) return e.level < kMaxSplitLevel;
        return !X_.nodes[e.node].leaf() || X_.nodes[e.node].count <= 4;  // (made[] holds 4)
    }

    CADMATE_HD bool expand(uint32_t want, PairEntry* out, uint32_t cap, uint32_t* count) {
        *count = 0;
        if (X_.num_tri == 0 || Y_.num_tri == 0 || cap == 0) return false;
        out[(*count)++] = PairEntry{};
        for (;;) {
            uint32_t walked = 0, open = UINT32_MAX;
            for (uint32_t i = 0; i < *count; ++i) {
                if (out[i].sep_only) continue;
                ++walked;
                if (openable(out[i]) && (open == UINT32_MAX || out[i].size > out[open].size)) open = i;
            }
            if (walked >= want || open == UINT32_MAX) return false;
            const PairEntry e = out[open];
            PairEntry made[4];
            int nm = 0;
            if (e.prim != UINT32_MAX) {
                const SubTriangle t = entry_triangle(e);
                const int verdict = triangle(t.a, t.b, t.c, t.level);
                if (verdict > 0) {  // (e is walked for depth)
                    *count = open;  // the walk pops the entries after it only later
                    return true;
                }
                if (verdict != 0) {
                    SubTriangle first, second;
                    bisect(t, verdict == kSplitForSeparation, &first, &second);
                    const uint32_t sep = verdict == kSplitForSeparation ? 1u : 0u;
                    made[nm++] = PairEntry{e.node, e.hint, sep, e.prim, e.level + 1, e.path, triangle_size(second)};
                    made[nm++] = PairEntry{e.node, e.hint, sep, e.prim, e.level + 1, e.path | (uint64_t(1) << e.level),
                                           triangle_size(first)};
                }
            } else if (X_.nodes[e.node].leaf()) {
                const BvhNode& n = X_.nodes[e.node];
                if (!leaf_cleared_whole(n, e))
                    for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                        made[nm++] = PairEntry{e.node, e.hint, 0, i, 0, 0, triangle_size(leaf_triangle(i, false))};
                    }
            } else {
                PairEntry kept[2];
                int nk = 0;
                if (children(X_.nodes[e.node], e, kept, &nk)) {
                    *count = open;
                    return true;
                }
                // The walk pushes kept[0], kept[1] and pops them in reverse.
                for (int k = nk; k-- > 0;) made[nm++] = kept[k];
            }
            if (*count - 1 + uint32_t(nm) > cap) return false;  // (the opened entry's work is repeated by its piece)
            // The entries after the opened one move by nm - 1.
            const uint32_t tail = *count - open - 1;
            if (nm == 0)
                for (uint32_t k = 0; k < tail; ++k) out[open + k] = out[open + 1 + k];
            else
                for (uint32_t k = tail; k-- > 0;) out[open + uint32_t(nm) + k] = out[open + 1 + k];
            for (int k = 0; k < nm; ++k) out[open + k] = made[k];
            *count = *count - 1 + uint32_t(nm);
        }
    }

    double depth = 0;
    // tol.deadline_ns passed: run() gave up, nothing here holds.
    CADMATE_HD bool aborted() const { return deadline_.passed; }
    double separation = 1e300;  // min distance to Y's surface over patches proven outside Y
    bool contact = false;       // some patch was cleared by an upper bound, not by being outside
    double nearest = 1e300;     // smallest distance to Y's surface seen at a point of X's surface
    uint64_t patches = 0;

private:
    struct SubTriangle {
        V3 a, b, c;
        int level;
        bool sep_only;
    };

    CADMATE_HD V3 map(V3 p) const { return R_ * p + t_; }

    // A leaf popped: the whole leaf's free-space certificates, else its triangles. true: a
    // collision (never below a separation-only entry).
    CADMATE_HD bool leaf(const BvhNode& n, const PairEntry& e) {
        if (leaf_cleared_whole(n, e)) return false;
        for (uint32_t i = n.first; i < n.first + n.count; ++i) {
            const SubTriangle t = leaf_triangle(i, e.sep_only != 0);
            if (patch(t.a, t.b, t.c, t.sep_only)) return true;
            if (aborted()) return false;
        }
        return false;
    }

    // The whole-leaf certificates (clear only: every triangle of the leaf then lies outside
    // Y or within eps + delta of free space): true when one holds.
    CADMATE_HD bool leaf_cleared_whole(const BvhNode& n, const PairEntry& e) {
        // Whole leaf first: if all its vertices lie in certified free space, so does
        // their convex hull, which holds every triangle of the leaf.
        V3 pts[24];
        int np = 0;
        V3 centre{0, 0, 0};
        for (uint32_t i = n.first; i < n.first + n.count && np + 3 <= 24; ++i)
            for (int k = 0; k < 3; ++k) centre += (pts[np++] = map(vert(X_, X_.prims[i], k)));
        if (Y_.integer_winding && !separation_wanted() && n.count > 1 && np == int(3 * n.count) &&
            leaf_outside(n, pts, e.hint)) {
            ++patches;
            contact = true;
            return true;
        }
        // (A Y of integer winding number has the cheaper disjointness certificates.)
        if (!Y_.integer_winding && n.count > 1 && np == int(3 * n.count)) {
            centre = centre / double(np);
            double rho = 0;
            for (int k = 0; k < np; ++k) rho = dmax(rho, norm(pts[k] - centre));
            ++patches;
            // Only for leaves in contact: a leaf clear of Y goes to its triangles, which
            // then record a separation for the clearance.
            const bool touching = closest_point(Y_, centre, tol_.eps).dist <= tol_.eps;
            if (touching && free_space(pts, np, centre, rho)) {
                contact = true;
                return true;
            }
        }
        return false;
    }

    // An inner node popped: its children's ball tests, in order. true: a collision (never
    // below a separation-only entry); else kept[0..*nk) are the children to walk, in the
    // order the walk pushes them.
    CADMATE_HD bool children(const BvhNode& n, const PairEntry& e, PairEntry kept[2], int* nk) {
        *nk = 0;
        for (uint32_t c = n.first; c < n.first + 2; ++c) {
            const BvhNode& ch = X_.nodes[c];
            const V3 lo{ch.lo[0], ch.lo[1], ch.lo[2]}, hi{ch.hi[0], ch.hi[1], ch.hi[2]};
            const V3 centre = map(0.5 * (lo + hi));
            const double rho = 0.5 * norm(hi - lo);
            uint32_t nearest_tri = e.hint;
            const int verdict = node(centre, rho, &nearest_tri);
            if (verdict > 0) {
                if (!e.sep_only) return true;
                contact = true;  // below a bound's clearance: contact
                continue;
            }
            if (verdict == 0 || verdict == kSplitForSeparation)
                kept[(*nk)++] = PairEntry{c, nearest_tri, (e.sep_only || verdict == kSplitForSeparation) ? 1u : 0u,
                                          UINT32_MAX, 0, 0, rho};
        }
        return false;
    }

    // A node (or, on a Y whose winding number is not an integer, a patch) far from Y's surface (d > eps) whose
    // ball still reaches it is split rather than cleared by a bound only when that can raise the
    // sweep's clearance enough to skip poses: its separation bound d - rho is below the goal.
    // The rules depend only on the pose and the tolerances, so dense and skipping sweeps, which
    // pass the same step, get the same verdicts.
    CADMATE_HD bool refine_separation(double d, double rho) const {
        if (!separation_wanted() || d <= tol_.eps || rho >= 8 * d) return false;
        return d - rho < dmin(separation_goal(), 0.5 * nearest);
    }
    // The separation matters only before any contact, and only while no point of X seen so far
    // is nearer than one step's worth of clearance (then no pose can be skipped anyway).
    CADMATE_HD bool separation_wanted() const {
        return !contact && tol_.step > 0 && nearest > tol_.step - (tol_.eps - tol_.delta);
    }
    // Separation worth proving: enough clearance for a few steps.
    CADMATE_HD double separation_goal() const { return kClearanceSteps * tol_.step - (tol_.eps - tol_.delta); }

    // Closest point of Y's surface to x: capped at the patch's reach first, and uncapped only
    // when nothing is that near (the far verdict needs the true distance and inside-ness).
    // The same two queries whatever the walk's state, so that the answer (ties between
    // equidistant triangles included) is a function of x and reach alone.
    CADMATE_HD Hit closest(V3 x, double reach) const {
        const Hit near = closest_point(Y_, x, reach);
        if (near.tri != UINT32_MAX) return near;
        return closest_point(Y_, x);
    }

    // Once a patch is in contact the test's outcome is only whether some surface point of X is
    // deeper than eps, and which one is found first (the clearance is 0 whatever the
    // separation). A patch in the box [lo, hi] that lies outside Y's bounding box is outside Y
    // (integer winding: 0 off the box) and can never be that point: it is clear, as the full
    // test would find (its centre's side, or its pieces', every one outside), without the
    // closest-point query that finds it far (on a long part's faces, most of its pieces).
    CADMATE_HD bool outside_y_box(V3 lo, V3 hi) const {
        constexpr double kGap = 1e-9;  // rounding of the mapped points, << eps
        return contact && Y_.integer_winding && boxes_apart(lo, hi, Y_.box_lo, Y_.box_hi, kGap);
    }

    // Ball test for a BVH node (its centre is not necessarily on X's surface).
    // Returns +1 collide, -1 decided clear, 0 descend, kSplitForSeparation: clear by its bound
    // but descended (separation-only) to refine the separation. *tri: in, a triangle of Y likely near c
    // (the parent's closest, or UINT32_MAX); out, the closest one found (for the children).
    CADMATE_HD int node(V3 c, double rho, uint32_t* tri) {
        ++patches;
        if (outside_y_box(c - v3(rho, rho, rho), c + v3(rho, rho, rho))) return -1;
        // A ball of radius >= eps + delta that holds a point of Y's surface is split whatever
        // the exact distance d <= rho (no bound below can decide it: d + rho >= eps + delta,
        // d > rho fails), so one point-triangle distance to the hint replaces the closest-
        // point query. The closest query's d is the least of the same distances, so d <= rho
        // there too: the verdict is the query's, bit for bit.
        if (*tri != UINT32_MAX && rho >= tol_.eps + tol_.delta &&
            point_triangle_distance(c, vert(Y_, *tri, 0), vert(Y_, *tri, 1), vert(Y_, *tri, 2)) <= rho)
            return 0;
        const double reach = rho + tol_.eps + tol_.delta;
        const Hit hit = closest(c, reach);
        if (hit.tri != UINT32_MAX) *tri = hit.tri;
        const double d = hit.dist;
        if (d > rho) {
            // The ball does not reach Y's surface: wholly inside or outside (on an open Y only
            // where the gradient bound keeps it off the 0.5 level set; else the children decide).
            const Winding w = Y_.integer_winding ? Winding{inside_given_closest(Y_, c, hit) ? 1.0 : 0.0}
                                                 : Winding{winding_number(Y_, c)};
            const int side = off_surface_ball_side(Y_, w, c, rho, d);
            if (side < 0) {
                record_separation(c, rho, d - rho, w);
                return -1;
            }
            if (side > 0 && d - rho > tol_.eps) {
                depth = d - rho;
                return +1;
            }
        }
        const bool bound_clear = d + rho < tol_.eps + tol_.delta;
        if (refine_separation(d, rho)) return bound_clear ? kSplitForSeparation : 0;
        if (bound_clear) {
            contact = true;
            return -1;
        }
        return 0;
    }

    // A triangle of X (in Y's frame) and its longest-edge bisections, depth first in the
    // order a recursion would take (first half, then second half).
    // sep_only: below a separation-only entry (a depth found is contact, not a collision).
    CADMATE_HD bool patch(V3 a, V3 b, V3 c, bool sep_only, int level = 0) {
        SubTriangle stack[kPatchStack];
        int sp = 0;
        stack[sp++] = SubTriangle{a, b, c, level, sep_only};
        while (sp > 0) {
            if (deadline_.check()) return false;
            const SubTriangle s = stack[--sp];
            const int verdict = triangle(s.a, s.b, s.c, s.level);
            if (verdict > 0) {
                if (!s.sep_only) return true;
                contact = true;
                continue;
            }
            if (verdict == 0) continue;
            const bool child_sep_only = s.sep_only || verdict == kSplitForSeparation;
            if (sp + 2 > kPatchStack) {  // cannot happen: levels stop at 41
                contact = true;
                continue;
            }
            bisect(s, child_sep_only, &stack[sp], &stack[sp + 1]);
            sp += 2;
        }
        return false;
    }

    // Longest-edge bisection of s: *pushed_first, then *popped_first (the half the walk
    // visits first), one level down.
    CADMATE_HD static void bisect(const SubTriangle& s, bool sep_only, SubTriangle* pushed_first,
                                  SubTriangle* popped_first) {
        const double ab = norm2(s.a - s.b), bc = norm2(s.b - s.c), ca = norm2(s.c - s.a);
        const int l = s.level + 1;
        if (ab >= bc && ab >= ca) {
            const V3 m = 0.5 * (s.a + s.b);
            *pushed_first = SubTriangle{m, s.b, s.c, l, sep_only};
            *popped_first = SubTriangle{s.a, m, s.c, l, sep_only};
        } else if (bc >= ca) {
            const V3 m = 0.5 * (s.b + s.c);
            *pushed_first = SubTriangle{m, s.c, s.a, l, sep_only};
            *popped_first = SubTriangle{s.b, m, s.a, l, sep_only};
        } else {
            const V3 m = 0.5 * (s.c + s.a);
            *pushed_first = SubTriangle{m, s.a, s.b, l, sep_only};
            *popped_first = SubTriangle{s.c, m, s.b, l, sep_only};
        }
    }

    // The triangle at position i of X's prims, in Y's frame, unsplit.
    CADMATE_HD SubTriangle leaf_triangle(uint32_t i, bool sep_only) const {
        const uint32_t tr = X_.prims[i];
        return SubTriangle{map(vert(X_, tr, 0)), map(vert(X_, tr, 1)), map(vert(X_, tr, 2)), 0, sep_only};
    }

    // The (sub)triangle of a triangle entry, in Y's frame: the same bisections as the walk's.
    CADMATE_HD SubTriangle entry_triangle(const PairEntry& e) const {
        SubTriangle s = leaf_triangle(e.prim, e.sep_only != 0);
        for (uint32_t k = 0; k < e.level; ++k) {
            SubTriangle first, second;
            bisect(s, s.sep_only, &first, &second);
            s = ((e.path >> k) & 1) ? first : second;
        }
        return s;
    }

    CADMATE_HD static double triangle_size(const SubTriangle& s) {
        const V3 g = (s.a + s.b + s.c) / 3.0;
        return sqrt(dmax3(norm2(s.a - g), norm2(s.b - g), norm2(s.c - g)));
    }

    // Patch test for a (sub)triangle of X, already in Y's frame.
    // Returns +1 collide, 0 clear, -1 split.
    CADMATE_HD int triangle(V3 a, V3 b, V3 c, int level) {
        ++patches;
        if (outside_y_box(vmin(a, vmin(b, c)), vmax(a, vmax(b, c)))) return 0;
        const V3 g = (a + b + c) / 3.0;
        const double rho = sqrt(dmax3(norm2(a - g), norm2(b - g), norm2(c - g)));
        const double reach = rho + tol_.eps + tol_.delta;
        const Hit hit = closest(g, reach);
        const double d = hit.dist;
        // On a Y whose winding number is not an integer, inside-ness is the winding number's
        // (Y is not closed): keep its value w_g for the gradient-bound certificates below.
        // Where g's side alone decides (a depth above eps) and the hierarchical value is
        // within its error of 0.5, the exact one; elsewhere every certificate that reads g's
        // side also asks the bound with w_g's error, so the hierarchical value serves.
        Winding w_g;
        bool g_inside;
        if (Y_.integer_winding) {
            g_inside = inside_given_closest(Y_, g, hit);
        } else {
            w_g = Winding{winding_number(Y_, g)};
            if (d > tol_.eps && fabs(w_g.w - 0.5) < w_g.err) w_g = exact_winding(Y_, g, w_g.w);
            g_inside = w_g.inside();
        }
        // Open Y: whether the gradient bound keeps the patch's ball off the 0.5 level set (the
        // side, the separation and the centre-depth bound below ask; computed once, when first
        // asked, and again once w_g is made exact).
        int ball_outside = -1;
        const auto g_ball_outside = [&] {
            if (ball_outside < 0)
                ball_outside = d > rho ? off_surface_ball_side(Y_, w_g, g, rho, d) < 0
                                       : off_surface_ball_outside(w_g, rho, winding_change_bound(Y_, g, rho));
            return ball_outside == 1;
        };
        // The verdicts g's side gives alone (asked again below once w_g is made exact): g is on
        // X's surface, so inside its depth is exact; a patch that does not reach Y's surface is
        // all on g's side (on an open Y, where the gradient bound keeps it off the level set;
        // else the bounds below, then a split).
        const auto decided_by_g_side = [&](int* verdict) {
            if (g_inside && d > tol_.eps) {
                depth = d;
                *verdict = +1;
                return true;
            }
            if (d > rho && !g_inside && (Y_.integer_winding || g_ball_outside())) {
                record_separation(g, rho, d - rho, w_g);
                *verdict = 0;
                return true;
            }
            return false;
        };
        int verdict = 0;
        if (decided_by_g_side(&verdict)) return verdict;
        nearest = dmin(nearest, d);
        bool refine = false;
        if (!g_inside && separation_wanted() && (Y_.integer_winding || g_ball_outside())) {
            // Exact distance to Y's surface (capped at the goal): a positive one proves the
            // patch disjoint from the surface, hence outside like g (on a Y whose winding
            // number is not an integer, by the gradient bound just checked), and is its
            // separation.
            const double sep = surface_distance_to_triangle(Y_, a, b, c, separation_goal(), kSeparationTau);
            if (sep > 0) {
                record_separation(g, rho, sep, w_g);
                return 0;
            }
        } else {
            // Open Y: a patch off the surface whose separation is worth refining is split for
            // it, but only where the tests below clear it (then its pieces go separation-only),
            // so that its verdict does not depend on whether the separation is wanted.
            refine = !Y_.integer_winding && refine_separation(d, rho);
        }
        if (rho <= kCertifyRadius * tol_.eps && certified_clear(a, b, c, g, rho, d, hit.tri, g_inside, w_g, g_ball_outside)) {
            if (refine) return kSplitForSeparation;
            contact = true;
            return 0;
        }
        if (!Y_.integer_winding && d > rho && !g_inside && !w_g.exact()) {
            // Open Y, a patch off the surface whose side the hierarchical winding number left
            // open: ask the exact one before splitting.
            w_g = exact_winding(Y_, g, w_g.w);
            g_inside = w_g.inside();
            ball_outside = -1;
            if (decided_by_g_side(&verdict)) return verdict;
        }
        if (rho < tol_.delta || level > 40) {
            // On a Y of integer winding number not reached for rho < delta (then
            // d + rho >= eps + delta forces d > rho and a verdict above); kept as a guard
            // against pathological recursion. On an open Y the floor of the 0.5 level set's
            // resolution: a patch this small whose centre is outside (by the exact winding
            // number) and whose ball the gradient bound cannot keep off the level set is clear
            // (what it can miss is an inside sliver of X's surface narrower than delta).
            contact = true;
            return 0;
        }
        return -1;
    }

    // The contact certificates of triangle(): true when the patch (a, b, c) (centre g on X's
    // surface, radius rho, d from Y's surface, nearest triangle `tri`) is proven no deeper
    // than eps + delta anywhere. g_ball_outside: whether the gradient bound keeps the ball off
    // the 0.5 level set (open Y; computed on first use). Any one proof clears the patch and
    // they change nothing but scratch, so the verdict is the same in any order: cheapest and
    // likeliest first (the ball bound needs no lists; on a pressed wall the convex free-space
    // bound is what succeeds, after the depth-0 certificates and the flat region failed).
    template <class BallOutside>
    CADMATE_HD bool certified_clear(V3 a, V3 b, V3 c, V3 g, double rho, double d, uint32_t tri, bool g_inside, Winding w_g,
                                    const BallOutside& g_ball_outside) {
        const double clear_below = tol_.eps + tol_.delta;
        // The ball bound. On a Y of integer winding number the inside region ends at the
        // surface, so a patch whose centre is outside reaches no deeper than rho: an inside
        // point p of the ball is cut off from g by the surface at some q on the segment g p,
        // and |p - q| <= rho. Elsewhere the same holds where the gradient bound keeps every
        // point of the ball that the segment from g reaches without crossing the surface
        // outside (worth its cost only where the bound decides). Else d + rho.
        const bool centre_bound =
            !g_inside && (Y_.integer_winding || (d + rho >= clear_below && rho < clear_below && g_ball_outside()));
        if ((centre_bound ? 0.0 : d) + rho < clear_below) return true;
        const V3 pts[3] = {a, b, c};
        list_near(g, rho);
        // A patch pressed into Y's curved wall (a shaft offset into its bore): no single flat
        // region is near all of it, but the free space in front of the wall is convex.
        if (Y_.integer_winding && free_space_depth_bound(pts, 3) < clear_below) return true;
        if (outside_certificate(a, b, c, g, rho, g_inside, w_g)) return true;
        if (near_complete_ && free_space_certificate(pts, 3, g)) return true;
        // The distance to the single flat region of Y nearest g (convex, so its max over the
        // patch is at a vertex; any part of Y's surface bounds the depth, so a list cut short
        // by its cap still serves).
        planar_region(Y_, tri, near_, near_count_, region_);
        return region_.valid && dmax3(distance_to_region(region_, a), distance_to_region(region_, b),
                                      distance_to_region(region_, c)) < clear_below;
    }

    // Records s, the separation from Y's surface of a ball (c, rho) proven outside Y (w: the
    // winding number at c). On an open Y the clearance (s + eps - delta) must also keep the
    // moved ball off the winding number's 0.5 level set where it spans a hole, which a motion
    // can reach without meeting the surface: the gradient bound over the ball the motion
    // sweeps. Halved four times when it fails, then 0 (the margin's motion alone); none: no
    // clearance (contact). Once in contact the separation is not used.
    CADMATE_HD void record_separation(V3 c, double rho, double s, Winding w) {
        if (Y_.integer_winding) {
            separation = dmin(separation, s);
            return;
        }
        if (contact) return;
        const double margin = tol_.eps - tol_.delta;
        for (double t = s;; t = t > s / 16 ? 0.5 * t : 0.0) {
            if (off_surface_ball_outside(w, rho + t + margin, winding_change_bound(Y_, c, rho + t + margin))) {
                separation = dmin(separation, t);
                return;
            }
            if (t == 0) break;
        }
        contact = true;
    }

    // Touch list of one triangle appended to touching_; false when the cap is exceeded.
    CADMATE_HD bool touching(V3 a, V3 b, V3 c, uint32_t max_count) {
        return triangles_touching(Y_, a, b, c, kSeparationTau, touching_, &touching_count_, max_count);
    }

    // The common way out of the touched triangles (hd::lean_direction).
    CADMATE_HD bool shift_direction(V3* dir) const {
        return lean_direction(touching_count_, [&](uint32_t i) { return Y_.normal[touching_[i]]; }, dir);
    }

    // Outside certificate. A patch (a, b, c) (centre g, radius rho) that meets none of Y's
    // triangles lies in one piece of space off Y's surface. On a Y of integer winding number
    // the winding number is constant there: g outside puts the whole patch outside. Elsewhere
    // it changes by at most rho times the gradient bound along the segment from g to any point
    // of the patch, which crosses no surface: off_surface_ball_outside at g (w_g its winding
    // number) does the same. A patch that only touches Y is moved by v, |v| = kShift * eps,
    // away from the triangles it touches; if the moved patch meets none and is outside, every
    // point p of the patch is within |v| of a point p + v outside Y, so its depth is at most
    // |v| < eps + delta: on an integer Y the depth is 1-Lipschitz; elsewhere p is outside too
    // unless the segment from p to p + v crosses the surface (then dist(p, dY) <= |v|), when
    // the bound holds over the moved patch's ball grown by |v|. Either way the patch is clear.
    CADMATE_HD bool outside_certificate(V3 a, V3 b, V3 c, V3 g, double rho, bool g_inside, Winding w_g) {
        // One gradient bound for both balls: (g + v, rho + |v|) lies in (g, rho + 2 |v|). Computed
        // first, since a ball that reaches Y's boundary (or changes too fast) makes listing
        // the touched triangles pointless.
        double grad = 0;
        if (!Y_.integer_winding) {
            grad = winding_gradient_bound(Y_, g, rho + 2 * kShift * tol_.eps);
            if (!off_surface_ball_outside(0.0, rho, grad)) return false;
        }
        touching_count_ = 0;
        if (!touching(a, b, c, kMaxTouching)) return false;
        if (touching_count_ == 0) return !g_inside && (Y_.integer_winding || off_surface_ball_outside(w_g, rho, grad));
        V3 n;
        if (!shift_direction(&n)) return false;
        const V3 v = (kShift * tol_.eps) * n;
        const uint32_t near_tri = touching_[0];
        touching_count_ = 0;
        if (!touching(a + v, b + v, c + v, 0)) return false;
        if (!Y_.integer_winding) return off_surface_ball_outside(winding_number(Y_, g + v), rho + kShift * tol_.eps, grad);
        const V3 pts[3] = {a, b, c};
        return !moved_patch_inside(Y_, pts, 3, v, near_tri);
    }

    // outside_certificate for a whole leaf at once (its triangles, mapped, in pts): when the
    // leaf's triangles are connected through shared vertices, surface-disjoint triangles (or
    // the leaf shifted by one common v) share one side of Y, so a single inside-ness query
    // decides the whole leaf. `hint`: a triangle of Y near the leaf (its parent's closest).
    CADMATE_HD bool leaf_outside(const BvhNode& n, const V3* pts, uint32_t hint) {
        const uint32_t count = n.count;
        uint32_t groups[8];  // count <= 8: the caller's points hold 3 * count <= 24
        if (connected_groups(X_, X_.prims + n.first, count, groups) != 1) return false;
        const V3 g = (pts[0] + pts[1] + pts[2]) / 3.0;
        // The shift is a proof for any direction (the moved leaf is disjoint from Y and
        // outside: every point of the leaf is within eps of a point outside Y). Try the nearby
        // triangle's outward normal first: on a flush face or a hole wall it is the way out,
        // and it saves listing the touched triangles, the dearest step (every axis of the
        // separating-axis test runs for a touching pair). Only when it fails, the normal sum
        // of the touched triangles below.
        if (hint != UINT32_MAX && !is_zero(Y_.normal[hint]) && shifted_leaf_outside(count, pts, Y_.normal[hint], hint))
            return true;
        touching_count_ = 0;
        for (uint32_t i = 0; i < count; ++i)
            if (!touching(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], kMaxTouching)) return false;
        if (touching_count_ == 0) return !inside(Y_, g);
        V3 dir;
        if (!shift_direction(&dir)) return false;
        return shifted_leaf_outside(count, pts, dir, touching_[0]);
    }

    // The leaf's `count` triangles moved by kShift * eps along the unit `dir` meet no triangle
    // of Y, and the moved leaf is outside Y (one point of it decides).
    CADMATE_HD bool shifted_leaf_outside(uint32_t count, const V3* pts, V3 dir, uint32_t hint) {
        const V3 v = (kShift * tol_.eps) * dir;
        for (uint32_t i = 0; i < count; ++i) {
            touching_count_ = 0;
            if (!touching(pts[3 * i] + v, pts[3 * i + 1] + v, pts[3 * i + 2] + v, 0)) return false;
        }
        return !moved_patch_inside(Y_, pts, int(3 * count), v, hint);
    }

    // Free-space certificate: S = Y's triangles within reach of the patch; S' = those with
    // every patch point on their outer side. C = ball n (outer half-spaces of S') is convex and
    // holds the patch. If every other triangle of S lies behind some plane of S', no surface of
    // Y enters C's interior, so C's interior is wholly inside or outside Y; one point of it
    // outside Y (winding number) proves the whole patch outside: depth 0 everywhere on it.
    // Fills near_ with S (a prefix of it when S overflows kNearCap: then no certificate).
    CADMATE_HD bool free_space(const V3* pts, int npts, V3 g, double rho) {
        list_near(g, rho);
        return near_complete_ && free_space_certificate(pts, npts, g);
    }

    // near_ = the triangles of Y within rho + eps + delta of g (a prefix when more than
    // kNearCap: then near_complete_ is false and the certificates that need all are not used).
    CADMATE_HD void list_near(V3 g, double rho) {
        near_centre_ = g;
        near_radius_ = rho + tol_.eps + tol_.delta;
        near_complete_ = triangles_within(Y_, g, near_radius_, near_, kNearCap, &near_count_);
    }

    // hd::free_space_depth_bound over the triangles list_near listed (nothing when the list
    // overflowed), with this test's scratch.
    CADMATE_HD double free_space_depth_bound(const V3* pts, int npts) {
        if (!near_complete_) return kNoDepthBound;
        return hd::free_space_depth_bound(Y_, near_, near_count_, near_centre_, near_radius_, pts, npts, tol_.eps + tol_.delta,
                                          facing_, is_facing_, kNearCap);
    }

    CADMATE_HD bool free_space_certificate(const V3* pts, int npts, V3 g) {
        constexpr double kTiny = 1e-6;  // float vertex noise on coplanar faces, << delta
        // First the patch's own plane: if Y's nearby surface is all on the patch's front side,
        // C = ball n (behind the patch) holds no surface of Y; a point just behind decides.
        if (npts == 3) {
            const V3 np = cross(pts[1] - pts[0], pts[2] - pts[0]);
            if (norm(np) > 0) {
                const V3 n = normalized(np);
                bool front = true;
                for (uint32_t i = 0; i < near_count_ && front; ++i)
                    for (int k = 0; k < 3 && front; ++k) front = dot(vert(Y_, near_[i], k) - g, n) >= -kTiny;
                if (front && witness_outside(g - 1e-5 * n, pts, npts)) return true;
            }
        }
        uint32_t facing_count = 0;
        for (uint32_t i = 0; i < near_count_; ++i) {
            is_facing_[i] = 0;
            const uint32_t t = near_[i];
            const V3 n = Y_.normal[t];
            if (is_zero(n)) continue;
            const V3 p0 = vert(Y_, t, 0);
            bool facing = true;
            for (int k = 0; k < npts && facing; ++k) facing = dot(pts[k] - p0, n) >= -kTiny;
            if (facing) {
                facing_[facing_count++] = t;
                is_facing_[i] = 1;
            }
        }
        if (facing_count == 0) return false;
        uint32_t last_behind = 0;
        for (uint32_t i = 0; i < near_count_; ++i) {
            const uint32_t t = near_[i];
            if (is_facing_[i] || is_zero(Y_.normal[t])) continue;
            // Neighbouring triangles tend to hide behind the same plane: try the last one first.
            bool behind_some = false;
            for (uint32_t j = 0; j < facing_count && !behind_some; ++j) {
                const uint32_t fi = (last_behind + j) % facing_count;
                const uint32_t f = facing_[fi];
                const V3 n = Y_.normal[f];
                const V3 p0 = vert(Y_, f, 0);
                bool behind = true;
                for (int k = 0; k < 3 && behind; ++k) behind = dot(vert(Y_, t, k) - p0, n) <= kTiny;
                if (behind) {
                    behind_some = true;
                    last_behind = fi;
                }
            }
            if (!behind_some) return false;
        }
        // A witness point strictly inside C: g itself, or g nudged off a plane it lies on.
        V3 y = g;
        double slack = 1e300;
        for (uint32_t j = 0; j < facing_count; ++j) {
            const uint32_t f = facing_[j];
            slack = dmin(slack, dot(g - vert(Y_, f, 0), Y_.normal[f]));
        }
        if (slack <= 1e-5) {
            V3 nsum{0, 0, 0};
            for (uint32_t j = 0; j < facing_count; ++j) nsum += Y_.normal[facing_[j]];
            if (norm(nsum) < 1e-9) return false;
            y = g + 1e-5 * normalized(nsum);
        }
        for (uint32_t j = 0; j < facing_count; ++j) {
            const uint32_t f = facing_[j];
            if (dot(y - vert(Y_, f, 0), Y_.normal[f]) <= 0) return false;
        }
        return witness_outside(y, pts, npts);
    }

    // The free-space certificate's last step: y, in the convex region C that holds the patch
    // and no surface of Y, is outside, so all of C is. On an open Y, C's points are joined to y
    // by segments that meet no surface, so the gradient bound over the ball around y that
    // holds the patch must keep them off the 0.5 level set too.
    CADMATE_HD bool witness_outside(V3 y, const V3* pts, int npts) const {
        if (Y_.integer_winding) return !inside(Y_, y);
        double r = 0;
        for (int k = 0; k < npts; ++k) r = dmax(r, norm(pts[k] - y));
        return off_surface_ball_outside(Winding{winding_number(Y_, y)}, r, winding_change_bound(Y_, y, r));
    }

    uint32_t near_[kNearCap], facing_[kNearCap], touching_[kMaxTouching];
    uint8_t is_facing_[kNearCap];
    uint32_t near_count_ = 0, touching_count_ = 0;
    bool near_complete_ = false;  // near_ holds every triangle of Y within near_radius_ of near_centre_
    V3 near_centre_{0, 0, 0};
    double near_radius_ = 0;
    PlanarRegion region_;
    const GeomView& X_;
    const GeomView& Y_;
    M3 R_;
    V3 t_;
    PairTolerance tol_;
    Deadline deadline_;  // tol_.deadline_ns's
};

// World-frame box of a part's local box under T, and the gap between two boxes.
CADMATE_HD void world_box(const GeomView& g, const Rigid& T, V3* lo, V3* hi) {
    *lo = v3(1e300, 1e300, 1e300);
    *hi = v3(-1e300, -1e300, -1e300);
    for (int c = 0; c < 8; ++c) {
        const V3 corner{(c & 1) ? g.box_hi.x : g.box_lo.x, (c & 2) ? g.box_hi.y : g.box_lo.y,
                        (c & 4) ? g.box_hi.z : g.box_lo.z};
        const V3 p = apply(T, corner);
        *lo = vmin(*lo, p);
        *hi = vmax(*hi, p);
    }
}

CADMATE_HD double box_gap(V3 alo, V3 ahi, V3 blo, V3 bhi) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
        const double e = dmax3(0.0, alo[k] - bhi[k], blo[k] - ahi[k]);
        d2 += e * e;
    }
    return sqrt(d2);
}

// D: deep points of X probed inside Y. true when a shared depth above eps is found.
CADMATE_HD bool probe_deep(const GeomView& X, const GeomView& Y, const M3& R, V3 t, const PairTolerance& tol,
                           bool* contained, PairResult& res) {
    for (uint32_t i = 0; i < X.num_deep; ++i) {
        const Deep dp = X.deep[i];
        const V3 y = R * dp.p + t;
        // A closed surface encloses nothing outside its box (winding number 0 there).
        if (Y.closed && (y.x < Y.box_lo.x || y.y < Y.box_lo.y || y.z < Y.box_lo.z || y.x > Y.box_hi.x ||
                         y.y > Y.box_hi.y || y.z > Y.box_hi.z))
            continue;
        // On a closed Y one closest-point query serves both inside-ness and the depth.
        if (!Y.closed && !resolved_winding(Y, y).inside()) continue;
        const Hit hit = closest_point(Y, y);
        if (Y.closed && !inside_given_closest(Y, y, hit)) continue;
        *contained = true;
        const double dy = hit.dist;
        const double shared = dmin(dp.depth, dy);
        if (shared > tol.eps) {
            res.collide = true;
            res.depth = dmax(res.depth, shared);
            return true;
        }
    }
    return false;
}

// The relative transforms of a pair: A-local -> B-local and back.
struct PairFrames {
    M3 R_ab, R_ba;
    V3 t_ab, t_ba;
};

// What test_pair decides before looking at the surfaces: the broad phase (boxes apart: clear,
// with that clearance) and D's probes (a shared depth above eps: collide). true when decided.
// `contained`: some deep point of one part lies inside the other.
CADMATE_HD bool pair_prelude(const GeomView& A, const Rigid& TA, const GeomView& B, const Rigid& TB,
                             const PairTolerance& tol, PairFrames* f, bool* contained, PairResult& res) {
    // Broad phase: boxes apart -> the surfaces are at least that far apart.
    V3 alo, ahi, blo, bhi;
    world_box(A, TA, &alo, &ahi);
    world_box(B, TB, &blo, &bhi);
    const double gap = box_gap(alo, ahi, blo, bhi);
    if (gap > 0) {
        res.clearance = gap + (tol.eps - tol.delta);
        return true;
    }
    const M3 RBt = transpose(TB.R);
    f->R_ab = RBt * TA.R;
    f->t_ab = RBt * (TA.t - TB.t);
    f->R_ba = transpose(f->R_ab);
    f->t_ba = -(f->R_ba * f->t_ab);
    *contained = false;
    return probe_deep(A, B, f->R_ab, f->t_ab, tol, contained, res) ||
           probe_deep(B, A, f->R_ba, f->t_ba, tol, contained, res);
}

// test_pair's verdict at a pose where every surface point of each part is already proven no
// deeper than eps in the other (the CPU sweep's chunk certificates): then the surfaces' part
// of the test can only clear (its lower bounds are depths of surface points), so the verdict
// is the prelude's, or clear. Collision flag and depth are test_pair's bit for bit; the
// clearance is 0 where test_pair may prove more (a smaller clearance only tests more poses).
CADMATE_HD PairResult test_pair_shallow_surfaces(const GeomView& A, const Rigid& TA, const GeomView& B,
                                                 const Rigid& TB, const PairTolerance& tol) {
    PairResult res;
    PairFrames f;
    bool contained = false;
    pair_prelude(A, TA, B, TB, tol, &f, &contained, res);
    return res;
}

// One direction of P for a pair's frames: 0, A's surface in B; 1, B's surface in A.
CADMATE_HD SurfaceInside surface_inside(const GeomView& A, const GeomView& B, const PairFrames& f,
                                       const PairTolerance& tol, int direction) {
    return direction == 0 ? SurfaceInside(A, B, f.R_ab, f.t_ab, tol) : SurfaceInside(B, A, f.R_ba, f.t_ba, tol);
}

// A at pose TA, B at pose TB (part-local -> world).
CADMATE_HD PairResult test_pair(const GeomView& A, const Rigid& TA, const GeomView& B, const Rigid& TB,
                                const PairTolerance& tol) {
    PairResult res;
    const double margin = tol.eps - tol.delta;  // how far surfaces may move into each other and stay clear
    PairFrames f;
    bool contained = false;
    if (pair_prelude(A, TA, B, TB, tol, &f, &contained, res)) return res;
    // P, both directions (one scratch object alive at a time: they are a few KB each).
    bool contact = contained;
    double sep = 1e300;
    for (int direction = 0; direction < 2; ++direction) {
        SurfaceInside s = surface_inside(A, B, f, tol, direction);
        // A contact already found (a deep point held, or the first direction's) makes the
        // clearance 0 whatever this direction finds: it need not refine separations (its
        // verdict can differ from a fresh start's only where max(P, D) is within delta of eps,
        // where SPEC 5 allows either).
        s.contact = contact;
        const bool hit = s.run();
        res.patches += s.patches;
        if (s.aborted()) {
            res.aborted = true;
            return res;
        }
        if (hit) {
            res.collide = true;
            res.depth = s.depth;
            return res;
        }
        contact = contact || s.contact;
        sep = dmin(sep, s.separation);
    }

    // Conservative advancement: only when every patch of both surfaces was proven outside the
    // other part (no contact) and neither part holds the other, the solids are apart by at
    // least `sep`; moving by less than sep + eps - delta keeps max(P, D) < eps - delta.
    if (!contact) res.clearance = dmax(0.0, sep) + margin;
    return res;
}

// test_pair split into pieces that run apart (the GPU runs each on its own thread): the
// prelude, then each direction's walk expanded (SurfaceInside::expand) into up to `want`
// pieces. combine_pair_pieces of every piece's run_pair_piece is test_pair's collision flag and
// depth bit for bit (the walk's verdicts do not depend on its state, so the pieces may start
// fresh); its clearance is sound but may differ from test_pair's (another order refines the
// separation elsewhere), which changes only the poses a sweep skips, never a verdict.
constexpr uint32_t kPairPieceCap = 64;  // entries per direction

struct PairSplit {
    PairFrames f;
    bool decided = false;  // by the prelude: `res` is test_pair's result
    bool contained = false;
    PairResult res;         // decided: the result; else the expansions' patches
    uint32_t count[2] = {0, 0};  // pieces of each direction: out[0..count[0]), out[cap..cap + count[1])
    bool hit[2] = {false, false};  // an expansion's own hit, after all its pieces
    double hit_depth[2] = {0, 0};
    bool contact = false;     // some patch the expansions decided was cleared by a bound
    double separation = 1e300;
};

struct PieceResult {
    bool collide = false, contact = false, aborted = false;
    double depth = 0, separation = 1e300;
    uint64_t patches = 0;
};

// out: 2 * cap entries (direction 0's first, direction 1's from out + cap); want <= cap - 1.
CADMATE_HD void split_pair_test(const GeomView& A, const Rigid& TA, const GeomView& B, const Rigid& TB,
                                const PairTolerance& tol, uint32_t want, uint32_t cap, PairEntry* out, PairSplit* sp) {
    *sp = PairSplit{};
    bool contained = false;
    sp->decided = pair_prelude(A, TA, B, TB, tol, &sp->f, &contained, sp->res);
    sp->contained = contained;
    if (sp->decided) return;
    for (int direction = 0; direction < 2; ++direction) {
        SurfaceInside s = surface_inside(A, B, sp->f, tol, direction);
        s.contact = contained;
        sp->hit[direction] = s.expand(want, out + direction * cap, cap, &sp->count[direction]);
        sp->hit_depth[direction] = s.depth;
        sp->contact = sp->contact || s.contact;
        sp->separation = dmin(sp->separation, s.separation);
        sp->res.patches += s.patches;
    }
}

// One piece of direction `direction` (0: A's surface in B, 1: B's in A), from a fresh walk.
CADMATE_HD PieceResult run_pair_piece(const GeomView& A, const GeomView& B, const PairSplit& sp,
                                      const PairTolerance& tol, int direction, PairEntry e) {
    SurfaceInside s = surface_inside(A, B, sp.f, tol, direction);
    s.contact = sp.contained;
    PieceResult r;
    r.collide = s.run_from(e);
    r.aborted = s.aborted();
    r.depth = s.depth;
    r.contact = s.contact;
    r.separation = s.separation;
    r.patches = s.patches;
    return r;
}

// The pair test's result from its split and its pieces' results (by_direction[d][k] for
// direction d's k-th entry). Only pieces up to the first that collides are read; none of
// those may be aborted.
CADMATE_HD PairResult combine_pair_pieces(const PairSplit& sp, const PieceResult* const by_direction[2],
                                          const PairTolerance& tol) {
    if (sp.decided) return sp.res;
    PairResult res;
    res.patches = sp.res.patches;
    bool contact = sp.contained || sp.contact;
    double sep = sp.separation;
    for (int direction = 0; direction < 2; ++direction) {
        const PieceResult* p = by_direction[direction];
        for (uint32_t k = 0; k < sp.count[direction]; ++k) {
            res.patches += p[k].patches;
            if (p[k].collide) {
                res.collide = true;
                res.depth = p[k].depth;
                return res;
            }
            contact = contact || p[k].contact;
            sep = dmin(sep, p[k].separation);
        }
        if (sp.hit[direction]) {
            res.collide = true;
            res.depth = sp.hit_depth[direction];
            return res;
        }
    }
    if (!contact) res.clearance = dmax(0.0, sep) + (tol.eps - tol.delta);
    return res;
}

// The split test run whole on one thread (the GPU's CPU twin, and the tests' reference that
// the split changes no verdict). want: pieces per direction, 1..kPairPieceCap - 1.
CADMATE_HD PairResult test_pair_split(const GeomView& A, const Rigid& TA, const GeomView& B, const Rigid& TB,
                                      const PairTolerance& tol, uint32_t want) {
    PairEntry out[2 * kPairPieceCap];
    PairSplit sp;
    split_pair_test(A, TA, B, TB, tol, want, kPairPieceCap, out, &sp);
    if (sp.decided) return sp.res;
    PieceResult pieces[2 * kPairPieceCap];
    for (int direction = 0; direction < 2; ++direction)
        for (uint32_t k = 0; k < sp.count[direction]; ++k)
            pieces[direction * kPairPieceCap + k] =
                run_pair_piece(A, B, sp, tol, direction, out[direction * kPairPieceCap + k]);
    const PieceResult* const by_direction[2] = {pieces, pieces + kPairPieceCap};
    return combine_pair_pieces(sp, by_direction, tol);
}

}  // namespace cadmate::hd
