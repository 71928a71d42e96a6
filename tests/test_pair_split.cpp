// The pair test's verdicts do not depend on its walk's state, so its walk may be split into
// pieces that run apart (hd::split_pair_test, the GPU's pieces): against the whole test on
// near-contact pairs, band cases (max(P, D) within delta of eps) included.
//  - Whether the separation is wanted (tol.step: 0 never, eps and 4 eps the sweeps') changes
//    which subtrees the walk opens to refine it; the collision flag and depth must not change.
//  - The split form (1, 3 and 63 pieces a direction) must give test_pair's flag and depth bit for
//    bit, and a clearance that is sound: pushing the part by less keeps the test clear.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "sweep/hd/hd_pair_test.hpp"
#include "sweep/pair_test.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;

namespace {

constexpr double kEps = 0.01;

struct Part {
    std::string name;
    std::shared_ptr<const PartGeometry> geom;
};

Part part(std::string name, const Mesh& m) { return {std::move(name), build_part_geometry(m)}; }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Case {
    const Part* a;
    const Part* b;
    RigidTransform ta, tb;
    std::string what;
};

// Pegs pressed into their hole's wall (the throughput batch's hard poses), offsets around the
// band, and random boxes and cylinders pushed into each other face-on or turned, with an open
// cube among them (its winding number is not an integer: the other refinement rule).
std::vector<Case> cases(const std::vector<Part>& parts, uint64_t seed, int count) {
    Rng rng(seed);
    std::vector<Case> out;
    for (int k = 0; k < count; ++k) {
        Case c;
        if (k % 3 == 0) {
            c.a = &parts[0];  // peg
            c.b = &parts[1];  // plate
            const double o = rng.uniform(0.5 * kEps, 1.6 * kEps), angle = rng.uniform(-M_PI, M_PI);
            c.ta = pose_transform(Pose{o * std::cos(angle), o * std::sin(angle), rng.uniform(-0.15, 0.15), 0, 0,
                                       rng.uniform(-M_PI, M_PI)});
            c.tb = pose_transform(Pose{0, 0, 0, 0, 0, 0});
        } else {
            c.a = &parts[2 + rng.next() % (parts.size() - 2)];
            c.b = &parts[2 + rng.next() % (parts.size() - 2)];
            Pose pa, pb;
            for (int i = 0; i < 3; ++i) pa[i] = rng.uniform(-0.2, 0.2);
            for (int i = 3; i < 6; ++i) pa[i] = rng.uniform(-M_PI, M_PI);
            pb = pa;
            if (k % 3 == 2)
                for (int i = 3; i < 6; ++i) pb[i] = rng.uniform(-M_PI, M_PI);
            // B moved from A's centre along a random direction to where the test's verdict
            // turns (bisection: a depth near eps), then by -2 eps .. 4 eps from there: the
            // band, pressed but clear, and apart by a few eps.
            const Vec3 u = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
            const auto at_reach = [&](double r) {
                Pose q = pb;
                for (int i = 0; i < 3; ++i) q[i] = pa[i] + r * u[i];
                return q;
            };
            const PairTolerance none = sweep_tolerance(kEps, 0);
            double lo = 0, hi = 2;  // lo collides (centres together), hi is apart
            for (int it = 0; it < 30; ++it) {
                const double mid = 0.5 * (lo + hi);
                const bool hit = test_pair(*c.a->geom, pose_transform(pa), *c.b->geom, pose_transform(at_reach(mid)), none).collide;
                (hit ? lo : hi) = mid;
            }
            pb = at_reach(hi + rng.uniform(-2 * kEps, 4 * kEps));
            c.ta = pose_transform(pa);
            c.tb = pose_transform(pb);
        }
        c.what = c.a->name + " vs " + c.b->name + " case " + std::to_string(k);
        out.push_back(c);
    }
    return out;
}

// A speck (a cube of side 0.0011: every node's ball smaller than delta) on one mesh with a
// box 0.1 above it (two shells), the speck just deeper than eps below a unit cube's top face
// and the box clear of it, turned at random about the speck: the walk meets the speck inside
// at depth ~eps with no contact yet (the part's deep points are in the box, outside), where a
// walk that wants the separation opens nodes that a bound already cleared (separation-only:
// an old rule counted depths found there as collisions), and one that does not clears them.
Mesh speck_and_box() {
    Mesh m = cube(0.0011);
    const Mesh b = box(0.3, 0.3, 0.1);
    const uint32_t base = uint32_t(m.vertices.size());
    for (const Eigen::Vector3f& v : b.vertices) m.vertices.push_back(v + Eigen::Vector3f(0, 0, 0.15f));
    for (const auto& t : b.triangles) m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    return m;
}

std::vector<Case> speck_cases(const Part& speck, const Part& cube, uint64_t seed, int count) {
    Rng rng(seed);
    std::vector<Case> out;
    for (int k = 0; k < count; ++k) {
        Case c;
        c.a = k % 2 ? &speck : &cube;
        c.b = k % 2 ? &cube : &speck;
        // Tilted at most 0.3 rad: the box stays above the face.
        const Pose ps{rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0.5 - rng.uniform(1.02 * kEps, 1.13 * kEps),
                      rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-M_PI, M_PI)};
        (k % 2 ? c.ta : c.tb) = pose_transform(ps);
        (k % 2 ? c.tb : c.ta) = pose_transform(Pose{0, 0, 0, 0, 0, 0});
        c.what = c.a->name + " vs " + c.b->name + " speck case " + std::to_string(k);
        out.push_back(c);
    }
    return out;
}

std::vector<Part> test_parts() {
    std::vector<Part> p;
    p.push_back(part("peg(r 0.3, h 0.8, 64 inscribed)", cylinder(0.3, 0.8, 64, Polygon::Inscribed)));
    p.push_back(part("plate(2 x 2 x 0.4, hole r 0.3, 64 circumscribed)", plate_with_hole(2, 0.4, 0.3, 64)));
    p.push_back(part("cube(0.5)", cube(0.5)));
    p.push_back(part("box(0.6, 0.4, 0.5)", box(0.6, 0.4, 0.5)));
    p.push_back(part("cylinder(0.25, 0.5, 24 inscribed)", cylinder(0.25, 0.5, 24, Polygon::Inscribed)));
    p.push_back(part("cube(0.5) with a 0.1 window", cube_with_window(0.5, 0.1)));
    return p;
}

PairTolerance tolerance(double step) { return sweep_tolerance(kEps, step); }

// The parts and a test's cases over them (cases point into the parts: not copied).
struct CaseSet {
    std::vector<Part> parts = test_parts();
    Part speck = part("speck cube(0.0011) and box", speck_and_box()), unit = part("cube(1)", cube(1));
    std::vector<Case> all;
    CaseSet(uint64_t seed, int count, uint64_t speck_seed, int specks) : all(cases(parts, seed, count)) {
        for (const Case& c : speck_cases(speck, unit, speck_seed, specks)) all.push_back(c);
    }
    CaseSet(const CaseSet&) = delete;
};

// A case's parts and poses as the hd functions take them.
struct HdCase {
    hd::GeomView A, B;
    hd::Rigid TA, TB;
    explicit HdCase(const Case& c) : A(view(*c.a->geom)), B(view(*c.b->geom)), TA(to_hd(c.ta)), TB(to_hd(c.tb)) {}
};

}  // namespace

TEST(PairSplit, VerdictDoesNotDependOnWhetherTheSeparationIsWanted) {
    int collide = 0, clear = 0, refined = 0;
    const CaseSet set(20261225, 90, 20261227, 20);
    for (const Case& c : set.all) {
        const auto [A, B, TA, TB] = HdCase(c);
        const PairResult none = hd::test_pair(A, TA, B, TB, tolerance(0));
        for (double step : {kEps, 4 * kEps}) {
            const PairResult r = hd::test_pair(A, TA, B, TB, tolerance(step));
            EXPECT_EQ(r.collide, none.collide) << c.what << " step " << step;
            EXPECT_TRUE(same_bits(r.depth, none.depth)) << c.what << " step " << step << ": " << r.depth << " vs " << none.depth;
            refined += r.patches != none.patches;
        }
        (none.collide ? collide : clear) += 1;
    }
    std::cout << "[ separation wanted ] " << collide << " collide, " << clear << " clear, " << refined
              << " walks that differed\n";
    EXPECT_GE(collide, 15);
    EXPECT_GE(clear, 15);
    EXPECT_GE(refined, 15);  // the rules differed in the walks, not only in name
}

TEST(PairSplit, PiecesGiveTheWholeTestsVerdictBitForBit) {
    int collide = 0, clear = 0, split = 0, pushed = 0;
    const CaseSet set(20261226, 60, 20261228, 10);
    for (const Case& c : set.all) {
        const auto [A, B, TA, TB] = HdCase(c);
        const PairTolerance tol = tolerance(kEps);
        const PairResult whole = hd::test_pair(A, TA, B, TB, tol);
        (whole.collide ? collide : clear) += 1;
        for (uint32_t want : {1u, 3u, 63u}) {
            hd::PairEntry entries[2 * hd::kPairPieceCap];
            hd::PairSplit sp;
            hd::split_pair_test(A, TA, B, TB, tol, want, hd::kPairPieceCap, entries, &sp);
            split += !sp.decided && sp.count[0] + sp.count[1] > 2;
            const PairResult r = hd::test_pair_split(A, TA, B, TB, tol, want);
            const std::string what = c.what + " split " + std::to_string(want);
            ASSERT_EQ(r.collide, whole.collide) << what;
            EXPECT_TRUE(same_bits(r.depth, whole.depth)) << what << ": " << r.depth << " vs " << whole.depth;
            if (want != 3 || r.collide || !(r.clearance > 0)) continue;
            // The split's own clearance: A pushed by less than it along random directions.
            Rng rng(uint64_t(want) * 7919 + uint64_t(pushed));
            for (int d = 0; d < 2; ++d) {
                const Vec3 u = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
                RigidTransform moved = c.ta;
                moved.t += (0.999 * r.clearance) * u;
                EXPECT_FALSE(hd::test_pair(A, to_hd(moved), B, TB, tol).collide) << what << " pushed " << r.clearance;
            }
            ++pushed;
        }
    }
    std::cout << "[ split ] " << collide << " collide, " << clear << " clear, " << split << " split tests, " << pushed
              << " clearances pushed\n";
    EXPECT_GE(collide, 10);
    EXPECT_GE(clear, 10);
    EXPECT_GE(split, 60);  // most tests really ran in pieces
    EXPECT_GE(pushed, 10);
}
