// Chunk certificates (host/sweep/chunk_certificate.hpp): a proof that over a stretch of an
// action no surface point of either part is deeper than kChunkShift * eps in the other.
// Checked against the brute-force reference (tests/collision_reference.hpp, which shares no
// code with host/sweep): wherever a chunk is proven, the sampled P stays below the bound at
// poses all along it, on and between the sweep's grid; closed-form cases where the proof must
// hold (a tight peg sliding down its hole, a block sliding on a face) and must fail (the chunk
// ends in a penetration); and at the sweep level, default and dense sweeps of insertion-like
// moves agree while certificates do cover poses.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "chunk_motions.hpp"
#include "collision_reference.hpp"
#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "sweep/chunk_certificate.hpp"
#include "sweep/hd/hd_pose.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/sweep.hpp"
#include "test_assemblies.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;
using cadmate::test_assemblies::two_parts;

namespace {

constexpr double kEps = 0.01;

struct Scene {
    Mesh moving, fixed;
    Pose fixed_pose{0, 0, 0, 0, 0, 0};
};

// The moving part's pose along `act` from `start` at s (the sweep's lerp).
Pose pose_at(const Pose& start, const Action& act, double s) {
    Pose p;
    hd::lerp_pose(start.data(), act.data(), s, p.data());
    return p;
}

bool certify(const Scene& sc, const PartGeometry& gx, const PartGeometry& gy, const Pose& start, const Action& act,
             double s0, double s1) {
    const ChunkMotion m = chunk_motion(hd::pose_rigid(sc.fixed_pose.data()), start.data(), act.data(), s0, s1, gx.radius);
    return surfaces_shallow_over_chunk(view(gx), view(gy), m, kEps);
}

// Largest sampled surface penetration (both directions) at pose p: a lower bound of the true P.
double sampled_P(const Scene& sc, const Pose& p, double h) {
    const ref::PlacedMesh X = ref::place(sc.moving, p), Y = ref::place(sc.fixed, sc.fixed_pose);
    ref::SampleOptions o;
    o.h = h;
    return std::max(ref::surface_penetration(X, Y, o).P, ref::surface_penetration(Y, X, o).P);
}

// Tight fit: inscribed 24-gon peg of radius 0.2 in a circumscribed 24-gon hole of radius 0.2.
Scene peg_in_plate() {
    return {cylinder(0.2, 0.5, 24, Polygon::Inscribed), plate_with_hole(1.0, 0.2, 0.2, 24)};
}

}  // namespace

// A peg sliding straight down its tight hole, from above the plate to through it: one proof
// covers the whole slide; moved sideways by 3 eps into the wall it must not be proven.
TEST(ChunkCertificate, TightPegSlidingDownItsHoleIsProvenAndAPressedOneIsNot) {
    const Scene sc = peg_in_plate();
    const auto gx = build_part_geometry(sc.moving), gy = build_part_geometry(sc.fixed);
    const Pose start{0, 0, 0.3, 0, 0, 0};
    const Action down{0, 0, -0.5, 0, 0, 0};
    EXPECT_TRUE(certify(sc, *gx, *gy, start, down, 0.0, 1.0));
    EXPECT_TRUE(certify(sc, *gx, *gy, start, down, 0.25, 0.5));
    // Pushed sideways into the wall while inside the hole: P reaches 0.03 at the end.
    const Pose inside{0, 0, 0, 0, 0, 0};
    const Action sideways{3 * kEps, 0, 0, 0, 0, 0};
    EXPECT_GT(sampled_P(sc, pose_at(inside, sideways, 1.0), 0.01), 2 * kEps);
    EXPECT_FALSE(certify(sc, *gx, *gy, inside, sideways, 0.0, 1.0));
    // A quarter of the way (0.0075 sideways) the peg is still within the bound: a short
    // chunk may be proven, a chunk reaching s = 0.5 (0.015 deep) must not be.
    EXPECT_FALSE(certify(sc, *gx, *gy, inside, sideways, 0.0, 0.5));
}

// A block resting flush on a larger one, sliding across its top face: proven; the same
// slide tilted so the block digs in by 2 eps at the end: not proven.
TEST(ChunkCertificate, BlockSlidingFlushOnAFaceIsProvenAndADiggingOneIsNot) {
    Scene sc{box(0.4, 0.4, 0.2), box(2, 2, 0.5)};
    const auto gx = build_part_geometry(sc.moving), gy = build_part_geometry(sc.fixed);
    const Pose start{-0.5, 0, 0.35, 0, 0, 0};  // bottom at z = 0.25: the big box's top
    EXPECT_TRUE(certify(sc, *gx, *gy, start, {1.0, 0.3, 0, 0, 0, 0.2}, 0.0, 1.0));
    EXPECT_FALSE(certify(sc, *gx, *gy, start, {1.0, 0, -2 * kEps, 0, 0, 0}, 0.0, 1.0));
}

// Soundness against brute force: random motions near contact (the peg in and around its hole
// with small offsets, tilts and turns; a block on a face). Wherever a chunk is proven, the
// reference's sampled P stays within the bound at its ends and at poses between, on and off
// the sweep's grid. Also asserts that proofs are found and refused often enough to mean
// something.
TEST(ChunkCertificate, ProvenChunksStayShallowUnderBruteForce) {
    const std::vector<Scene> scenes = {peg_in_plate(), Scene{box(0.4, 0.4, 0.2), box(2, 2, 0.5)}};
    std::vector<std::shared_ptr<const PartGeometry>> gx, gy;
    for (const Scene& sc : scenes) gx.push_back(build_part_geometry(sc.moving)), gy.push_back(build_part_geometry(sc.fixed));
    Rng rng(2026);
    int proven = 0, refused = 0;
    const double h = 0.01;  // reference sampling: the sampled P is within h of the true one
    for (int i = 0; i < 60; ++i) {
        const int k = i % 2;
        const Scene& sc = scenes[k];
        const chunk_motions::Motion mo = chunk_motions::random_motion(k, rng, kEps);
        const Pose& start = mo.start;
        const Action& act = mo.act;
        const double s0 = mo.s0, s1 = mo.s1;
        if (!certify(sc, *gx[k], *gy[k], start, act, s0, s1)) {
            ++refused;
            continue;
        }
        ++proven;
        for (double f : {0.0, 0.37, 0.5, 0.81, 1.0}) {
            const double s = s0 + f * (s1 - s0);
            EXPECT_LE(sampled_P(sc, pose_at(start, act, s), h), kChunkShift * kEps + 1e-6)
                << "motion " << i << " s " << s << " of [" << s0 << ", " << s1 << "]";
        }
    }
    std::cout << "[ chunk certificates ] " << proven << " proven, " << refused << " refused\n";
    EXPECT_GE(proven, 10);
    EXPECT_GE(refused, 10);
}

// The certificate in pieces (hd::expand_chunk_walk, then hd::run_chunk_walk from every entry,
// as the GPU's threads run them, here in reverse order): the same verdict as the whole walk,
// for splits from none (want 1) to every leaf (want 4096), on random near-contact motions.
TEST(ChunkCertificate, SplitWalksGiveTheWholeVerdict) {
    const std::vector<Scene> scenes = {peg_in_plate(), Scene{box(0.4, 0.4, 0.2), box(2, 2, 0.5)}};
    std::vector<std::shared_ptr<const PartGeometry>> gx, gy;
    for (const Scene& sc : scenes) gx.push_back(build_part_geometry(sc.moving)), gy.push_back(build_part_geometry(sc.fixed));
    Rng rng(2028);
    int proven = 0, refused = 0, split_apart = 0;
    std::vector<hd::WalkEntry> entries(4097);
    for (int i = 0; i < 80; ++i) {
        const int k = i % 2;
        const chunk_motions::Motion mo = chunk_motions::random_motion(k, rng, kEps);
        const ChunkMotion m = chunk_motion(hd::pose_rigid(scenes[k].fixed_pose.data()), mo.start.data(),
                                           mo.act.data(), mo.s0, mo.s1, gx[k]->radius);
        const hd::GeomView X = view(*gx[k]), Y = view(*gy[k]);
        const bool whole = surfaces_shallow_over_chunk(X, Y, m, kEps);
        (whole ? proven : refused) += 1;
        for (uint32_t want : {1u, 3u, 16u, 4096u}) {
            bool split = hd::chunk_certificate_applies(X, Y);
            for (int dir = 0; dir < 2 && split; ++dir) {
                uint32_t n = 0;
                split = hd::expand_chunk_walk(dir, X, Y, m, kEps, want, entries.data(), &n);
                ASSERT_LE(n, want + 1);
                if (want > 1 && n > 1) ++split_apart;
                for (uint32_t e = n; e-- > 0 && split;) split = hd::run_chunk_walk(dir, X, Y, m, kEps, entries[e]);
            }
            EXPECT_EQ(split, whole) << "motion " << i << " want " << want;
        }
    }
    EXPECT_GE(proven, 10);
    EXPECT_GE(refused, 10);
    EXPECT_GE(split_apart, 100);  // the pieces are many, not the whole walk again
}

// Sweep level: insertion-like moves (a peg lowered into its hole with small offsets, tilts
// and turns, some pressing into the wall) give the same results in the default sweep, which
// uses chunk certificates, and in the dense sweep; the certificates do cover poses there.
TEST(ChunkCertificate, DefaultSweepKeepsTheDenseVerdictsOnInsertions) {
    const Scene sc = peg_in_plate();
    const Assembly a = two_parts("chunk-insertions", sc.fixed, sc.moving, {0, 0, 0.5, 0, 0, 0});
    GeometryCache cache;
    const auto g = cache.get(a);
    Rng rng(7);
    SweepStats chunked;
    int collided = 0;
    for (int i = 0; i < 40; ++i) {
        const ExecutedMove mv = chunk_motions::random_insertion(a, i, rng, kEps);
        SweepOptions dense_opt, default_opt;
        dense_opt.dense = true;
        SweepStats sd, sk;
        const TurnCollision dense = sweep_move(a, *g, mv, dense_opt, &sd);
        const TurnCollision skipping = sweep_move(a, *g, mv, default_opt, &sk);
        ASSERT_EQ(skipping.collided, dense.collided) << "move " << i;
        ASSERT_EQ(skipping.contact.has_value(), dense.contact.has_value()) << "move " << i;
        if (dense.contact) {
            EXPECT_EQ(skipping.contact->action, dense.contact->action) << "move " << i;
            EXPECT_EQ(skipping.contact->s, dense.contact->s) << "move " << i;
            EXPECT_EQ(skipping.contact->depth, dense.contact->depth) << "move " << i;
        }
        collided += dense.collided;
        chunked.add(sk);
    }
    std::cout << "[ insertions ] 40 moves, " << collided << " collided; chunks " << chunked.chunks_proven << "/"
              << chunked.chunk_tries << ", poses under a certificate " << chunked.shallow_tests << "\n";
    EXPECT_GE(collided, 5);
    EXPECT_LE(collided, 35);
    EXPECT_GT(chunked.chunks_proven, 0u);
    EXPECT_GT(chunked.shallow_tests, 100u);
}

// Near contact without touching: a sleeve sliding down a shaft with a radial gap of 1.5 eps
// (a clearance that lets conservative advancement skip only a pose or two) and a block gliding
// 1.2 eps above a face. The default sweep proves these stretches with certificates too, and its
// results stay the dense sweep's, collisions included (the sleeve pushed sideways into the shaft).
TEST(ChunkCertificate, NearContactSlidesAreProvenAndKeepTheDenseVerdicts) {
    struct Case {
        Mesh fixed, moving;
        Pose start;
        std::vector<Action> actions;
    };
    const double gap = 1.5 * kEps;
    const std::vector<Case> cases = {
        {cylinder(0.2 - gap, 1.0, 32, Polygon::Inscribed), tube(0.35, 0.2, 0.3, 32), {0, 0, 0.45, 0, 0, 0},
         {{0, 0, -0.8, 0, 0, 0.3}}},
        {cylinder(0.2 - gap, 1.0, 32, Polygon::Inscribed), tube(0.35, 0.2, 0.3, 32), {0, 0, 0.45, 0, 0, 0},
         {{0, 0, -0.4, 0, 0, 0}, {3 * kEps, 0, -0.2, 0, 0, 0}}},
        {box(2, 2, 0.5), box(0.4, 0.4, 0.2), {-0.5, 0, 0.35 + 1.2 * kEps, 0, 0, 0}, {{1.0, 0.4, 0, 0, 0, 0.5}}},
    };
    SweepStats chunked;
    for (size_t i = 0; i < cases.size(); ++i) {
        const Case& c = cases[i];
        const Assembly a = two_parts("near-contact-" + std::to_string(i), c.fixed, c.moving, c.start);
        GeometryCache cache;
        const auto g = cache.get(a);
        ExecutedMove mv;
        mv.part = 1;
        mv.start = c.start;
        mv.world = {a.parts[0].initial_pose, c.start};
        mv.placed = {1, 0};
        mv.actions = c.actions;
        SweepOptions dense_opt, default_opt;
        dense_opt.dense = true;
        SweepStats sk;
        const TurnCollision dense = sweep_move(a, *g, mv, dense_opt);
        const TurnCollision skipping = sweep_move(a, *g, mv, default_opt, &sk);
        ASSERT_EQ(skipping.collided, dense.collided) << "case " << i;
        EXPECT_EQ(dense.collided, i == 1) << "case " << i;  // only the sideways push collides
        if (dense.contact) {
            EXPECT_EQ(skipping.contact->action, dense.contact->action);
            EXPECT_EQ(skipping.contact->s, dense.contact->s);
            EXPECT_EQ(skipping.contact->depth, dense.contact->depth);
        }
        EXPECT_GT(sk.chunks_proven, 0u) << "case " << i;
        chunked.add(sk);
    }
    EXPECT_GT(chunked.shallow_tests, 50u);
}
