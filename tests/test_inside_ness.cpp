// Inside-ness as the engine answers it (SPEC 5: generalised winding number >= 0.5), against
// the exact winding number (a solid-angle sum over every triangle): the pseudo-normal
// shortcut where the build's crossing test and self-check kept it, the hierarchical winding
// number elsewhere.
// On clean solids the shortcut must survive the check; on meshes that are closed by their
// edges but are not clean solids (inside out, nested or overlapping shells) it must not,
// and either way every answer must be the exact winding number's. Then the deep points that
// probe D: each inside, at its brute-force distance to the surface, kept apart.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "data/dataset_io.hpp"
#include "mesh_builders.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;
namespace fs = std::filesystem;

namespace {

Mesh inverted(Mesh m) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    return m;
}

// Two meshes as one; `b` shifted by `shift`.
Mesh merged(Mesh a, const Mesh& b, const Eigen::Vector3f& shift = Eigen::Vector3f::Zero()) {
    const uint32_t off = uint32_t(a.vertices.size());
    for (const auto& v : b.vertices) a.vertices.push_back(v + shift);
    for (const auto& t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    return a;
}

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

double brute_distance(const PartGeometry& g, const Vec3& p) {
    double best = 1e300;
    for (const auto& t : g.tri) best = std::min(best, point_triangle_distance(p, g.v[t[0]], g.v[t[1]], g.v[t[2]]));
    return best;
}

// Random points in and around the part, and points just off the surface along vertex
// pseudo-normals at several distances (where a shortcut that should not hold fails first).
std::vector<Vec3> probe_points(const PartGeometry& g, uint64_t seed, int random_count) {
    Rng rng(seed);
    const Vec3 lo = g.box.lo - 0.15 * g.box.size(), size = 1.3 * g.box.size();
    std::vector<Vec3> pts;
    for (int i = 0; i < random_count; ++i)
        pts.push_back(lo + Vec3(rng.uniform(0, 1) * size.x(), rng.uniform(0, 1) * size.y(), rng.uniform(0, 1) * size.z()));
    const double diag = g.box.size().norm();
    const size_t stride = std::max<size_t>(1, g.v.size() / 200);
    for (size_t i = 0; i < g.v.size(); i += stride) {
        const Vec3 n = g.vertex_normal[i].normalized();
        if (!n.allFinite()) continue;
        for (double off : {3e-3, 3e-2, 0.1}) {
            pts.push_back(g.v[i] + off * diag * n);
            pts.push_back(g.v[i] - off * diag * n);
        }
    }
    return pts;
}

// Every probe point off the surface gets the exact winding number's answer. Returns the
// number of points compared (so a caller can see the check was not vacuous).
size_t expect_inside_is_exact(const PartGeometry& g, const std::string& what, uint64_t seed, int random_count) {
    const double diag = g.box.size().norm();
    size_t compared = 0, wrong = 0;
    for (const Vec3& p : probe_points(g, seed, random_count)) {
        const double w = winding_number_exact(g, p);
        // On the surface the winding number jumps; the answer there is not the test's subject.
        if (std::abs(w - 0.5) < 0.05 || brute_distance(g, p) < 1e-7 * diag) continue;
        ++compared;
        if (inside(g, p) != (w >= 0.5)) {
            if (++wrong <= 3)
                ADD_FAILURE() << what << ": inside() at (" << p.transpose() << ") is " << inside(g, p)
                              << ", exact winding number " << w << " (shortcut " << (g.closed ? "on" : "off") << ")";
        }
    }
    EXPECT_EQ(wrong, 0u) << what << ": of " << compared << " points";
    return compared;
}

struct Case {
    std::string name;
    Mesh mesh;
    bool clean;  // a clean solid: the shortcut must survive the self-check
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

TEST(InsideNess, SelfCheckKeepsTheShortcutExactlyOnCleanSolids) {
    for (const Case& c : synthetic_cases()) {
        const auto g = build_part_geometry(c.mesh);
        ASSERT_TRUE(g->watertight) << c.name << ": every case is closed by its edges, consistently oriented";
        EXPECT_EQ(g->closed, c.clean) << c.name;
        EXPECT_GT(expect_inside_is_exact(*g, c.name, 7, 1500), 1000u) << c.name;
    }
}

// A mesh that is not closed by its edges never takes the shortcut, and the hierarchical
// winding number still gives the exact one's answer away from the crack.
TEST(InsideNess, OpenMeshesUseTheWindingNumber) {
    const auto g = build_part_geometry(cracked_box());
    EXPECT_FALSE(g->watertight);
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

// Real meshes: parts that pass the self-check and parts that fail it (closed by their edges
// but with internal sheets; docs/collisions.md "Inside-ness in practice").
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
        // Passes the sampled self-check; two pairs of its triangles cross (the crossing test).
        {"furniture_bench/lamp", "Part_2", false},
        // Pass the sampled self-check and the test of triangles without a common vertex; in
        // flat caps, triangles of one fan overlap (30 and 10 such pairs, found with exact
        // arithmetic by scripts/exact_fan_crossings.py): the fan test.
        {"automate_isaacgymenvs/00506", "Part_0", false},
        {"automate_isaacgymenvs/00700", "Part_0", false},
    };
    for (const RealCase& c : cases) {
        const auto g = real_part_geometry(root / c.assembly, c.part);
        ASSERT_NE(g, nullptr);
        const std::string what = std::string(c.assembly) + " " + c.part;
        EXPECT_TRUE(g->watertight) << what;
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

// furniture_bench/lamp Part_2 is closed and consistently oriented, passes the sampled
// self-check, and crosses itself in two pairs of triangles. Before the crossing test this
// point, 0.096 from the part and outside it (exact winding number 0), read as inside: its
// closest feature is a sharp edge of the crossing region, whose pseudo-normal points the
// wrong way. In a pair test it would have been a surface point 0.096 deep.
TEST(InsideNess, CrossingSurfacesLoseTheShortcut) {
    const fs::path dir = fs::path(CADMATE_REAL_DATA_DIR).lexically_normal() / "furniture_bench" / "lamp";
    if (!fs::is_directory(dir)) GTEST_SKIP() << "real data folder " << dir << " not found; skipping";
    const auto g = real_part_geometry(dir, "Part_2");
    ASSERT_NE(g, nullptr);
    ASSERT_TRUE(g->watertight);
    EXPECT_FALSE(g->closed);
    const Vec3 p(2.3597, -0.0423562, 0.463196);
    EXPECT_NEAR(winding_number_exact(*g, p), 0.0, 1e-6);
    EXPECT_NEAR(brute_distance(*g, p), 0.0964, 1e-4);
    EXPECT_FALSE(inside(*g, p));
    EXPECT_EQ(depth_inside(*g, p), 0.0);
    // Clean solids, a hollow one among them, have no crossing: they keep the shortcut (the
    // first test), and so do the synthetic workload's parts (geometry_fingerprint unchanged).
}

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

}  // namespace

// Each half of the build's crossing test on the crossings it exists for, by construction:
// shells that pass through each other share no vertex (only the first half can see them);
// triangles of one fan that overlap or pierce each other share one (only the second can).
// Neither half flags a clean solid or a flat fan, however high its valence.
TEST(InsideNess, EachHalfOfTheCrossingTestFindsItsCrossings) {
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
        EXPECT_EQ(fan_pairs_cross(*g), c.in_a_fan) << c.name;
        EXPECT_EQ(surface_crosses_itself(*g), c.without_shared_vertex || c.in_a_fan) << c.name;
    }
}
