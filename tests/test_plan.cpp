// Assembly-by-disassembly planner (issue 10): a hand-made peg in a hole (axis-aligned and
// tilted), a part that needs an L-shaped path, small synthetic assemblies with their
// trajectories stripped, interlocked parts and parts overlapping at rest. Every plan is
// re-swept here with the engine, independently of the planner's own validation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "data/mesh_io.hpp"
#include "execute/execute.hpp"
#include "import/import_assembly.hpp"
#include "mesh_builders.hpp"
#include "plan/plan_dataset.hpp"
#include "plan/plan_placement.hpp"
#include "plan/stripped.hpp"
#include "synth/synth.hpp"

using namespace cadmate;
using namespace cadmate::plan;
namespace meshes = cadmate::test_meshes;

namespace {

Mesh moved(Mesh m, const Vec3& by, const Mat3& R = Mat3::Identity()) {
    for (auto& v : m.vertices) v = (R * (v.cast<double>() + by)).cast<float>();
    return m;
}

Mesh merged(const std::vector<Mesh>& ms) {
    Mesh out;
    for (const Mesh& m : ms) {
        const uint32_t o = uint32_t(out.vertices.size());
        out.vertices.insert(out.vertices.end(), m.vertices.begin(), m.vertices.end());
        for (auto t : m.triangles) out.triangles.push_back({t[0] + o, t[1] + o, t[2] + o});
    }
    return out;
}

Mesh box_at(const Vec3& lo, const Vec3& hi, const Mat3& R = Mat3::Identity()) {
    const Vec3 s = hi - lo;
    return moved(meshes::box(s.x(), s.y(), s.z()), 0.5 * (lo + hi), R);
}

// World meshes -> a normalised assembly (base: the largest box), no trajectories.
Assembly assembly_of(std::vector<Mesh> meshes, const std::string& id) {
    std::vector<import::WorldMesh> parts;
    for (size_t i = 0; i < meshes.size(); ++i) parts.push_back({std::move(meshes[i]), "m" + std::to_string(i)});
    import::ImportOptions o;
    o.id = id;
    return import::import_meshes(parts, o).assembly;
}

double angle_deg(const Vec3& a, const Vec3& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// The independent check: the planned GT, executed as the reward path does, swept clean, and
// each part's trajectory sums to its final pose.
void expect_collision_free(const Assembly& a, double eps) {
    ASSERT_TRUE(a.has_order);
    ASSERT_EQ(a.order.size(), a.movable_count());
    for (const Part& p : a.parts) {
        ASSERT_TRUE(p.has_trajectory) << p.id;
        Pose end = p.initial_pose;
        for (const Action& act : p.trajectory) end = add(end, act);
        for (int c = 0; c < 6; ++c) EXPECT_NEAR(end[size_t(c)], p.final_pose[size_t(c)], 1e-6) << p.id;
        if (p.id == a.base) EXPECT_TRUE(p.trajectory.empty());
    }
    GeometryCache cache;
    const auto g = cache.get(a);
    const Execution ex = execute_rollout(a, parse_plain(gt_plain_text(a)));
    ASSERT_EQ(ex.moves.size(), a.movable_count());
    SweepOptions opt;
    opt.eps = eps;
    for (const auto& mv : ex.moves) {
        const TurnCollision tc = sweep_move(a, *g, mv, opt);
        EXPECT_FALSE(tc.collided) << a.id << " " << a.parts[size_t(mv.part)].id
                                  << (tc.contact ? " with " + tc.contact->with : "");
    }
}

// Plate 6 x 6 x 2 with a hole of radius 0.5 along z; a peg of radius 0.45, length 3, resting
// in it flush with the plate's bottom and standing 1 out of the top. A floor under the plate
// (part of the base) makes the hole blind when `blind`.
std::vector<Mesh> peg_in_hole(bool blind, const Mat3& R) {
    Mesh plate = moved(meshes::plate_with_hole(6, 2, 0.5, 16), Vec3::Zero(), R);
    if (blind) plate = merged({plate, box_at({-3, -3, -1.6}, {3, 3, -1.001}, R)});
    return {plate, moved(meshes::cylinder(0.45, 3, 16, meshes::Polygon::Inscribed), Vec3(0, 0, 0.5), R)};
}

}  // namespace

TEST(PlanPegInHole, FindsTheAxialRemoval) {
    const Assembly a = assembly_of(peg_in_hole(false, Mat3::Identity()), "peg");
    const AssemblyPlan p = plan_one(a, PlanOptions{}, 0);
    ASSERT_EQ(p.status, PlanStatus::Planned) << p.reason;
    ASSERT_EQ(p.disassembly.removals.size(), 1u);
    // Through hole: +z (2.2 to clear) and -z (3.2) are both free; the shorter escape wins.
    EXPECT_LT(angle_deg(p.disassembly.removals[0].direction(), Vec3::UnitZ()), 5.0);
    EXPECT_EQ(p.planned.order, std::vector<std::string>{"Part_1"});
    // Insertion (the last action) comes straight down the axis.
    const Action& ins = p.planned.parts[1].trajectory.back();
    EXPECT_LT(angle_deg(Vec3(ins[0], ins[1], ins[2]), -Vec3::UnitZ()), 5.0);
    EXPECT_TRUE(p.check.ok) << p.check.problem;
    expect_collision_free(p.planned, 0.01);
}

TEST(PlanPegInHole, FindsATiltedAxisInABlindHole) {
    const Mat3 R = euler_xyz_matrix(0.5, -0.3, 0.8);
    const Assembly a = assembly_of(peg_in_hole(true, R), "peg-tilted");
    const AssemblyPlan p = plan_one(a, PlanOptions{}, 0);
    ASSERT_EQ(p.status, PlanStatus::Planned) << p.reason;
    EXPECT_LT(angle_deg(p.disassembly.removals[0].direction(), R * Vec3::UnitZ()), 5.0);
    expect_collision_free(p.planned, 0.01);
}

TEST(PlanPegInHole, IsDeterministic) {
    const Assembly a = assembly_of(peg_in_hole(false, Mat3::Identity()), "peg");
    PlanOptions o;
    o.seed = 3;
    const AssemblyPlan x = plan_one(a, o, 0), y = plan_one(a, o, 0);
    ASSERT_EQ(x.status, PlanStatus::Planned);
    EXPECT_EQ(x.planned.parts[1].initial_pose, y.planned.parts[1].initial_pose);
    EXPECT_EQ(x.planned.parts[1].trajectory, y.planned.parts[1].trajectory);
}

TEST(PlanTwoSegment, SlidesOutFromUnderARoofThenLifts) {
    // A 1-cube in a pocket: floor below, a roof flush on its top over x < 0.8, walls 0.05 away
    // at the sides and 0.1 behind (-x), a wall 1 ahead (+x). Out: +x about 1, then +z.
    std::vector<Mesh> base = {box_at({-0.6, -1.05, -0.5}, {2.5, 1.05, -0.001}),  // floor
                              box_at({-0.6, -1.05, 1.0}, {0.8, 1.05, 1.5}),      // roof
                              box_at({-0.6, -0.5, 0.01}, {-0.1, 0.5, 0.95}),     // back wall
                              box_at({2.0, -1.05, 0.01}, {2.5, 1.05, 2.0}),      // front wall
                              box_at({-0.05, 0.55, 0.01}, {1.95, 1.05, 0.95}),   // side walls
                              box_at({-0.05, -1.05, 0.01}, {1.95, -0.55, 0.95})};
    const Assembly a = assembly_of({merged(base), box_at({0, -0.5, 0}, {1, 0.5, 1})}, "pocket");
    PlanOptions o;
    const AssemblyPlan p = plan_one(a, o, 0);
    ASSERT_EQ(p.status, PlanStatus::Planned) << p.reason;
    const auto& r = p.disassembly.removals.at(0);
    ASSERT_EQ(r.segments.size(), 2u);
    EXPECT_LT(angle_deg(r.segments[0], Vec3::UnitX()), 5.0);
    EXPECT_LT(angle_deg(r.segments[1], Vec3::UnitZ()), 5.0);
    expect_collision_free(p.planned, 0.01);
    o.two_segment = false;
    const AssemblyPlan straight = plan_one(a, o, 0);
    EXPECT_EQ(straight.status, PlanStatus::Failed);
}

TEST(PlanSynthetic, StrippedAssembliesArePlannedCollisionFree) {
    SynthOptions so;
    so.seed = 11;
    so.min_parts = 2;
    so.max_parts = 4;
    so.segments = 8;
    for (int i = 0; i < 3; ++i) {
        const Assembly a = stripped(synth_assembly(so, i));
        const AssemblyPlan p = plan_one(a, PlanOptions{}, 0);
        ASSERT_EQ(p.status, PlanStatus::Planned) << a.id << ": " << p.reason;
        EXPECT_EQ(p.planned.base, a.base);
        for (size_t k = 0; k < a.parts.size(); ++k)
            EXPECT_EQ(p.planned.parts[k].final_pose, a.parts[k].final_pose);
        expect_collision_free(p.planned, 0.01);
    }
}

TEST(PlanUnplannable, InterlockedRingIsReportedWithAReason) {
    // A ring on a bar between two end plates wider than the ring: it slides, but never off.
    const Mat3 toX = euler_xyz_matrix(0, M_PI / 2, 0);  // z -> x
    const Mesh base = merged({box_at({-3, -0.3, -0.3}, {3, 0.3, 0.3}), box_at({-3.6, -1.5, -1.5}, {-3.1, 1.5, 1.5}),
                              box_at({3.1, -1.5, -1.5}, {3.6, 1.5, 1.5})});
    const Mesh ring = moved(meshes::tube(1.2, 0.6, 1, 16), Vec3::Zero(), toX);
    const Assembly a = assembly_of({base, ring}, "interlocked");
    const AssemblyPlan p = plan_one(a, PlanOptions{}, 0);
    EXPECT_EQ(p.status, PlanStatus::Failed);
    EXPECT_NE(p.reason.find("no collision-free removal"), std::string::npos) << p.reason;
    EXPECT_NE(p.reason.find("Part_1"), std::string::npos) << p.reason;
    ASSERT_EQ(p.disassembly.stuck.size(), 1u);
    EXPECT_NE(p.disassembly.stuck[0].find("blocked by Part_0"), std::string::npos) << p.disassembly.stuck[0];
    const auto j = plan_json(p, a);
    EXPECT_EQ(j["status"], "failed");
    EXPECT_FALSE(j["reason"].get<std::string>().empty());
}

TEST(PlanCli, ImportThenPlanWritesDatasetAndReport) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("cadmate-plan-cli-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "peg");
    fs::create_directories(dir / "ring");
    const auto peg = peg_in_hole(false, Mat3::Identity());
    write_mesh((dir / "peg" / "a_plate.obj").string(), peg[0]);
    write_mesh((dir / "peg" / "b_peg.obj").string(), peg[1]);
    const Mat3 toX = euler_xyz_matrix(0, M_PI / 2, 0);
    write_mesh((dir / "ring" / "bar.stl").string(),
               merged({box_at({-3, -0.3, -0.3}, {3, 0.3, 0.3}), box_at({-3.6, -1.5, -1.5}, {-3.1, 1.5, 1.5}),
                       box_at({3.1, -1.5, -1.5}, {3.6, 1.5, 1.5})}));
    write_mesh((dir / "ring" / "ring.stl").string(), moved(meshes::tube(1.2, 0.6, 1, 16), Vec3::Zero(), toX));
    // A block sunk 0.2 into a slab (0.25 normalised), imported with the raised eps recorded.
    fs::create_directories(dir / "sunk");
    write_mesh((dir / "sunk" / "slab.ply").string(), box_at({-4, -4, -1}, {4, 4, 0}));
    write_mesh((dir / "sunk" / "block.ply").string(), box_at({-1, -1, -0.2}, {1, 1, 1.8}));
    const std::string ds = (dir / "ds").string(), out = (dir / "out").string();
    ASSERT_EQ(test::run_cli("import --parts " + (dir / "peg").string() + " --out " + ds).status, 0);
    ASSERT_EQ(test::run_cli("import --parts " + (dir / "ring").string() + " --out " + ds).status, 0);
    ASSERT_EQ(test::run_cli("import --parts " + (dir / "sunk").string() + " --out " + ds + " --raise-eps").status, 0);
    ASSERT_EQ(test::run_cli("plan --dataset " + ds + " --out " + out + " --threads 2").status, 0);
    const Dataset planned = load_dataset(out);
    ASSERT_EQ(planned.assemblies.size(), 2u);  // the interlocked one is left out
    EXPECT_EQ(planned.assemblies[0].id, "peg");
    EXPECT_EQ(planned.assemblies[1].id, "sunk");
    expect_collision_free(planned.assemblies[0], 0.01);
    std::ifstream in(fs::path(out) / "plan_report.json");
    const auto report = nlohmann::json::parse(in);
    EXPECT_EQ(report["summary"]["planned"], 2);
    EXPECT_EQ(report["summary"]["failed"], 1);
    for (const auto& a : report["assemblies"]) {
        if (a["id"] == "ring") {
            EXPECT_EQ(a["status"], "failed");
            EXPECT_NE(a["reason"].get<std::string>().find("no collision-free removal"), std::string::npos);
        }
        if (a["id"] == "sunk") {  // planned at the eps the importer recorded, without --raise-eps
            EXPECT_EQ(a["status"], "planned");
            EXPECT_GT(a["eps"].get<double>() * 1.25, 0.25);
            expect_collision_free(planned.assemblies[1], a["eps"].get<double>());
        }
    }
    fs::remove_all(dir);
}

TEST(PlanUnplannable, OverlapAtRestNeedsRaisedEps) {
    // A block sunk 0.2 into a slab: at eps 0.01 no sweep can start; the raised eps plans it.
    const Assembly a = assembly_of({box_at({-4, -4, -1}, {4, 4, 0}), box_at({-1, -1, -0.2}, {1, 1, 1.8})}, "sunk");
    const AssemblyPlan plain = plan_one(a, PlanOptions{}, 0);
    EXPECT_EQ(plain.status, PlanStatus::Failed);
    EXPECT_NE(plain.reason.find("interpenetrate"), std::string::npos) << plain.reason;
    PlanOptions o;
    o.raise_eps = true;
    const AssemblyPlan raised = plan_one(a, o, 0);
    ASSERT_EQ(raised.status, PlanStatus::Planned) << raised.reason;
    EXPECT_TRUE(raised.disassembly.eps_raised);
    const double depth = 0.2 * 10.0 / 8.0;  // normalised: the assembly's largest side is 8
    EXPECT_GT(raised.disassembly.eps * 1.25, depth);
    EXPECT_LT(angle_deg(raised.disassembly.removals[0].direction(), Vec3::UnitZ()), 5.0);
    expect_collision_free(raised.planned, raised.disassembly.eps);
}

TEST(PlanPlacement, EulerOfInvertsTheSpecConvention) {
    for (const auto& e : {Vec3(0.3, -0.7, 2.0), Vec3(-2.5, 0.2, -1.0), Vec3(0, 0, 0)}) {
        const Pose p = euler_of(euler_xyz_matrix(e.x(), e.y(), e.z()), Vec3::Zero());
        EXPECT_NEAR(p[3], e.x(), 1e-12);
        EXPECT_NEAR(p[4], e.y(), 1e-12);
        EXPECT_NEAR(p[5], e.z(), 1e-12);
    }
}
