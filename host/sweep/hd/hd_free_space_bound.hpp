// An upper bound on how deep a patch of one part lies inside another (Y, of integer winding
// number), from convex free space in front of Y's surface. The pair test's flat-region bound
// (hd_planar_region.hpp) needs Y flat under the whole patch; this one needs only that the
// free space next to the patch be convex, as in a hole: a pin pressed sideways into its
// hole's wall (issue 5's throughput batch spent most of its time splitting such patches down
// to rho < delta, one pose after another along the slide).
//
// C = open ball (g, r) n {x : n . (x - p) > kPlaneGap for every plane (n, p) of a set S}, where
// near[0..count) holds every triangle of Y within r of g. When every listed triangle lies
// behind some plane of S (no vertex more than kPlaneGap in front), no surface of Y meets C (the
// rest of the surface misses the ball), so C, convex hence connected, is all outside Y when one
// point of it is. A point p inside Y is then no deeper than |p - c| for any c in C (the segment
// from p to c crosses the surface), and for p = sum l_k v_k in the hull of the patch's points
// v_k, c = sum l_k c_k is in C whenever every c_k is: every point of the hull is at most
// max_k |v_k - c_k| deep.
//
// S: the listed triangles' own planes, those the patch is least behind first (three passes:
// in front, within half the reach, within the reach), each only when no plane already in S
// hides its triangle (near a rim: the wall's facets, not the plate's face). c_k: v_k pushed
// along the normal of the plane of S it is most behind, until it is in front of all (a few
// steps: a wall's planes meet at obtuse angles); the bound fails here, before the triangles
// farther behind are looked at, when it is not below the reach. Then, for each triangle still
// not hidden, the plane of its neighbour across one of its edges joins S if it hides the
// triangle and leaves every c_k in front (the plate's face triangles at the rim hide behind
// the wall facet at their rim edge, which may lie beyond the ball).
#pragma once

#include "sweep/hd/hd_queries.hpp"

namespace cadmate::hd {

constexpr double kNoDepthBound = 1e300;

// The bound for the hull of pts[0..npts) (npts <= 3), or kNoDepthBound when no such C is found or the
// bound is not below `reach` (the caller's use for it). planes, in_s: scratch of `cap` and
// `count` entries (planes holds S: 4 t + 3 for triangle t's own plane, 4 t + k for its
// neighbour's across edge k).
CADMATE_HD double free_space_depth_bound(const GeomView& Y, const uint32_t* near, uint32_t count, V3 g, double r,
                                         const V3* pts, int npts, double reach, uint32_t* planes, uint8_t* in_s,
                                         uint32_t cap) {
    constexpr double kPlaneGap = 1e-9;  // >> the rounding of a triangle's vertices off its own plane
    constexpr int kPushes = 8;
    constexpr uint32_t kOwn = 3;
    constexpr int kMaxPts = 3;
    if (!Y.integer_winding || count == 0 || npts > kMaxPts) return kNoDepthBound;
    const auto plane = [&](uint32_t e, V3* n, V3* p0) {
        const uint32_t t = e >> 2, k = e & 3;
        *p0 = vert(Y, t, k == kOwn ? 0 : int(k));
        *n = Y.normal[t];
        if (k == kOwn) return;
        const V3 m = Y.edge_normal[3 * t + k] - *n;  // edge_normal: the sum of both faces' normals
        *n = norm(m) > 0.5 ? normalized(m) : V3{0, 0, 0};
    };
    // Whether the triangle (a, b, c) lies behind the plane (n, p0) (a zero n hides nothing).
    const auto behind_vertices = [&](V3 a, V3 b, V3 c, V3 n, V3 p0) {
        return !is_zero(n) && dot(a - p0, n) <= kPlaneGap && dot(b - p0, n) <= kPlaneGap && dot(c - p0, n) <= kPlaneGap;
    };
    const auto behind_plane = [&](uint32_t t, V3 n, V3 p0) {
        return behind_vertices(vert(Y, t, 0), vert(Y, t, 1), vert(Y, t, 2), n, p0);
    };
    // The planes of S, kept j: the first kCached also as (n, p0), computed once by `plane` (the
    // same bits as computing them again: the hiding checks below are most of the bound's time,
    // each kept plane against each listed triangle). A GPU thread's arrays are its local
    // memory, already large: one there (an array cannot be empty).
#if defined(__CUDA_ARCH__)
    constexpr uint32_t kCached = 1;
#else
    constexpr uint32_t kCached = 64;
#endif
    V3 cached_n[kCached], cached_p[kCached];
    uint32_t kept = 0, last = 0;
    const auto keep = [&](uint32_t e, V3 n, V3 p0) {  // (n, p0): plane(e)
        if (kept < kCached) cached_n[kept] = n, cached_p[kept] = p0;
        planes[kept++] = e;
    };
    const auto kept_plane = [&](uint32_t j, V3* n, V3* p0) {
        if (j < kCached) {
            *n = cached_n[j];
            *p0 = cached_p[j];
        } else {
            plane(planes[j], n, p0);
        }
    };
    // How far behind t's own plane the patch reaches, in classes: 0 in front, 1 within half
    // the reach, 2 within the reach, 3 beyond.
    const auto behind_class = [&](uint32_t t) -> uint8_t {
        const V3 n = Y.normal[t], p0 = vert(Y, t, 0);
        double b = -1e300;
        for (int k = 0; k < npts; ++k) b = dmax(b, -dot(pts[k] - p0, n));
        return b <= 0 ? 0 : b <= 0.5 * reach ? 1 : b <= reach ? 2 : 3;
    };
    const auto hidden = [&](uint32_t t) {
        const V3 a = vert(Y, t, 0), b = vert(Y, t, 1), c = vert(Y, t, 2);  // loaded once, not per plane
        for (uint32_t j = 0, fj = last; j < kept; ++j, fj = fj + 1 == kept ? 0 : fj + 1) {
            // Neighbouring triangles tend to hide behind the same plane: the last one first.
            V3 n, p0;
            kept_plane(fj, &n, &p0);
            if (behind_vertices(a, b, c, n, p0)) {
                last = fj;
                return true;
            }
        }
        return false;
    };
    // in_s[i]: the class while undecided, kInS once t's own plane is in S, kHidden once a plane
    // of S hides t (S only grows, so it stays hidden).
    constexpr uint8_t kInS = 0x80, kHidden = 0x40;
    for (uint32_t i = 0; i < count; ++i) {
        if (is_zero(Y.normal[near[i]])) return kNoDepthBound;
        in_s[i] = behind_class(near[i]);
    }
    for (uint8_t pass = 0; pass < 3; ++pass)
        for (uint32_t i = 0; i < count && kept < cap; ++i) {
            if (in_s[i] != pass) continue;
            const uint32_t t = near[i];
            if (hidden(t)) {
                in_s[i] = kHidden;
                continue;
            }
            V3 n, p0;
            plane(4 * t + kOwn, &n, &p0);
            if (!behind_plane(t, n, p0)) return kNoDepthBound;
            in_s[i] = kInS;
            keep(4 * t + kOwn, n, p0);
        }
    if (kept == 0) return kNoDepthBound;
    // The points c_k for the planes so far (the bound fails early, before the triangles far
    // behind are looked at); neighbour planes added below must leave every c_k in front.
    V3 c[kMaxPts];
    double bound = 0;
    for (int k = 0; k < npts; ++k) {
        V3 x = pts[k];
        bool in_front = false;
        for (int step = 0; step <= kPushes && !in_front; ++step) {
            double worst = 1e300;
            V3 worst_n{0, 0, 0};
            for (uint32_t j = 0; j < kept; ++j) {
                V3 n, p0;
                kept_plane(j, &n, &p0);
                const double h = dot(x - p0, n);
                if (h < worst) {
                    worst = h;
                    worst_n = n;
                }
            }
            in_front = worst > 2 * kPlaneGap;
            if (!in_front && step < kPushes) x = x + (3 * kPlaneGap - worst) * worst_n;
        }
        if (!in_front || !(norm(x - g) < r)) return kNoDepthBound;
        bound = dmax(bound, norm(x - pts[k]));
        if (!(bound < reach)) return kNoDepthBound;
        c[k] = x;
    }
    for (uint32_t i = 0; i < count; ++i) {
        if (in_s[i] == kInS || in_s[i] == kHidden) continue;
        const uint32_t t = near[i];
        if (hidden(t)) continue;
        bool added = false;
        for (uint32_t k = 0; k < 3 && !added && kept < cap; ++k) {
            V3 n, p0;
            plane(4 * t + k, &n, &p0);
            if (!behind_plane(t, n, p0)) continue;
            bool keeps_c = true;
            for (int m = 0; m < npts && keeps_c; ++m) keeps_c = dot(c[m] - p0, n) > 2 * kPlaneGap;
            if (!keeps_c) continue;
            keep(4 * t + k, n, p0);
            added = true;
        }
        if (!added) return kNoDepthBound;
    }
    return inside(Y, c[0]) ? kNoDepthBound : bound;  // c[0], in C, is the witness
}

}  // namespace cadmate::hd
