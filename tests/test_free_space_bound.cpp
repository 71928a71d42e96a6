// hd::free_space_depth_bound (sweep/hd/hd_free_space_bound.hpp), the pair test's upper bound on
// a patch's depth from convex free space, against brute force: on random triangles near the
// surfaces of a plate with a hole (its hole convex free space, its rims not), a tube (convex
// free space inside, none outside) and a cylinder, every bound it gives must be at least the
// exact depth (tests/collision_reference.hpp: exact distances and winding numbers, no engine
// code) at every point of a fine barycentric grid on the triangle
// (the depth is 1-Lipschitz, so the grid's maximum is within its spacing of the true one).
// The near list is made by brute force too (every triangle within
// r of the centre), and the bound must be given often, and tight, on triangles pressed into
// the hole's wall.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "collision_reference.hpp"
#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "near_surface_triangles.hpp"
#include "sweep/hd/hd_free_space_bound.hpp"
#include "sweep/part_geometry.hpp"

using namespace cadmate;

namespace {

constexpr double kEps = 0.01, kDelta = 0.0025, kReach = kEps + kDelta;

struct Case {
    const char* name;
    Mesh mesh;
};

struct Tally {
    int tried = 0, bounded = 0, pressed_tried = 0, pressed_bounded = 0;
    double worst_slack = 1e300;  // least (bound - deepest grid point) over bounded triangles
};

void check_case(const Case& c, uint64_t seed, int trials, Tally& tally, bool count_pressed) {
    const auto geom = build_part_geometry(c.mesh);
    ASSERT_TRUE(geom->integer_winding) << c.name;
    const hd::GeomView Y = view(*geom);
    const ref::PlacedMesh placed = ref::place(c.mesh, {0, 0, 0, 0, 0, 0});
    Rng rng(seed);
    std::vector<uint32_t> near, planes;
    std::vector<uint8_t> in_s;
    for (int trial = 0; trial < trials; ++trial) {
        hd::V3 pts[3];
        const double size = rng.uniform(0.002, 0.08);
        // Offset along the face's normal by [-1.5 eps, 0.5 eps] (negative: inside).
        const size_t face =
            test_meshes::near_surface_triangle(*geom, rng, {-1.5 * kEps, 0.5 * kEps, size, 0.6, 0.1}, pts);
        const hd::V3 g = (pts[0] + pts[1] + pts[2]) / 3.0;
        const double rho = std::max({hd::norm(pts[0] - g), hd::norm(pts[1] - g), hd::norm(pts[2] - g)});
        const double r = rho + kReach;
        near.clear();
        for (uint32_t t = 0; t < Y.num_tri; ++t) {
            const Vec3 a = geom->v[geom->tri[t][0]], b = geom->v[geom->tri[t][1]], cc = geom->v[geom->tri[t][2]];
            if (ref::point_triangle_distance(Vec3(g.x, g.y, g.z), a, b, cc) <= r) near.push_back(t);
        }
        planes.assign(4 * near.size() + 4, 0);
        in_s.assign(near.size() + 1, 0);
        const double bound = hd::free_space_depth_bound(Y, near.data(), uint32_t(near.size()), g, r, pts, 3, kReach,
                                                        planes.data(), in_s.data(), uint32_t(planes.size()));
        ++tally.tried;
        // Pressed into the hole's wall: a vertical face of the hole (|n.z| = 0) well inside the
        // plate's thickness, the triangle inside.
        const bool pressed = count_pressed && std::abs(geom->normal[face].z()) < 1e-6 &&
                             std::abs(g.z) < 0.1 && ref::depth(placed, Vec3(g.x, g.y, g.z)) > 0.2 * kEps &&
                             size < 0.02;
        tally.pressed_tried += pressed;
        if (bound >= hd::kNoDepthBound) continue;
        ++tally.bounded;
        tally.pressed_bounded += pressed;
        EXPECT_LT(bound, kReach) << c.name << " trial " << trial;
        // The exact depth on a barycentric grid of spacing h, plus h: at least the true maximum.
        constexpr int kGrid = 24;
        const Vec3 a(pts[0].x, pts[0].y, pts[0].z), b(pts[1].x, pts[1].y, pts[1].z), cc(pts[2].x, pts[2].y, pts[2].z);
        double deepest = 0;
        for (int i = 0; i <= kGrid; ++i)
            for (int j = 0; i + j <= kGrid; ++j)
                deepest = std::max(deepest, ref::depth(placed, a + (double(i) / kGrid) * (b - a) +
                                                                   (double(j) / kGrid) * (cc - a)));
        EXPECT_GE(bound, deepest) << c.name << " trial " << trial << ": a grid point is deeper than the bound";
        tally.worst_slack = std::min(tally.worst_slack, bound - deepest);
    }
}

}  // namespace

TEST(FreeSpaceBound, NeverBelowTheExactDepthAndTightOnAPressedHoleWall) {
    Tally plate;
    check_case({"plate(1 x 1 x 0.4, hole r 0.2, 64 circumscribed)", test_meshes::plate_with_hole(1, 0.4, 0.2, 64)},
               20261225, 400, plate, true);
    EXPECT_GE(plate.pressed_tried, 10);
    // Pressed into the wall the free space is the hole: the bound must hold there most times.
    EXPECT_GE(plate.pressed_bounded, plate.pressed_tried / 2);
    Tally tube, rod;
    check_case({"tube(R 0.3, r 0.1, h 0.6, 48)", test_meshes::tube(0.3, 0.1, 0.6, 48)}, 7, 300, tube, false);
    check_case({"cylinder(0.2, 0.5, 40)", test_meshes::cylinder(0.2, 0.5, 40, test_meshes::Polygon::Inscribed)}, 11,
               300, rod, false);
    EXPECT_GE(plate.bounded + tube.bounded, 60);
    // Never below the depth on the grid (checked per triangle above); the least margin left.
    std::cout << "[ free-space bound ] plate " << plate.bounded << "/" << plate.tried << " (pressed "
              << plate.pressed_bounded << "/" << plate.pressed_tried << "), tube " << tube.bounded << "/" << tube.tried
              << ", cylinder " << rod.bounded << "/" << rod.tried << "; least bound - deepest grid point "
              << std::min({plate.worst_slack, tube.worst_slack, rod.worst_slack}) << "\n";
}
