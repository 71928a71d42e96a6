// Two-triangle queries (sweep/triangle_pair.hpp) and the surface-distance query built on
// them, against brute-force references written independently here: dense parameter grids
// for distances, Moller-Trumbore segment-triangle crossings for intersection.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"
#include "sweep/triangle_pair.hpp"

using namespace cadmate;

namespace {

Vec3 random_point(Rng& rng, double scale) { return Vec3(rng.uniform(-scale, scale), rng.uniform(-scale, scale), rng.uniform(-scale, scale)); }

// Minimum over a grid of barycentric points of both triangles (an upper bound that tends to
// the true distance as the grid refines).
double grid_triangle_distance(const Vec3 a[3], const Vec3 b[3], int n) {
    std::vector<Vec3> pa, pb;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
            const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
            pa.push_back(u * a[0] + v * a[1] + w * a[2]);
            pb.push_back(u * b[0] + v * b[1] + w * b[2]);
        }
    double best = 1e300;
    for (const Vec3& p : pa)
        for (const Vec3& q : pb) best = std::min(best, (p - q).norm());
    return best;
}

// Does segment p-q cross triangle t (Moller-Trumbore, closed)?
bool segment_crosses(const Vec3& p, const Vec3& q, const Vec3 t[3]) {
    const Vec3 d = q - p, e1 = t[1] - t[0], e2 = t[2] - t[0];
    const Vec3 h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-14) return false;
    const Vec3 s = p - t[0];
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) return false;
    const Vec3 qq = s.cross(e1);
    const double v = d.dot(qq) / det;
    if (v < 0 || u + v > 1) return false;
    const double tt = e2.dot(qq) / det;
    return tt >= 0 && tt <= 1;
}

// Non-coplanar triangles intersect iff an edge of one crosses the other.
bool reference_intersect(const Vec3 a[3], const Vec3 b[3]) {
    for (int k = 0; k < 3; ++k)
        if (segment_crosses(a[k], a[(k + 1) % 3], b) || segment_crosses(b[k], b[(k + 1) % 3], a)) return true;
    return false;
}

// Does some sample of segment p-q, lying in triangle t's plane, fall strictly inside t?
bool samples_inside(const Vec3& p, const Vec3& q, const Vec3 t[3]) {
    const Vec3 n = (t[1] - t[0]).cross(t[2] - t[0]);
    for (int i = 0; i <= 2000; ++i) {
        const Vec3 x = p + (q - p) * (i / 2000.0);
        bool in = true;
        for (int k = 0; k < 3; ++k) in = in && (t[(k + 1) % 3] - t[k]).cross(x - t[k]).dot(n) > 1e-9;
        if (in) return true;
    }
    return false;
}

}  // namespace

TEST(TrianglePair, SegmentDistanceMatchesDenseSampling) {
    Rng rng(11);
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 p0 = random_point(rng, 1), p1 = random_point(rng, 1), q0 = random_point(rng, 1),
                   q1 = trial % 10 == 0 ? Vec3(q0 + 0.5 * (p1 - p0)) : random_point(rng, 1);  // some parallel pairs
        double brute = 1e300;
        const int n = 400;
        for (int i = 0; i <= n; ++i)
            for (int j = 0; j <= n; ++j)
                brute = std::min(brute, ((p0 + (p1 - p0) * (double(i) / n)) - (q0 + (q1 - q0) * (double(j) / n))).norm());
        const double exact = segment_distance(p0, p1, q0, q1);
        EXPECT_LE(exact, brute + 1e-12) << trial;
        // The grid's spacing bounds how far its minimum can sit above the true one.
        EXPECT_NEAR(exact, brute, ((p1 - p0).norm() + (q1 - q0).norm()) / n) << trial;
    }
}

TEST(TrianglePair, DisjointDistanceMatchesGridAndSeparationMatchesCrossings) {
    Rng rng(12);
    int separated = 0, crossing = 0;
    for (int trial = 0; trial < 400; ++trial) {
        Vec3 a[3], b[3];
        for (int k = 0; k < 3; ++k) a[k] = random_point(rng, 1);
        const Vec3 offset = random_point(rng, 0.8);
        for (int k = 0; k < 3; ++k) b[k] = random_point(rng, 1) + offset;
        const bool intersect = reference_intersect(a, b);
        const bool sep = triangles_separated(a, b, 1e-9);
        if (intersect) {
            ++crossing;
            EXPECT_FALSE(sep) << trial;  // soundness: never "separated" when they cross
            continue;
        }
        const int n = 30;
        const double grid = grid_triangle_distance(a, b, n);
        const double exact = disjoint_triangle_distance(a, b);
        double longest = 0;
        for (int k = 0; k < 3; ++k)
            longest = std::max({longest, (a[k] - a[(k + 1) % 3]).norm(), (b[k] - b[(k + 1) % 3]).norm()});
        EXPECT_LE(exact, grid + 1e-12) << trial;
        EXPECT_NEAR(exact, grid, 2 * longest / n) << trial;
        if (grid > 1e-3) {
            EXPECT_TRUE(sep) << trial;  // completeness well away from contact
            ++separated;
        }
    }
    EXPECT_GT(separated, 50);
    EXPECT_GT(crossing, 30);
}

// The segment form of the test (the build's fan-crossing test) against Moller-Trumbore
// crossings (soundness) and the grid distance of the segment as a flat triangle (completeness).
TEST(TrianglePair, SegmentSeparationMatchesCrossingsAndDistances) {
    Rng rng(13);
    int separated = 0, crossing = 0, crossing_in_plane = 0;
    for (int trial = 0; trial < 800; ++trial) {
        Vec3 b[3];
        for (int k = 0; k < 3; ++k) b[k] = random_point(rng, 1);
        // Half the segments near the triangle (many cross it), half farther off.
        const Vec3 offset = random_point(rng, trial % 2 ? 0.2 : 1.2);
        Vec3 p0 = random_point(rng, 1) + offset, p1 = random_point(rng, 1) + offset;
        if (trial % 4 == 0) {  // in b's plane: the coplanar axes decide
            const Vec3 n = (b[1] - b[0]).cross(b[2] - b[0]).normalized();
            p0 -= n * n.dot(p0 - b[0]);
            p1 -= n * n.dot(p1 - b[0]);
        }
        const bool sep = segment_triangle_separated(p0, p1, b, 1e-9);
        if (trial % 4 != 0 && segment_crosses(p0, p1, b)) {
            ++crossing;
            EXPECT_FALSE(sep) << trial;  // soundness
            continue;
        }
        if (trial % 4 == 0 && samples_inside(p0, p1, b)) {
            ++crossing_in_plane;
            EXPECT_FALSE(sep) << trial;  // soundness in the plane
            continue;
        }
        // The grid's minimum is within 2 * 3.5 / 40 of the true distance (edges are < 3.5).
        const Vec3 flat[3] = {p0, p1, p1};
        if (grid_triangle_distance(flat, b, 40) > 0.25) {
            EXPECT_TRUE(sep) << trial;  // completeness well away from contact
            ++separated;
        }
    }
    EXPECT_GT(separated, 300);
    EXPECT_GT(crossing, 30);
    EXPECT_GT(crossing_in_plane, 30);
}

// In a common plane, a segment beyond a triangle's corner: every axis but the segment's own
// in-plane normal sees overlapping projections (a fan of a flat cap is full of such pairs).
TEST(TrianglePair, CoplanarSegmentPastACornerIsSeparatedByItsOwnNormal) {
    const Vec3 b[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const Vec3 d(1, 1, 0), c(1.2, -0.2, 0);  // the line x - y = 1.4, 0.28 past the corner (1, 0)
    EXPECT_TRUE(segment_triangle_separated(c - 2 * d, c + 2 * d, b, 1e-9));
    EXPECT_NEAR(disjoint_triangle_distance(std::array<Vec3, 3>{c - 2 * d, c + 2 * d, c + 2 * d}.data(), b),
                0.4 / std::sqrt(2.0), 1e-12);
    const Vec3 e(0.6, 0.1, 0);  // through the triangle's inside
    EXPECT_FALSE(segment_triangle_separated(e - 2 * d, e + 2 * d, b, 1e-9));
    // Ending on the corner: touching is not separated.
    EXPECT_FALSE(segment_triangle_separated(Vec3(1, 0, 0), Vec3(2, 1, 0), b, 1e-9));
}

TEST(TrianglePair, CoplanarAndTouchingCases) {
    const Vec3 a[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const Vec3 apart[3] = {{1.01, 0, 0}, {2, 0, 0}, {1.01, 1, 0}};  // same plane, gap 0.01 along x
    const Vec3 overlap[3] = {{0.2, 0.2, 0}, {1.2, 0.2, 0}, {0.2, 1.2, 0}};
    const Vec3 edge_touch[3] = {{0, 0, 0}, {1, 0, 0}, {0.5, 0, 1}};  // shares a's edge, stands up
    const Vec3 vertex_on_face[3] = {{0.2, 0.2, 0}, {0.2, 0.2, 1}, {0.3, 0.4, 1}};
    const Vec3 above[3] = {{0, 0, 0.5}, {1, 0, 0.5}, {0, 1, 0.5}};
    EXPECT_TRUE(triangles_separated(a, apart, 1e-9));
    EXPECT_NEAR(disjoint_triangle_distance(a, apart), 0.01, 1e-12);
    EXPECT_FALSE(triangles_separated(a, overlap, 1e-9));
    EXPECT_FALSE(triangles_separated(a, edge_touch, 1e-9));
    EXPECT_FALSE(triangles_separated(a, vertex_on_face, 1e-9));
    EXPECT_TRUE(triangles_separated(a, above, 1e-9));
    EXPECT_NEAR(disjoint_triangle_distance(a, above), 0.5, 1e-12);
}

TEST(TrianglePair, SurfaceDistanceToTriangleOverACube) {
    const auto cube = build_part_geometry(test_meshes::cube(1.0));
    // A triangle hovering h above the top face (z = 0.5), partly beyond its edge.
    for (double h : {0.3, 0.05, 0.001}) {
        const Vec3 a(0.2, 0.1, 0.5 + h), b(0.9, 0.1, 0.5 + h), c(0.2, 0.3, 0.5 + h + 0.2);
        EXPECT_NEAR(surface_distance_to_triangle(*cube, a, b, c, 10.0, 1e-9), h, 1e-6) << h;
        EXPECT_NEAR(surface_distance_to_triangle(*cube, a, b, c, 0.01, 1e-9), std::min(h, 0.01), 1e-6) << h;
    }
    // Resting on the top face, and crossing it: 0 (not provably disjoint).
    EXPECT_EQ(surface_distance_to_triangle(*cube, {0, 0, 0.5}, {0.2, 0, 0.5}, {0, 0.2, 0.7}, 10.0, 1e-9), 0.0);
    EXPECT_EQ(surface_distance_to_triangle(*cube, {0, 0, 0.4}, {0.2, 0, 0.6}, {0, 0.2, 0.7}, 10.0, 1e-9), 0.0);
    // Inside the cube, 0.1 from the nearest face.
    EXPECT_NEAR(surface_distance_to_triangle(*cube, {0.4, 0, 0}, {0.4, 0.1, 0}, {0.4, 0, 0.1}, 10.0, 1e-9), 0.1, 1e-6);
}

TEST(TrianglePair, TouchingListNamesTheFacesTouched) {
    const auto cube = build_part_geometry(test_meshes::cube(1.0));
    std::vector<uint32_t> touching;
    // Flat on the top face: only the top face's two triangles (normal +z) are touched.
    ASSERT_TRUE(triangles_touching(*cube, {-0.1, -0.1, 0.5}, {0.1, -0.1, 0.5}, {-0.1, 0.1, 0.5}, 1e-9, touching, 16));
    ASSERT_FALSE(touching.empty());
    for (uint32_t t : touching) EXPECT_NEAR(cube->normal[t].z(), 1.0, 1e-9);
    // Hovering: nothing; the cap stops long lists.
    touching.clear();
    ASSERT_TRUE(triangles_touching(*cube, {-0.1, -0.1, 0.6}, {0.1, -0.1, 0.6}, {-0.1, 0.1, 0.6}, 1e-9, touching, 16));
    EXPECT_TRUE(touching.empty());
    touching.clear();
    EXPECT_FALSE(triangles_touching(*cube, {-2, -2, 0}, {2, -2, 0}, {0, 3, 0}, 1e-9, touching, 2));  // cuts 8 triangles
}
