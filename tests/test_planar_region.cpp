// The pair test's flat-region bound (sweep/hd/hd_planar_region.hpp): the convex region the
// coplanar triangles around a seed form, and the distance to it, against brute force over
// the member triangles (the union of a convex region's triangles is the region, so the
// distance to it is the least distance to one of them). A face split into a grid of
// triangles sharing vertices gives the whole face; a non-convex (L-shaped) flat face falls
// back to the seed triangle; triangles off the plane are left out.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "mesh_builders.hpp"
#include "sweep/hd/hd_planar_region.hpp"
#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"

using namespace cadmate;

namespace {

// An n x n grid of unit quads in z = 0 (normals +z), without the quads for which skip(i, j)
// holds; with `fold`, the last column's quads tilted up (off the plane).
Mesh grid(int n, bool (*skip)(int, int, int), bool fold) {
    Mesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) test_meshes::detail::add_vertex(m, i, j, fold && i == n ? 0.5 : 0.0);
    const auto at = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            if (!skip(i, j, n)) test_meshes::detail::quad(m, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    return m;
}

double brute_distance(const hd::GeomView& g, const std::vector<uint32_t>& tris, hd::V3 x) {
    double best = 1e300;
    for (uint32_t t : tris) best = std::min(best, hd::point_triangle_distance(x, hd::vert(g, t, 0), hd::vert(g, t, 1), hd::vert(g, t, 2)));
    return best;
}

// Points above, below and beside the region, some far outside it.
std::vector<hd::V3> probes(double size, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.5 * size, 1.5 * size), h(-2, 2);
    std::vector<hd::V3> out;
    for (int k = 0; k < 400; ++k) out.push_back({u(rng), u(rng), h(rng)});
    return out;
}

std::vector<uint32_t> all_triangles(const hd::GeomView& g) {
    std::vector<uint32_t> t(g.num_tri);
    for (uint32_t i = 0; i < g.num_tri; ++i) t[i] = i;
    return t;
}

bool keep_all(int, int, int) { return false; }
bool l_shape(int i, int j, int n) { return i >= n / 2 && j >= n / 2; }

}  // namespace

TEST(PlanarRegion, GridFaceGivesTheWholeSquareAndItsExactDistance) {
    // A 4 x 4 grid: 32 coplanar triangles (kMaxMembers), 25 vertices shared among them.
    const auto geom = build_part_geometry(grid(4, keep_all, false));
    const hd::GeomView g = view(*geom);
    const std::vector<uint32_t> cand = all_triangles(g);
    ASSERT_EQ(cand.size(), size_t(hd::kMaxMembers));
    for (uint32_t seed : {0u, 5u, 18u, 31u}) {
        hd::PlanarRegion r;
        hd::planar_region(g, seed, cand.data(), uint32_t(cand.size()), r);
        ASSERT_TRUE(r.valid) << "seed " << seed;
        EXPECT_EQ(r.hull_size, 4) << "seed " << seed;  // the square's corners only
        EXPECT_NEAR(std::abs(hd::polygon_area(r.hull, r.hull_size)), 16.0, 1e-9) << "seed " << seed;
        for (const hd::V3& x : probes(4, seed))
            EXPECT_NEAR(hd::distance_to_region(r, x), brute_distance(g, cand, x), 1e-12) << "seed " << seed;
    }
}

TEST(PlanarRegion, NonConvexFaceFallsBackToTheSeedAndOffPlaneTrianglesStayOut) {
    // L-shaped face (a 4 x 4 grid less its upper right 2 x 2): 24 coplanar triangles whose
    // union does not fill its hull.
    const auto l = build_part_geometry(grid(4, l_shape, false));
    const hd::GeomView gl = view(*l);
    const std::vector<uint32_t> cl = all_triangles(gl);
    hd::PlanarRegion r;
    hd::planar_region(gl, 3, cl.data(), uint32_t(cl.size()), r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.hull_size, 3);
    for (const hd::V3& x : probes(4, 10)) EXPECT_NEAR(hd::distance_to_region(r, x), brute_distance(gl, {3}, x), 1e-12);

    // The last column tilted up: its triangles are off the plane, the rest (a 3 x 4 rectangle)
    // is the region.
    const auto f = build_part_geometry(grid(4, keep_all, true));
    const hd::GeomView gf = view(*f);
    const std::vector<uint32_t> cf = all_triangles(gf);
    std::vector<uint32_t> flat;
    for (uint32_t t : cf) {
        bool on = true;
        for (int k = 0; k < 3; ++k) on = on && hd::vert(gf, t, k).z == 0;
        if (on) flat.push_back(t);
    }
    ASSERT_EQ(flat.size(), 24u);
    hd::planar_region(gf, 0, cf.data(), uint32_t(cf.size()), r);
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.hull_size, 4);
    EXPECT_NEAR(std::abs(hd::polygon_area(r.hull, r.hull_size)), 12.0, 1e-9);
    for (const hd::V3& x : probes(4, 11)) EXPECT_NEAR(hd::distance_to_region(r, x), brute_distance(gf, flat, x), 1e-12);
}
