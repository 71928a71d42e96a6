// Trajectory sweeps of SPEC 5 (host/sweep/sweep.hpp) on small hand-built assemblies, with
// the first contact checked against closed forms: P is 1-Lipschitz in the moving part's
// displacement, so the first colliding pose of a schedule whose consecutive poses are at
// most `step` apart has max(P, D) in (eps - delta, eps + delta + step].
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <thread>

#include <oneapi/tbb/task_arena.h>

#include "core/rng.hpp"
#include "inside_test_util.hpp"
#include "mesh_builders.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/sweep.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;

namespace {

constexpr double kEps = 0.01, kDelta = kEps / 4, kStep = 0.01;
constexpr double kTol = 1e-6;  // float32 vertices

Part make_part(const std::string& id, Mesh mesh, Pose pose) {
    Part p;
    p.id = id;
    p.mesh_path = id + ".obj";
    p.mesh = std::make_shared<const Mesh>(std::move(mesh));
    p.initial_pose = p.final_pose = pose;
    return p;
}

Assembly make_assembly(const std::string& id, std::vector<Part> parts) {
    Assembly a;
    a.id = id;
    a.base = parts.front().id;
    a.parts = std::move(parts);
    return a;
}

// Move of `part` from its initial pose; every other part at its initial pose, `placed` as given.
ExecutedMove make_move(const Assembly& a, int part, std::vector<Action> actions, std::vector<char> placed) {
    ExecutedMove mv;
    mv.part = part;
    mv.start = a.parts[part].initial_pose;
    mv.actions = std::move(actions);
    for (const Part& p : a.parts) mv.world.push_back(p.initial_pose);
    mv.placed = std::move(placed);
    return mv;
}

SweepOptions options(bool dense, bool all = false) {
    SweepOptions o;
    o.dense = dense;
    o.collide_with_all = all;
    return o;
}

// The first contact must sit where the closed-form max(P, D) crosses eps: above eps - delta
// (never reported colliding below) and at most eps + delta + step (the previous pose, at most
// step away, was clear). The reported depth is a lower bound of max(P, D).
void expect_first_contact(const TurnCollision& tc, const std::string& with, size_t action, double depth_at_s) {
    ASSERT_TRUE(tc.collided);
    ASSERT_TRUE(tc.contact.has_value());
    EXPECT_EQ(tc.contact->with, with);
    EXPECT_EQ(tc.contact->action, action);
    EXPECT_GT(tc.contact->s, 0.0);
    EXPECT_LT(tc.contact->s, 1.0);
    EXPECT_GT(depth_at_s, kEps - kDelta - kTol) << "s " << tc.contact->s;
    EXPECT_LE(depth_at_s, kEps + kDelta + kStep + kTol) << "s " << tc.contact->s;
    EXPECT_GT(tc.contact->depth, kEps - kDelta);
    EXPECT_LE(tc.contact->depth, depth_at_s + kTol);
}

void expect_same(const TurnCollision& a, const TurnCollision& b, const std::string& what) {
    ASSERT_EQ(a.collided, b.collided) << what;
    ASSERT_EQ(a.contact.has_value(), b.contact.has_value()) << what;
    if (!a.contact) return;
    EXPECT_EQ(a.contact->action, b.contact->action) << what;
    EXPECT_EQ(a.contact->s, b.contact->s) << what;
    EXPECT_EQ(a.contact->with, b.contact->with) << what;
    EXPECT_EQ(a.contact->depth, b.contact->depth) << what;
}

// A 4 x 0.2 x 0.2 bar (Part_2) turning a quarter turn about z through a 0.2 x 0.2 x 1 post
// (Part_1) centred 1.2 from the axis at 45 degrees; the base (Part_0) is far away. At rz = 0
// the bar spans |y| <= 0.1 and at rz = pi/2 it spans |x| <= 0.1: the post (x, y in
// [0.749, 0.949]) misses both. Turning by theta, the post's corner (c + 0.1, c - 0.1) is
// first to reach the bar's leading face y' = -x sin(theta) + y cos(theta) = 0.1, and until a
// second corner enters (theta > 38 deg) max(P, D) = 0.1 - y'(corner): the corner's depth,
// which bounds every other point of the small corner region both share.
const double kPostC = 1.2 / std::sqrt(2.0);

Assembly bar_and_post() {
    return make_assembly("sweep-bar-post", {make_part("Part_0", cube(0.5), {0, 0, -5, 0, 0, 0}),
                                            make_part("Part_1", box(0.2, 0.2, 1), {kPostC, kPostC, 0, 0, 0, 0}),
                                            make_part("Part_2", box(4, 0.2, 0.2), {0, 0, 0, 0, 0, 0})});
}

double bar_corner_depth(double theta) {
    const double x = kPostC + 0.1, y = kPostC - 0.1;
    return 0.1 - (-x * std::sin(theta) + y * std::cos(theta));
}

const Action kQuarterTurn{0, 0, 0, 0, 0, M_PI / 2};

}  // namespace

TEST(Sweep, RotationSweepsBarThroughPostBetweenClearEndPoses) {
    const Assembly a = bar_and_post();
    GeometryCache cache;
    const auto g = cache.get(a);
    // The end poses miss the post.
    const PairTolerance tol;
    for (double rz : {0.0, M_PI / 2})
        EXPECT_FALSE(test_pair(*(*g)[2], pose_transform({0, 0, 0, 0, 0, rz}), *(*g)[1],
                               pose_transform(a.parts[1].initial_pose), tol)
                         .collide);
    const ExecutedMove mv = make_move(a, 2, {kQuarterTurn}, {1, 1, 0});
    for (bool dense : {false, true}) {
        SCOPED_TRACE(dense ? "dense" : "default");
        const TurnCollision tc = sweep_move(a, *g, mv, options(dense));
        ASSERT_TRUE(tc.collided);
        const double theta = tc.contact->s * M_PI / 2;
        EXPECT_LT(theta, 38 * M_PI / 180);  // the single-corner regime of the closed form
        expect_first_contact(tc, "Part_1", 0, bar_corner_depth(theta));
    }
}

TEST(Sweep, UnplacedPartsAreIgnoredUnlessCollideWithAll) {
    const Assembly a = bar_and_post();
    GeometryCache cache;
    const auto g = cache.get(a);
    const ExecutedMove mv = make_move(a, 2, {kQuarterTurn}, {1, 0, 0});  // the post is not placed
    for (bool dense : {false, true}) {
        EXPECT_FALSE(sweep_move(a, *g, mv, options(dense)).collided);
        const TurnCollision all = sweep_move(a, *g, mv, options(dense, true));
        ASSERT_TRUE(all.collided);
        EXPECT_EQ(all.contact->with, "Part_1");
    }
}

// A peg (radius 0.3, 24 segments inscribed, height 0.8) lowered by 1.5 from z = 1.5 into the
// 40-segment circumscribed hole of a 2 x 2 x 0.4 plate: a tight fit, never colliding. Offset
// by 3 eps along x its edge at angle 0 overlaps the hole wall by 0.029 (see
// test_pair_test.cpp); with the peg's bottom v = 1.5 s - 0.9 below the plate's top,
// max(P, D) = min(v, 0.029...) = v for the first contact (v < 0.029).
Assembly peg_and_plate(const std::string& id, double dx) {
    return make_assembly(id, {make_part("Part_0", plate_with_hole(2, 0.4, 0.3, 40), {0, 0, 0, 0, 0, 0}),
                              make_part("Part_1", cylinder(0.3, 0.8, 24, Polygon::Inscribed), {dx, 0, 1.5, 0, 0, 0})});
}

TEST(Sweep, TightPegInsertionIsClear) {
    const Assembly a = peg_and_plate("sweep-peg", 0);
    GeometryCache cache;
    const ExecutedMove mv = make_move(a, 1, {{0, 0, -1.5, 0, 0, 0}}, {1, 0});
    for (bool dense : {false, true}) {
        const TurnCollision tc = sweep_move(a, *cache.get(a), mv, options(dense));
        EXPECT_FALSE(tc.collided) << (dense ? "dense" : "default") << " s "
                                  << (tc.contact ? tc.contact->s : -1) << " depth " << (tc.contact ? tc.contact->depth : -1);
    }
}

TEST(Sweep, OffsetPegInsertionCollidesWithThePlate) {
    const Assembly a = peg_and_plate("sweep-peg-offset", 3 * kEps);
    GeometryCache cache;
    const ExecutedMove mv = make_move(a, 1, {{0, 0, -1.5, 0, 0, 0}}, {1, 0});
    for (bool dense : {false, true}) {
        SCOPED_TRACE(dense ? "dense" : "default");
        const TurnCollision tc = sweep_move(a, *cache.get(a), mv, options(dense));
        ASSERT_TRUE(tc.collided);
        expect_first_contact(tc, "Part_0", 0, 1.5 * tc.contact->s - 0.9);
    }
}

// A 0.2 cube crossing a 2 x 2 x 0.03 plate in one long action (z from 2 to -2): skipping
// must not jump over the plate. With the cube's bottom v = 4 s - 1.885 below the plate's
// top, the plate's top face is v deep in the cube: max(P, D) = v (v <= 0.1) at first contact.
// A first sideways action (clear) makes the descent action 1.
TEST(Sweep, FastMoveThroughThinPlateCollidesInTheRightAction) {
    const Assembly a = make_assembly("sweep-thin-plate", {make_part("Part_0", box(2, 2, 0.03), {0, 0, 0, 0, 0, 0}),
                                                          make_part("Part_1", cube(0.2), {-3, 0.2, 2, 0, 0, 0})});
    GeometryCache cache;
    const ExecutedMove mv = make_move(a, 1, {{3, 0, 0, 0, 0, 0}, {0, 0, -4, 0, 0, 0}}, {1, 0});
    TurnCollision results[2];
    for (bool dense : {false, true}) {
        SCOPED_TRACE(dense ? "dense" : "default");
        results[dense] = sweep_move(a, *cache.get(a), mv, options(dense));
        ASSERT_TRUE(results[dense].collided);
        expect_first_contact(results[dense], "Part_0", 1, 4 * results[dense].contact->s - 1.885);
    }
    expect_same(results[0], results[1], "thin plate");
}

// Dense and skipping sweeps agree exactly on random short moves around a plate with a hole
// and a post (SPEC 5: skipping is only allowed where proven clear).
TEST(Sweep, DefaultAndDenseSweepsAgreeOnRandomMoves) {
    const Mesh plate = plate_with_hole(2, 0.4, 0.3, 40);
    const Mesh post = box(0.3, 0.3, 1.2);
    const std::vector<Assembly> scenes = {
        make_assembly("sweep-random-cube", {make_part("Part_0", plate, {0, 0, 0, 0, 0, 0}),
                                            make_part("Part_1", post, {0.6, 0.6, 0.8, 0, 0, 0}),
                                            make_part("Part_2", cube(0.35), {0, 0, 0, 0, 0, 0})}),
        make_assembly("sweep-random-peg", {make_part("Part_0", plate, {0, 0, 0, 0, 0, 0}),
                                           make_part("Part_1", post, {0.6, 0.6, 0.8, 0, 0, 0}),
                                           make_part("Part_2", cylinder(0.29, 0.8, 24, Polygon::Inscribed),
                                                     {0, 0, 0, 0, 0, 0})})};
    GeometryCache cache;
    Rng rng(99);
    const int kMoves = 300;
    int collided = 0;
    SweepStats dense_total, default_total;
    for (int i = 0; i < kMoves; ++i) {
        const Assembly& a = scenes[i % 2];
        const auto g = cache.get(a);
        ExecutedMove mv = make_move(a, 2, {}, {1, 1, 0});
        mv.start = {rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(0.25, 1.0),
                    rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4)};
        if (i % 5 == 0) mv.start = {rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), 0.9, 0, 0, 0};  // above the hole
        mv.world[2] = mv.start;
        const int n_actions = 1 + int(rng.next() % 3);
        for (int k = 0; k < n_actions; ++k) {
            Action act;
            for (int c = 0; c < 3; ++c) act[c] = rng.uniform(-0.35, 0.35);
            for (int c = 3; c < 6; ++c) act[c] = rng.uniform(-0.3, 0.3);
            if (i % 5 == 0) act = {0, 0, -0.4, 0, 0, 0};
            mv.actions.push_back(act);
        }
        SweepStats sd, sk;
        const TurnCollision dense = sweep_move(a, *g, mv, options(true), &sd);
        const TurnCollision skipping = sweep_move(a, *g, mv, options(false), &sk);
        expect_same(skipping, dense, "move " + std::to_string(i));
        EXPECT_EQ(sd.checked, sd.poses);
        EXPECT_EQ(sk.poses, sd.poses) << "move " << i;  // same schedule, same stopping pose
        collided += dense.collided;
        dense_total.add(sd);
        default_total.add(sk);
    }
    std::cout << "[ random moves ] " << kMoves << " moves, " << collided << " collided; poses checked: dense "
              << dense_total.checked << ", default " << default_total.checked << "\n";
    EXPECT_GE(collided, kMoves / 5);
    EXPECT_LE(collided, kMoves * 4 / 5);
}

TEST(Sweep, ActionDisplacementBoundClosedForm) {
    EXPECT_DOUBLE_EQ(action_displacement_bound({3, 4, 0, 0.1, -0.2, 0.3}, 2), 5 + 0.6 * 2);
    EXPECT_DOUBLE_EQ(action_displacement_bound({0, 0, 0, 0, 0, 0}, 7), 0);
    EXPECT_DOUBLE_EQ(action_displacement_bound({-1, 2, -2, 0, 0, -1.5}, 0.5), 3 + 0.75);
}

// The bound really bounds the motion: over any sub-interval [s0, s1] of a random action, no
// point within the radius moves more than (s1 - s0) * bound (what a dense schedule relies on).
TEST(Sweep, ActionDisplacementBoundBoundsEveryPointMotion) {
    Rng rng(5);
    for (int trial = 0; trial < 200; ++trial) {
        Pose p;
        Action a;
        for (int k = 0; k < 6; ++k) p[k] = rng.uniform(-3, 3), a[k] = rng.uniform(-1.5, 1.5);
        const double radius = rng.uniform(0.1, 3);
        const double bound = action_displacement_bound(a, radius);
        Vec3 x(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        x *= radius / x.norm();
        const double s0 = rng.uniform(), s1 = s0 + (1 - s0) * rng.uniform();
        const Vec3 y0 = pose_transform(lerp_action(p, a, s0)).apply(x);
        const Vec3 y1 = pose_transform(lerp_action(p, a, s1)).apply(x);
        EXPECT_LE((y1 - y0).norm(), (s1 - s0) * bound + 1e-12) << trial;
    }
}

// Far from everything, conservative advancement skips most of the dense schedule; the dense
// schedule itself has consecutive poses at most `step` apart: at least 8 / 0.01 + 1 poses
// for a translation by 8.
TEST(Sweep, SkippingChecksFewerPosesOnALongMoveFarFromEverything) {
    const Assembly a = make_assembly("sweep-far", {make_part("Part_0", plate_with_hole(2, 0.4, 0.3, 40), {0, 0, 0, 0, 0, 0}),
                                                   make_part("Part_1", box(0.3, 0.3, 1.2), {0.6, 0.6, 0.8, 0, 0, 0}),
                                                   make_part("Part_2", cube(0.4), {-4, 0, 4, 0, 0, 0})});
    GeometryCache cache;
    const ExecutedMove mv = make_move(a, 2, {{8, 0, 0, 0, 0, 0}}, {1, 1, 0});
    SweepStats sd, sk;
    EXPECT_FALSE(sweep_move(a, *cache.get(a), mv, options(true), &sd).collided);
    EXPECT_FALSE(sweep_move(a, *cache.get(a), mv, options(false), &sk).collided);
    EXPECT_GE(sd.poses, 801u);
    EXPECT_EQ(sd.checked, sd.poses);
    EXPECT_EQ(sk.poses, sd.poses);
    EXPECT_LT(sk.checked, sd.checked / 2) << "default checked " << sk.checked << " of " << sd.poses;
    EXPECT_LT(sk.pair_tests, sd.pair_tests);
}

namespace {
// Two overlapping boxes in one mesh: closed by its edges, not a clean solid (winding number 2
// in the overlap, pseudo-normals wrong near the inner faces): the build's checks must turn the
// pseudo-normal shortcut off.
Mesh overlapping_boxes() { return inside_test::merged(box(1.0, 1.0, 1.0), box(1.0, 1.0, 1.0), Eigen::Vector3f(0.5f, 0.3f, 0.2f)); }
}  // namespace

// The cache builds an assembly's distinct meshes in parallel (and a part's checks and
// deep-point grid in parallel too) and is asked from many threads at once (a batch's
// assemblies in parallel, a server's requests): every geometry must be the one a build on one
// thread gives, parts sharing a mesh must share it, and an assembly asked for twice must come
// back as the same object.
TEST(Sweep, GeometryCacheBuildsInParallelAsASerialBuildWould) {
    const auto shared_peg = std::make_shared<const Mesh>(cylinder(0.2, 1.0, 24, Polygon::Inscribed));
    std::vector<Assembly> assemblies;
    for (int k = 0; k < 6; ++k) {
        std::vector<Part> parts;
        parts.push_back(make_part("plate", plate_with_hole(2.0 + 0.1 * k, 0.2, 0.25, 8 * (1 + k % 3)), Pose{}));
        parts.push_back(make_part("box", box(1.0, 0.5 + 0.1 * k, 0.3), Pose{}));
        Part a = make_part("peg_a", Mesh{}, Pose{}), b = make_part("peg_b", Mesh{}, Pose{});
        a.mesh = b.mesh = shared_peg;  // two parts, one mesh
        parts.push_back(a);
        parts.push_back(b);
        parts.push_back(make_part("tube", tube(0.5, 0.3, 0.8, 12 + 2 * k), Pose{}));
        parts.push_back(make_part("overlap", overlapping_boxes(), Pose{}));
        assemblies.push_back(make_assembly("a" + std::to_string(k), std::move(parts)));
    }
    GeometryCache cache;
    std::vector<std::shared_ptr<const AssemblyGeometry>> got(3 * assemblies.size());
    {
        std::vector<std::thread> threads;
        for (size_t i = 0; i < got.size(); ++i)
            threads.emplace_back([&, i] { got[i] = cache.get(assemblies[i % assemblies.size()]); });
        for (auto& t : threads) t.join();
    }
    for (size_t i = 0; i < got.size(); ++i) {
        ASSERT_TRUE(got[i]);
        EXPECT_EQ(got[i], got[i % assemblies.size()]) << "one object per assembly id";
    }
    for (size_t i = 0; i < assemblies.size(); ++i) {
        const Assembly& a = assemblies[i];
        ASSERT_EQ(got[i]->size(), a.parts.size());
        EXPECT_EQ((*got[i])[2], (*got[i])[3]) << "parts sharing a mesh share its geometry";
        for (size_t p = 0; p < a.parts.size(); ++p) {
            std::shared_ptr<const PartGeometry> serial;
            tbb::task_arena(1).execute([&] { serial = build_part_geometry(*a.parts[p].mesh); });
            if (a.parts[p].id == "overlap") EXPECT_FALSE(serial->closed) << "the crossing test must catch it";
            if (a.parts[p].id == "box") EXPECT_TRUE(serial->closed);
            const PartGeometry& g = *(*got[i])[p];
            EXPECT_EQ(g.closed, serial->closed) << a.id << " part " << p;
            EXPECT_EQ(g.radius, serial->radius);
            ASSERT_EQ(g.bvh.nodes.size(), serial->bvh.nodes.size());
            EXPECT_EQ(g.bvh.prims, serial->bvh.prims);
            ASSERT_EQ(g.deep.size(), serial->deep.size());
            for (size_t d = 0; d < g.deep.size(); ++d) {
                EXPECT_EQ(g.deep[d].p, serial->deep[d].p);
                EXPECT_EQ(g.deep[d].depth, serial->deep[d].depth);
            }
        }
    }
}

// The batch scheduler's cost estimate counts what a dense sweep of a clear move visits: every
// dense pose once per checked part (the pair tests of SweepStats).
TEST(Sweep, CostEstimateIsTheDenseSweepsPoseTimesPartCount) {
    const Assembly a = make_assembly("sweep-cost", {make_part("Part_0", plate_with_hole(2, 0.4, 0.3, 40), {0, 0, 0, 0, 0, 0}),
                                                    make_part("Part_1", box(0.3, 0.3, 1.2), {0.6, 0.6, 0.8, 0, 0, 0}),
                                                    make_part("Part_2", cube(0.4), {-4, 0, 4, 0, 0, 0}),
                                                    make_part("Part_3", cube(0.2), {4, 4, 4, 0, 0, 0})});
    GeometryCache cache;
    const auto g = cache.get(a);
    const std::vector<std::vector<Action>> moves = {
        {{8, 0, 0, 0, 0, 0}}, {{0, 0, 2, 0, 0, 0}, {0, 0, 0, 0, 0, 90}}, {{-1, 0, 0, 0, 0, 0}, {0, 3, 0, 0, 0, 0}, {0, 0, 0, 45, 0, 0}}};
    for (const auto& actions : moves)
        for (const std::vector<char>& placed : {std::vector<char>{1, 1, 0, 0}, std::vector<char>{1, 0, 0, 1}, std::vector<char>{1, 1, 0, 1}})
            for (bool all : {false, true}) {
                const ExecutedMove mv = make_move(a, 2, actions, placed);
                SweepStats st;
                ASSERT_FALSE(sweep_move(a, *g, mv, options(true, all), &st).collided);
                EXPECT_EQ(sweep_cost_estimate(a, *g, mv, options(true, all)), double(st.pair_tests))
                    << actions.size() << " actions, all " << all;
            }
}
