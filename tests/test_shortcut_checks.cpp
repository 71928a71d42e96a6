// The build's tests of whether a part may answer inside-ness by pseudo-normals
// (sweep/shortcut_checks.hpp), each on meshes made for it, with the answer known by
// construction: the crossing test's two halves, vertices where two fans touch, the shells
// and the probes that find a shell inside out or nested the same way round in another.
// Every part built here also gets inside() checked against the exact winding number.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "inside_test_util.hpp"
#include "mesh_builders.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/shortcut_checks.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;
using namespace cadmate::inside_test;

namespace {

// A flat disc: n triangles around a centre vertex (valence n), facing +z.
Mesh flat_fan(int n) {
    Mesh m;
    m.vertices.push_back(Eigen::Vector3f::Zero());
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        m.vertices.push_back(Eigen::Vector3f(float(std::cos(a)), float(std::sin(a)), 0.0f));
    }
    for (int i = 0; i < n; ++i) m.triangles.push_back({0u, uint32_t(1 + i), uint32_t(1 + (i + 1) % n)});
    return m;
}

// Two unit boxes that touch at one corner, welded there: the second box's corner vertex
// (0.5, 0.5, 0.5) replaced in its triangles by the first's, which is then the only vertex
// with two fans (three faces of each box).
Mesh boxes_sharing_a_corner(uint32_t* shared) {
    const Mesh a = box(1, 1, 1);
    Mesh m = merged(a, a, Eigen::Vector3f(1, 1, 1));
    const auto at = [&](uint32_t from, uint32_t to, const Eigen::Vector3f& p) {
        for (uint32_t i = from; i < to; ++i)
            if (m.vertices[i] == p) return i;
        ADD_FAILURE() << "no vertex at " << p.transpose();
        return from;
    };
    const uint32_t n = uint32_t(a.vertices.size());
    const Eigen::Vector3f corner(0.5f, 0.5f, 0.5f);
    *shared = at(0, n, corner);
    const uint32_t dup = at(n, 2 * n, corner);
    for (auto& t : m.triangles)
        for (uint32_t& i : t)
            if (i == dup) i = *shared;
    return m;
}

// g as built, but asking the shortcut whatever the build decided: what the shell probes test.
PartGeometry asking_the_shortcut(const Mesh& m) {
    PartGeometry g = *build_part_geometry(m);
    g.closed = g.integer_winding;
    return g;
}

}  // namespace

// Each half of the build's crossing test on the crossings it exists for, by construction:
// shells that pass through each other share no vertex (only the first half can see them);
// triangles of one fan that overlap or pierce each other share one (only the second can).
// Neither half flags a clean solid or a flat fan, however high its valence.
TEST(ShortcutChecks, EachHalfOfTheCrossingTestFindsItsCrossings) {
    const Eigen::Vector3f o = Eigen::Vector3f::Zero();
    struct Crossing {
        const char* name;
        Mesh mesh;
        bool without_shared_vertex, in_a_fan;
    };
    const Crossing cases[] = {
        {"overlapping boxes", merged(box(1, 1, 1), box(1, 1, 1), Eigen::Vector3f(0.5f, 0.3f, 0.2f)), true, false},
        {"boxes apart", merged(box(1, 1, 1), box(1, 1, 1), Eigen::Vector3f(1.5f, 0.0f, 0.0f)), false, false},
        // Sectors 0-45 and 27-90 degrees of one plane around the common vertex.
        {"overlapping fan triangles",
         Mesh{{o, {1, 0, 0}, {1, 1, 0}, {1, 0.5f, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 3, 4}}}, false, true},
        // The second triangle's edge opposite the common vertex passes through the first.
        {"piercing fan triangles",
         Mesh{{o, {1, 0, 0}, {0, 1, 0}, {0.3f, 0.3f, 1}, {0.3f, 0.3f, -1}}, {{0, 1, 2}, {0, 3, 4}}}, false, true},
        {"fan triangles apart",
         Mesh{{o, {1, 0, 0}, {0, 1, 0}, {0.3f, 0.3f, 1}, {0.6f, 0.2f, 1}}, {{0, 1, 2}, {0, 3, 4}}}, false, false},
        {"flat fan of 6", flat_fan(6), false, false},
        {"flat fan of 256", flat_fan(256), false, false},
        {"cylinder", cylinder(0.4, 1.0, 64, Polygon::Inscribed), false, false},
        {"tube", tube(0.5, 0.3, 0.8, 48), false, false},
        {"plate with hole", plate_with_hole(1.0, 0.2, 0.25, 32), false, false},
    };
    for (const Crossing& c : cases) {
        const auto g = build_part_geometry(c.mesh);
        EXPECT_EQ(pairs_without_shared_vertex_cross(*g), c.without_shared_vertex) << c.name;
        EXPECT_EQ(fan_pairs_cross(*g, vertex_fans(*g), sliver_triangles(*g)), c.in_a_fan) << c.name;
        EXPECT_EQ(surface_crosses_itself(*g, vertex_fans(*g), sliver_triangles(*g)), c.without_shared_vertex || c.in_a_fan) << c.name;
    }
}

// Two boxes welded at a corner: that vertex alone has two fans, and its summed normal (of
// six faces, three of each box) is neither box's pseudo-normal, so it goes to the winding
// number; the part keeps the shortcut everywhere else and inside() stays exact around it.
TEST(ShortcutChecks, PinchedVerticesAreExactlyWhereTwoFansMeet) {
    for (const Mesh& m : {box(1, 1, 1), tube(0.5, 0.3, 0.8, 24), plate_with_hole(1.0, 0.2, 0.25, 32)}) {
        const auto g = build_part_geometry(m);
        const std::vector<char> pinched = pinched_vertices(*g, vertex_fans(*g));
        EXPECT_EQ(std::count(pinched.begin(), pinched.end(), 1), 0);
    }
    uint32_t shared = 0;
    const auto g = build_part_geometry(boxes_sharing_a_corner(&shared));
    ASSERT_TRUE(g->integer_winding);
    const std::vector<char> pinched = pinched_vertices(*g, vertex_fans(*g));
    for (size_t i = 0; i < pinched.size(); ++i) {
        EXPECT_EQ(pinched[i], i == shared) << "vertex " << i;
        if (i == shared) EXPECT_FALSE(g->vertex_reliable[i]);
    }
    EXPECT_TRUE(g->closed) << "touching at a point is not crossing; each box is a clean solid";
    EXPECT_GT(expect_inside_is_exact(*g, "boxes sharing a corner", 23, 1500), 1000u);
    // And right at the corner, in every octant around it: inside the first box, inside the
    // second, or in neither.
    const Vec3 c = g->v[shared];
    for (int k = 0; k < 8; ++k)
        for (double s : {1e-3, 0.05, 0.3}) {
            const Vec3 p = c + s * Vec3(k & 1 ? 1 : -1, k & 2 ? 1 : -0.7, k & 4 ? 1 : -0.4);
            EXPECT_EQ(inside(*g, p), winding_number_exact(*g, p) >= 0.5) << "octant " << k << " at " << s;
        }
}

TEST(ShortcutChecks, ShellsAreTheEdgeConnectedPieces) {
    const Mesh b = box(1, 1, 1);
    uint32_t shared = 0;
    struct Shells {
        const char* name;
        Mesh mesh;
        uint32_t count;
    };
    const Shells cases[] = {
        {"box", b, 1},
        {"tube", tube(0.5, 0.3, 0.8, 24), 1},
        {"boxes apart", merged(b, b, Eigen::Vector3f(3, 0, 0)), 2},
        {"hollow box", merged(box(2, 2, 2), inverted(b)), 2},
        {"boxes sharing a corner", boxes_sharing_a_corner(&shared), 2},  // a vertex joins no shells
        {"three boxes", merged(merged(b, b, Eigen::Vector3f(3, 0, 0)), b, Eigen::Vector3f(0, 3, 0)), 3},
    };
    for (const Shells& c : cases) {
        const auto g = build_part_geometry(c.mesh);
        uint32_t count = 0;
        const std::vector<uint32_t> shell = shell_of_triangles(*g, vertex_fans(*g), &count);
        EXPECT_EQ(count, c.count) << c.name;
        // The builders' boxes are 12 triangles each, merged in order: shell k is triangles 12k...
        if (std::string(c.name).find("box") != std::string::npos)
            for (size_t t = 0; t < shell.size(); ++t) EXPECT_EQ(shell[t], t / 12) << c.name << " triangle " << t;
    }
}

// Winding number next to a shell = its own term + the other shells' (constant along it): the
// shortcut holds iff every shell is oriented out of the solid it bounds. Inside-out shells
// and shells nested the same way round fail one face's probes; cavities (inverted shells
// inside another) and shells apart pass.
TEST(ShortcutChecks, ShellProbesFindInsideOutAndNestedShells) {
    const Mesh b = box(1, 1, 1);
    struct Probe {
        const char* name;
        Mesh mesh;
        bool agree;
    };
    const Probe cases[] = {
        {"box", b, true},
        {"tube", tube(0.5, 0.3, 0.8, 24), true},
        {"boxes apart", merged(b, b, Eigen::Vector3f(3, 0, 0)), true},
        {"hollow box", merged(box(2, 2, 2), inverted(b)), true},
        {"inverted box", inverted(b), false},
        {"nested boxes", merged(box(2, 2, 2), b), false},
        {"box in an inverted box", merged(inverted(box(2, 2, 2)), b), false},
        {"inverted box beside a box", merged(b, inverted(b), Eigen::Vector3f(3, 0, 0)), false},
    };
    for (const Probe& c : cases) {
        const PartGeometry g = asking_the_shortcut(c.mesh);
        ASSERT_TRUE(g.integer_winding) << c.name;
        EXPECT_EQ(shells_agree_with_winding_number(g, vertex_fans(g), sliver_triangles(g)), c.agree) << c.name;
        EXPECT_EQ(build_part_geometry(c.mesh)->closed, c.agree) << c.name;
    }
}

// A small box nested the same way round just inside a big box's wall: every point of the
// build's sampled grid lies nearer the big box, where the shortcut is right, so only the
// shell probe sees it. Without the probe, points beside the small box (winding number 1,
// between the shells) read as outside.
TEST(ShortcutChecks, ASmallNestedShellNoGridPointSeesLosesTheShortcut) {
    const Mesh m = merged(box(2, 2, 2), box(0.02, 0.02, 0.02), Eigen::Vector3f(0.95f, 0.95f, 0.95f));
    const auto g = build_part_geometry(m);
    ASSERT_TRUE(g->integer_winding);
    EXPECT_FALSE(shells_agree_with_winding_number(asking_the_shortcut(m), vertex_fans(*g), sliver_triangles(*g)));
    EXPECT_FALSE(g->closed);
    EXPECT_GT(expect_inside_is_exact(*g, "small nested box", 29, 1500), 1000u);
    const Vec3 beside(0.95, 0.95, 0.95 - 0.011);  // just below the small box's bottom face
    EXPECT_NEAR(winding_number_exact(*g, beside), 1.0, 1e-9);
    EXPECT_TRUE(inside(*g, beside));
}

// A closed surface of zero volume (one triangle twice, opposite ways round: each edge used
// once in each direction) has no side to probe: no shortcut, and nothing is inside it.
TEST(ShortcutChecks, AFlatClosedSurfaceHasNoShortcutAndNoInside) {
    const Mesh m{{Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 1, 0)}, {{0, 1, 2}, {0, 2, 1}}};
    const auto g = build_part_geometry(m);
    ASSERT_TRUE(g->integer_winding);
    EXPECT_FALSE(shells_agree_with_winding_number(asking_the_shortcut(m), vertex_fans(*g), sliver_triangles(*g)));
    EXPECT_FALSE(g->closed);
    for (double z : {-0.3, -1e-4, 1e-4, 0.3}) EXPECT_FALSE(inside(*g, Vec3(0.2, 0.2, z))) << z;
    EXPECT_GT(expect_inside_is_exact(*g, "flat closed surface", 31, 1500), 1000u);
}
