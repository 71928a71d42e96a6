// Inside-ness as the engine answers it (SPEC 5: generalised winding number >= 0.5), against
// the exact winding number (a solid-angle sum over every triangle): the pseudo-normal
// shortcut where the build's checks (sweep/shortcut_checks.hpp) kept it, the hierarchical winding
// number elsewhere.
// On clean solids the shortcut must survive the checks; on meshes that are closed by their
// edges but are not clean solids (inside out, nested or overlapping shells) it must not,
// and either way every answer must be the exact winding number's (the checks one by one:
// test_shortcut_checks.cpp). Then the deep points that
// probe D: each inside, at its brute-force distance to the surface, kept apart.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "data/dataset_io.hpp"
#include "inside_test_util.hpp"
#include "mesh_builders.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;
using namespace cadmate::inside_test;
namespace fs = std::filesystem;

namespace {

// A unit box with one triangle missing: a crack, so not closed by its edges.
Mesh cracked_box() {
    Mesh m = box(1.0, 1.0, 1.0);
    m.triangles.pop_back();
    return m;
}

// The geometry of one part of a real assembly (nullptr and a test failure when it is missing).
std::shared_ptr<const PartGeometry> real_part_geometry(const fs::path& assembly_dir, const std::string& part_id) {
    std::vector<std::string> warnings;
    const Assembly a = load_assembly(assembly_dir.string(), warnings);
    for (const Part& p : a.parts)
        if (p.id == part_id) return build_part_geometry(*p.mesh);
    ADD_FAILURE() << assembly_dir << " has no " << part_id;
    return nullptr;
}

struct Case {
    std::string name;
    Mesh mesh;
    bool clean;  // a clean solid: the shortcut must survive the checks
};

std::vector<Case> synthetic_cases() {
    return {
        {"box", box(2.0, 1.0, 0.6), true},
        {"cylinder", cylinder(0.4, 1.0, 32, Polygon::Inscribed), true},
        {"tube", tube(0.5, 0.3, 0.8, 24), true},
        {"plate with hole", plate_with_hole(1.0, 0.2, 0.25, 32), true},
        // A hollow box: the inner shell faces inward, the cavity has winding number 0.
        {"hollow box", merged(box(2, 2, 2), inverted(box(1, 1, 1))), true},
        // Inside out: winding number -1 inside, every face normal pointing in.
        {"inverted box", inverted(box(1.0, 1.0, 1.0)), false},
        // Two shells the same way round: winding number 2 in the inner box, 1 between them.
        {"nested boxes", merged(box(2, 2, 2), box(1, 1, 1)), false},
        {"overlapping boxes", merged(box(1, 1, 1), box(1, 1, 1), Eigen::Vector3f(0.5f, 0.3f, 0.2f)), false},
    };
}

// The hierarchical winding number (dipole terms for nodes beyond 2 radii) against the exact
// sum on every probe point: inside() of a part without the shortcut rests on it. Off the
// surface of a closed mesh the exact value is an integer, so an error under 0.25 keeps every
// answer on its side of 0.5 with 0.25 to spare (2026-12-18: at most 0.047 on these meshes,
// 0.157 over the real set's 43 parts that go without the shortcut, bench/RESULTS.md).
void expect_hierarchical_near_exact(const PartGeometry& g, const std::string& what, uint64_t seed, int random_count) {
    double worst = 0;
    size_t n = 0;
    for (const Vec3& p : probe_points(g, seed, random_count)) {
        worst = std::max(worst, std::abs(winding_number(g, p) - winding_number_exact(g, p)));
        ++n;
    }
    EXPECT_GT(n, size_t(random_count)) << what;
    EXPECT_LT(worst, 0.25) << what;
}

}  // namespace

TEST(InsideNess, ChecksKeepTheShortcutExactlyOnCleanSolids) {
    for (const Case& c : synthetic_cases()) {
        const auto g = build_part_geometry(c.mesh);
        ASSERT_TRUE(g->integer_winding) << c.name << ": every case is closed by its edges, consistently oriented";
        EXPECT_EQ(g->closed, c.clean) << c.name;
        EXPECT_GT(expect_inside_is_exact(*g, c.name, 7, 1500), 1000u) << c.name;
    }
}

// A mesh that is not closed by its edges never takes the shortcut, and the hierarchical
// winding number still gives the exact one's answer away from the crack.
TEST(InsideNess, OpenMeshesUseTheWindingNumber) {
    const auto g = build_part_geometry(cracked_box());
    EXPECT_FALSE(g->integer_winding);
    EXPECT_FALSE(g->closed);
    EXPECT_GT(expect_inside_is_exact(*g, "cracked box", 11, 1500), 1000u);
}

TEST(InsideNess, DeepPointsAreInsideAtTheirBruteForceDepthAndApart) {
    std::vector<Case> cases = synthetic_cases();
    cases.push_back({"cracked box", cracked_box(), false});
    for (const Case& c : cases) {
        const auto g = build_part_geometry(c.mesh);
        // Inside out, no point has winding number >= 0.5: nothing is inside, nothing is deep.
        if (c.name == "inverted box") {
            EXPECT_TRUE(g->deep.empty());
            continue;
        }
        ASSERT_FALSE(g->deep.empty()) << c.name;
        EXPECT_LE(g->deep.size(), 8u) << c.name;
        for (size_t a = 0; a < g->deep.size(); ++a) {
            const DeepPoint& d = g->deep[a];
            EXPECT_GE(winding_number_exact(*g, d.p), 0.5) << c.name << " deep point " << a;
            EXPECT_NEAR(d.depth, brute_distance(*g, d.p), 1e-12) << c.name << " deep point " << a;
            if (a > 0) EXPECT_LE(d.depth, g->deep[a - 1].depth) << c.name << ": deepest first";
            for (size_t b = a + 1; b < g->deep.size(); ++b)
                EXPECT_GE((g->deep[b].p - d.p).norm(), d.depth) << c.name << ": points " << a << ", " << b;
        }
    }
    // A 2 x 1 x 0.6 box is at most 0.3 deep; the deepest point found is within half a grid
    // cell (of the 14 across each side) of that.
    const auto g = build_part_geometry(box(2.0, 1.0, 0.6));
    EXPECT_LE(g->deep[0].depth, 0.3 + 1e-12);
    EXPECT_GE(g->deep[0].depth, 0.3 - 0.5 * 0.6 / 14);
    // The mesh stores float vertices: the faces are at the float half extents.
    const double hx = float(1.0), hy = float(0.5), hz = float(0.5 * 0.6);
    for (const DeepPoint& d : g->deep) {
        const Vec3 q = d.p.cwiseAbs();
        EXPECT_NEAR(d.depth, std::min({hx - q.x(), hy - q.y(), hz - q.z()}), 1e-12) << "closed form";
    }
}

// Real meshes: parts that keep the shortcut and parts that lose it (closed by their edges,
// but their surfaces cross themselves: overlapping or interpenetrating shells; docs/
// collisions.md "Inside-ness in practice").
TEST(InsideNess, RealPartsAgreeWithTheExactWindingNumber) {
    const fs::path root = fs::path(CADMATE_REAL_DATA_DIR).lexically_normal();
    if (!fs::is_directory(root)) GTEST_SKIP() << "real data folder " << root << " not found; skipping";
    struct RealCase {
        const char* assembly;
        const char* part;
        bool shortcut;
    };
    const RealCase cases[] = {
        {"automate_isaacgymenvs/00014", "Part_0", true},  {"automate_isaacgymenvs/00014", "Part_1", true},
        {"automate_isaacgymenvs/00175", "Part_1", false}, {"automate_isaacgymenvs/00726", "Part_1", false},
        {"ikea_furniture_clvrai/bookcase_expedit_0373", "Part_8", true},
        {"ikea_furniture_clvrai/bookcase_expedit_0373", "Part_9", false},
        // Passed the sampled self-check of before 2026-12-18; two pairs of its triangles cross
        // (the crossing test).
        {"furniture_bench/lamp", "Part_2", false},
        // Passed the old sampled self-check and pass the test of triangles without a common vertex; in
        // flat caps, triangles of one fan overlap (30 and 10 such pairs, found with exact
        // arithmetic by scripts/exact_fan_crossings.py): the fan test.
        {"automate_isaacgymenvs/00506", "Part_0", false},
        {"automate_isaacgymenvs/00700", "Part_0", false},
    };
    for (const RealCase& c : cases) {
        const auto g = real_part_geometry(root / c.assembly, c.part);
        ASSERT_NE(g, nullptr);
        const std::string what = std::string(c.assembly) + " " + c.part;
        EXPECT_TRUE(g->integer_winding) << what;
        EXPECT_EQ(g->closed, c.shortcut) << what;
        EXPECT_GT(expect_inside_is_exact(*g, what, 13, 600), 400u) << what;
        expect_hierarchical_near_exact(*g, what, 19, 200);
    }
}

// On every case above, and a finer tube (more levels of dipoles).
TEST(InsideNess, HierarchicalWindingNumberIsNearTheExactSum) {
    std::vector<Case> cases = synthetic_cases();
    cases.push_back({"cracked box", cracked_box(), false});
    cases.push_back({"fine tube", tube(0.5, 0.3, 0.8, 256), true});
    for (const Case& c : cases) expect_hierarchical_near_exact(*build_part_geometry(c.mesh), c.name, 17, 500);
}

// furniture_bench/lamp Part_2 is closed and consistently oriented, passed the sampled
// self-check the build had before, and crosses itself in two pairs of triangles. Before the crossing test this
// point, 0.096 from the part and outside it (exact winding number 0), read as inside: its
// closest feature is a sharp edge of the crossing region, whose pseudo-normal points the
// wrong way. In a pair test it would have been a surface point 0.096 deep.
TEST(InsideNess, CrossingSurfacesLoseTheShortcut) {
    const fs::path dir = fs::path(CADMATE_REAL_DATA_DIR).lexically_normal() / "furniture_bench" / "lamp";
    if (!fs::is_directory(dir)) GTEST_SKIP() << "real data folder " << dir << " not found; skipping";
    const auto g = real_part_geometry(dir, "Part_2");
    ASSERT_NE(g, nullptr);
    ASSERT_TRUE(g->integer_winding);
    EXPECT_FALSE(g->closed);
    const Vec3 p(2.3597, -0.0423562, 0.463196);
    EXPECT_NEAR(winding_number_exact(*g, p), 0.0, 1e-6);
    EXPECT_NEAR(brute_distance(*g, p), 0.0964, 1e-4);
    EXPECT_FALSE(inside(*g, p));
    EXPECT_EQ(depth_inside(*g, p), 0.0);
    // Clean solids, a hollow one among them, have no crossing: they keep the shortcut (the
    // first test), and so do the synthetic workload's parts (geometry_fingerprint unchanged).
}
