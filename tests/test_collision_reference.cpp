// Sanity of the brute-force collision reference (tests/collision_reference.hpp) and of the
// test meshes, against closed forms derived by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "collision_reference.hpp"
#include "core/rng.hpp"
#include "mesh_builders.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;

namespace {

constexpr double kFloat = 1e-6;  // mesh vertices are float32

const Pose kOrigin{0, 0, 0, 0, 0, 0};

Pose at(double x, double y, double z, double rx = 0, double ry = 0, double rz = 0) { return {x, y, z, rx, ry, rz}; }

// A sampled value v with error e must bracket the closed form: v <= exact <= v + e.
void expect_brackets(double sampled, double err, double exact, const char* what) {
    EXPECT_LE(sampled, exact + kFloat) << what;
    EXPECT_GE(sampled + err, exact - kFloat) << what;
}

void expect_closed_and_outward(const Mesh& m, double volume, const char* what) {
    const MeshTopology topo = mesh_topology(m);
    EXPECT_TRUE(topo.closed()) << what << ": open " << topo.open_edges << " nonmanifold " << topo.nonmanifold_edges;
    EXPECT_EQ(topo.misoriented_edges, 0u) << what;
    EXPECT_NEAR(mesh_signed_volume(m), volume, 1e-5 * std::max(1.0, volume)) << what;  // > 0: outward
    EXPECT_LT(mesh_bounds(m).centre().norm(), 1e-6) << what;
}

}  // namespace

TEST(CollisionRef, MeshBuildersAreClosedOutwardAndCentred) {
    expect_closed_and_outward(box(1, 0.6, 0.8), 0.48, "box");
    const double r = 0.3, h = 0.8;
    expect_closed_and_outward(cylinder(r, h, 24, Polygon::Inscribed), 12 * r * r * std::sin(2 * M_PI / 24) * h,
                              "inscribed cylinder");
    expect_closed_and_outward(cylinder(r, h, 40, Polygon::Circumscribed), 40 * r * r * std::tan(M_PI / 40) * h,
                              "circumscribed cylinder");
    expect_closed_and_outward(tube(0.8, r, h, 32),
                              (16 * 0.8 * 0.8 * std::sin(2 * M_PI / 32) - 32 * r * r * std::tan(M_PI / 32)) * h,
                              "tube");
    expect_closed_and_outward(plate_with_hole(2, 0.4, r, 40), (4 - 40 * r * r * std::tan(M_PI / 40)) * 0.4,
                              "plate with hole");
    // The polygons' radii: inscribed vertices on the circle, circumscribed edges tangent to it.
    EXPECT_NEAR(mesh_bounds(cylinder(r, h, 24, Polygon::Inscribed)).hi.x(), r, kFloat);
    EXPECT_NEAR(mesh_bounds(cylinder(r, h, 40, Polygon::Circumscribed)).hi.x(), r / std::cos(M_PI / 40), kFloat);
}

TEST(CollisionRef, PointTriangleDistanceMatchesClosedFormsAndDenseSampling) {
    const Vec3 a(0, 0, 0), b(2, 0, 0), c(0, 1, 0);
    EXPECT_NEAR(ref::point_triangle_distance(Vec3(0.5, 0.25, 0.7), a, b, c), 0.7, 1e-12);   // over the face
    EXPECT_NEAR(ref::point_triangle_distance(Vec3(1, -0.4, 0.3), a, b, c), 0.5, 1e-12);     // beyond edge ab
    EXPECT_NEAR(ref::point_triangle_distance(Vec3(-0.3, -0.4, 0), a, b, c), 0.5, 1e-12);    // beyond vertex a
    EXPECT_NEAR(ref::point_triangle_distance(Vec3(1, 0, 0), a, b, b), 0.0, 1e-12);          // degenerate: segment
    // Random triangles and points against the minimum over a fine barycentric grid (spacing s:
    // every triangle point is within s of a grid point, so exact <= grid min <= exact + s).
    Rng rng(7);
    for (int trial = 0; trial < 50; ++trial) {
        Vec3 p[4];
        for (auto& q : p) q = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        const double exact = ref::point_triangle_distance(p[3], p[0], p[1], p[2]);
        const int n = 400;
        double grid_min = 1e300, longest = 0;
        for (int k = 0; k < 3; ++k) longest = std::max(longest, (p[k] - p[(k + 1) % 3]).norm());
        for (int i = 0; i <= n; ++i)
            for (int j = 0; i + j <= n; ++j)
                grid_min = std::min(grid_min, (p[0] + (p[1] - p[0]) * i / n + (p[2] - p[0]) * j / n - p[3]).norm());
        EXPECT_LE(exact, grid_min + 1e-12) << trial;
        EXPECT_GE(exact, grid_min - longest / n - 1e-12) << trial;
    }
}

TEST(CollisionRef, WindingNumberIsOneInsideAndZeroOutside) {
    const ref::PlacedMesh b = ref::place(box(1, 0.6, 0.8), at(0.2, -0.1, 0.3, 0.4, -0.2, 0.9));
    const RigidTransform T = pose_transform(at(0.2, -0.1, 0.3, 0.4, -0.2, 0.9));
    Rng rng(11);
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 local(rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7));
        const bool in = std::abs(local.x()) < 0.5 && std::abs(local.y()) < 0.3 && std::abs(local.z()) < 0.4;
        EXPECT_NEAR(ref::winding_number(b, T.apply(local)), in ? 1.0 : 0.0, 1e-9) << local.transpose();
    }
    // Flipping every triangle turns the solid inside out: winding -1, which is not inside.
    Mesh flipped = box(1, 1, 1);
    for (auto& t : flipped.triangles) std::swap(t[1], t[2]);
    const ref::PlacedMesh f = ref::place(flipped, kOrigin);
    EXPECT_NEAR(ref::winding_number(f, Vec3::Zero()), -1.0, 1e-9);
    EXPECT_FALSE(ref::inside(f, Vec3::Zero()));
    // Depth inside a box: the distance to the nearest face.
    const ref::PlacedMesh u = ref::place(box(1, 1, 1), kOrigin);
    EXPECT_NEAR(ref::depth(u, Vec3(0.3, -0.1, 0.05)), 0.2, kFloat);
    EXPECT_EQ(ref::depth(u, Vec3(0.6, 0, 0)), 0.0);
}

// Unit boxes overlapping by o along x: A's face x = 0.5 lies in B = [0.5 - o, 1.5 - o] x
// [-0.5, 0.5]^2; a point (0.5, y, z) of it is min(o, 0.5 - |y|, 0.5 - |z|, 1 - o) from B's
// surface, so sup = o (at y = z = 0), and by symmetry the same for B's face in A; the side
// faces lie on each other's boundary (depth 0). P = o. D = o / 2 (the overlap slab).
TEST(CollisionRef, UnitBoxesOverlappingAlongX) {
    const double o = 0.3;
    const ref::Measures m =
        ref::measure(ref::place(cube(1), kOrigin), ref::place(cube(1), at(1 - o, 0, 0)), {0.01, 0.01});
    expect_brackets(m.P, m.P_err, o, "P");
    expect_brackets(m.D, m.D_err, o / 2, "D");
}

// Cube of side 0.4 at the origin cutting 0.3 into a cube of side 2 whose face is at x = -0.1:
// A's face x = 0.2 and its side faces reach depth 0.3 in B; B's face x = -0.1 inside A is
// min(0.1, 0.2 - |y|, 0.2 - |z|) <= 0.1 from A's surface. P = 0.3 (A into B), 0.1 (B into A).
// D = 0.15: the overlap box is 0.3 x 0.4 x 0.4.
TEST(CollisionRef, SmallBoxCuttingIntoBigBox) {
    const ref::PlacedMesh A = ref::place(cube(0.4), kOrigin), B = ref::place(cube(2), at(0.9, 0, 0));
    const ref::SampleOptions opt{0.005, 0.005};
    const ref::Measures ab = ref::surface_penetration(A, B, opt), ba = ref::surface_penetration(B, A, opt);
    expect_brackets(ab.P, ab.P_err, 0.3, "P(A in B)");
    expect_brackets(ba.P, ba.P_err, 0.1, "P(B in A)");
    const ref::Measures m = ref::measure(A, B, opt);
    expect_brackets(m.P, m.P_err, 0.3, "P");
    expect_brackets(m.D, m.D_err, 0.15, "D");
    const ref::Measures swapped = ref::measure(B, A, opt);
    EXPECT_EQ(swapped.P, m.P);
}

// Cube of side 0.6 centred in a cube of side 1: a point of the small surface on the face
// parallel to a big face at distance 0.2 is min(0.2, distances to the other big faces) from
// the big surface, sup 0.2 (face centres and corners alike). The big surface is not inside
// the small cube. P = 0.2; D = 0.3 (the small cube's inscribed ball). Shifting the small cube
// by (0.01, -0.02, 0) moves its face y = +0.28 to 0.22 from the big face y = 0.5 (and its
// centre 0.5 from the x and z faces): P = 0.22.
TEST(CollisionRef, SmallBoxInsideBigBox) {
    const ref::SampleOptions opt{0.01, 0.01};
    const ref::Measures m = ref::measure(ref::place(cube(0.6), kOrigin), ref::place(cube(1), kOrigin), opt);
    expect_brackets(m.P, m.P_err, 0.2, "P");
    expect_brackets(m.D, m.D_err, 0.3, "D");
    const ref::Measures s = ref::measure(ref::place(cube(0.6), at(0.01, -0.02, 0)), ref::place(cube(1), kOrigin), opt);
    expect_brackets(s.P, s.P_err, 0.22, "P shifted");
    expect_brackets(s.D, s.D_err, 0.3, "D shifted");
}

// Identical coincident boxes: each surface lies on the other (P = 0); D = the largest ball in
// the box = half the smallest side.
TEST(CollisionRef, IdenticalCoincidentBoxes) {
    const Pose p = at(0.3, 0.1, -0.2, 0.3, 0.2, -0.5);
    const ref::Measures m = ref::measure(ref::place(box(1, 0.6, 0.8), p), ref::place(box(1, 0.6, 0.8), p), {0.02, 0.01});
    EXPECT_LT(m.P, kFloat);
    expect_brackets(m.D, m.D_err, 0.3, "D");
}

// A unit cube rotated 45 degrees about x points an edge down; its edge is o below the top
// face (z = 0) of a 3 x 3 x 1 box. The edge is at depth o in B; B's face cuts a strip of
// width 2 o across A's wedge, whose points are at most o / sqrt(2) from A's faces. P = o.
// The common region is a prism over a right isosceles triangle with legs o sqrt(2):
// D = its inradius (2 o sqrt(2) - 2 o) / 2 = o (sqrt(2) - 1).
TEST(CollisionRef, RotatedEdgeIntoFace) {
    const double o = 0.2;
    const ref::PlacedMesh A = ref::place(cube(1), at(0, 0, std::sqrt(0.5) - o, M_PI / 4, 0, 0));
    const ref::PlacedMesh B = ref::place(box(3, 3, 1), at(0, 0, -0.5));
    const ref::Measures m = ref::measure(A, B, {0.005, 0.004});
    expect_brackets(m.P, m.P_err, o, "P");
    expect_brackets(m.D, m.D_err, o * (std::sqrt(2.0) - 1), "D");
}

// Separated parts: nothing to find.
TEST(CollisionRef, SeparatedPartsMeasureZero) {
    const ref::Measures m =
        ref::measure(ref::place(cube(1), kOrigin), ref::place(cylinder(0.5, 1, 16, Polygon::Inscribed), at(1.05, 0, 0)),
                     {0.005, 0.005});
    EXPECT_EQ(m.P, 0.0);
    EXPECT_EQ(m.D, 0.0);
}

// A surface with a boundary: the unit cube with a 1/8 window in its top face has winding
// number 0.5 on the window's plane across the window, above 0.5 below it, below 0.5 above it;
// its edges are not all balanced. A cube(0.5) pressed 0.0025 onto the face over the window
// has its bottom face inside, deepest under the window's centre, at the distance to the
// window's rim sqrt(0.0625^2 + 0.0025^2) (under the ring the depth is 0.0025), and the ring's
// points inside the small cube are at most 0.0025 deep: P is that distance. Lifted 0.0025
// above the face, P is 0.
TEST(CollisionRef, PressedOntoAWindowInAnOpenSurface) {
    const Mesh windowed = cube_with_window(1, 0.125);
    const ref::PlacedMesh placed = ref::place(windowed, kOrigin);
    EXPECT_FALSE(placed.integer_winding);
    EXPECT_TRUE(ref::place(cube(1), kOrigin).integer_winding);
    EXPECT_NEAR(ref::winding_number(placed, Vec3(0.01, -0.02, 0.5)), 0.5, 1e-9);
    EXPECT_GT(ref::winding_number(placed, Vec3(0, 0, 0.49)), 0.5);
    EXPECT_LT(ref::winding_number(placed, Vec3(0, 0, 0.51)), 0.5);
    const ref::Measures pressed = ref::measure(placed, ref::place(cube(0.5), at(0, 0, 0.75 - 0.0025)), {0.004, 0.004});
    expect_brackets(pressed.P, pressed.P_err, std::hypot(0.0625, 0.0025), "P pressed onto the window");
    const ref::Measures lifted = ref::measure(placed, ref::place(cube(0.5), at(0, 0, 0.75 + 0.0025)), {0.004, 0.004});
    EXPECT_EQ(lifted.P, 0.0);
}
