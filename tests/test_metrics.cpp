// Evaluation metrics of SPEC 7 (issue 4): surface sampling, Chamfer distance, PA, MMD,
// buckets, the poses JSONL, and the dataset-level evaluation. Expectations are closed forms
// (single points, translates), brute force (every pair of points, every pair of clouds),
// hand-built assemblies, and ground truth (CD 0, PA 100%) on synthetic and real data.
#include <gtest/gtest.h>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/rng.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "data/errors.hpp"
#include "metrics/chamfer.hpp"
#include "metrics/eval_inputs.hpp"
#include "metrics/eval_metrics.hpp"
#include "metrics/evaluate.hpp"
#include "metrics/poses_reader.hpp"
#include "metrics/surface_sampling.hpp"
#include "mesh_builders.hpp"
#include "report/eval_writer.hpp"
#include "synth/synth.hpp"

using namespace cadmate;
namespace fs = std::filesystem;

namespace {

// The reference: every pair of points, in double.
double brute_directed(const Cloud& a, const Cloud& b) {
    double sum = 0.0;
    for (const auto& p : a) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& q : b) best = std::min(best, (p.cast<double>() - q.cast<double>()).squaredNorm());
        sum += best;
    }
    return sum / double(a.size());
}
double brute_chamfer(const Cloud& a, const Cloud& b) { return brute_directed(a, b) + brute_directed(b, a); }

Cloud random_cloud(Rng& rng, size_t n, double scale, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
    Cloud c;
    for (size_t i = 0; i < n; ++i)
        c.push_back((offset + scale * Eigen::Vector3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5),
                                                      rng.uniform(-0.5, 0.5)))
                        .cast<float>());
    return c;
}

double diameter_bound(const Cloud& c) {  // the box diagonal bounds the diameter
    Aabb b;
    for (const auto& p : c) b.extend(p.cast<double>());
    return b.size().norm();
}

std::shared_ptr<Mesh> shared(Mesh m) { return std::make_shared<Mesh>(std::move(m)); }

// Base cube at the origin and three cubes beside it, all assembled at their final poses.
Assembly four_cubes() {
    Assembly a;
    a.id = "hand-cubes";
    a.base = "Part_0";
    const auto cube = shared(test_meshes::cube(2.0));
    const Pose finals[4] = {{0, 0, 0, 0, 0, 0}, {4, 0, 0, 0, 0, 0}, {0, 4, 0, 0, 0, 0}, {0, 0, 4, 0, 0, 0}};
    for (int i = 0; i < 4; ++i) {
        Part p;
        p.id = "Part_" + std::to_string(i);
        p.mesh = cube;
        p.final_pose = finals[i];
        p.initial_pose = i == 0 ? finals[i] : add(finals[i], {0, 0, 20, 0, 0, 0});
        a.parts.push_back(p);
    }
    return a;
}

Dataset dataset_of(std::vector<Assembly> as) {
    Dataset ds;
    ds.assemblies = std::move(as);
    ds.reindex();
    return ds;
}

std::vector<Pose> final_poses(const Assembly& a) {
    std::vector<Pose> out;
    for (const auto& p : a.parts) out.push_back(p.final_pose);
    return out;
}

const BucketSummary& bucket(const EvalReport& r, const std::string& name) {
    for (const auto& [n, b] : r.summary)
        if (n == name) return b;
    throw std::runtime_error("no bucket " + name);
}

}  // namespace

// ---------------------------------------------------------------- Chamfer distance

TEST(ChamferMetric, CloudWithItselfIsZero) {
    Rng rng(1);
    const Cloud x = random_cloud(rng, 1000, 1.0);
    EXPECT_EQ(chamfer_distance(x, x), 0.0);
}

TEST(ChamferMetric, MatchesBruteForceOnRandomClouds) {
    Rng rng(2);
    const std::pair<size_t, size_t> sizes[] = {{1, 1}, {1, 300}, {257, 64}, {700, 500}, {1000, 1000}};
    for (const auto& [na, nb] : sizes) {
        const Cloud a = random_cloud(rng, na, 1.0);
        const Cloud b = random_cloud(rng, nb, 0.7, {0.2, -0.1, 0.05});
        const double ref = brute_chamfer(a, b);
        const double cd = chamfer_distance(a, b);
        EXPECT_NEAR(cd, ref, 1e-6 * ref) << na << " vs " << nb;
        EXPECT_DOUBLE_EQ(chamfer_distance(b, a), cd);  // symmetric: the same two means
    }
    // Clustered points (many near-ties between neighbours) and duplicates.
    Cloud a = random_cloud(rng, 400, 1e-3), b = random_cloud(rng, 300, 1e-3, {1e-3, 0, 0});
    a.insert(a.end(), a.begin(), a.begin() + 100);
    const double ref = brute_chamfer(a, b);
    EXPECT_NEAR(chamfer_distance(a, b), ref, 1e-6 * ref);
}

TEST(ChamferMetric, TwoSinglePointsGiveTwiceTheSquaredDistanceOverSideSquared) {
    // Through the metrics' own normalisation (place_points). s = 8: every step is exact in
    // float, so the closed form holds to the last bit.
    const Vec3 x(1, 2, 3), y(4, 6, 3), c(0.5, -1, 2);
    const Pose still{0, 0, 0, 0, 0, 0};
    for (double s : {8.0, 10.0, 3.7}) {
        Cloud px, py;
        place_points({x}, still, c, s, px);
        place_points({y}, still, c, s, py);
        const double expected = 2.0 * (x - y).squaredNorm() / (s * s);
        if (s == 8.0) EXPECT_EQ(chamfer_distance(px, py), expected);
        else EXPECT_NEAR(chamfer_distance(px, py), expected, 1e-6 * expected) << s;
    }
}

TEST(ChamferMetric, TranslateByDIsPositiveAndAtMostTwoDSquared) {
    Rng rng(3);
    const double s = 10.0;
    std::vector<Vec3> local;
    for (int i = 0; i < 800; ++i) local.emplace_back(rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-1.5, 1.5));
    Cloud x;
    place_points(local, {0, 0, 0, 0, 0, 0}, Vec3::Zero(), s, x);
    const double diam = diameter_bound(x);
    for (double d : {0.01, 0.1, 0.5, 3.0, 100.0, 1000.0}) {
        Cloud y;
        place_points(local, {d * 0.6, d * 0.8, 0, 0, 0, 0}, Vec3::Zero(), s, y);  // |translation| = d
        const double cd = chamfer_distance(x, y);
        const double upper = 2 * d * d / (s * s);  // every x has x + d in Y
        EXPECT_GT(cd, 0.0) << d;
        EXPECT_LE(cd, upper * (1 + 1e-5)) << d;  // float clouds: the shift itself is rounded
        const double dn = d / s;                 // in normalised units
        if (dn > 10 * diam) {
            // Far away every nearest neighbour is at least d - diameter: about 2 d^2 / s^2.
            EXPECT_GE(cd, 2 * (dn - diam) * (dn - diam) * (1 - 1e-5)) << d;
            EXPECT_NEAR(cd / upper, 1.0, 2 * diam / dn + 1e-5) << d;
        }
    }
}

TEST(ChamferMetric, BoundedIsExactOrProvablyAbove) {
    Rng rng(4);
    const CloudIndex a(random_cloud(rng, 600, 1.0)), b(random_cloud(rng, 500, 1.0, {0.3, 0, 0}));
    const double cd = chamfer_distance(a, b);
    EXPECT_EQ(chamfer_distance_bounded(a, b, cd), cd);  // at the bound: kept, same bits
    EXPECT_EQ(chamfer_distance_bounded(a, b, 2 * cd), cd);
    EXPECT_EQ(chamfer_distance_bounded(a, b, std::nextafter(cd, 0.0)), kNoBound);
    EXPECT_EQ(chamfer_distance_bounded(a, b, 0.0), kNoBound);
}

TEST(ChamferMetric, BoxLowerBoundIsBelowTheCd) {
    Rng rng(9);
    for (int trial = 0; trial < 20; ++trial) {
        const double shift = 0.1 * trial;
        const CloudIndex a(random_cloud(rng, 300 + 50 * trial, 1.0));
        const CloudIndex b(random_cloud(rng, 500, 0.5, {shift, -0.5 * shift, 0}));
        const double cd = chamfer_distance(a, b), lb = chamfer_lower_bound(a, b);
        EXPECT_GE(lb, 0.0);
        EXPECT_LE(lb, cd) << trial;
        if (shift > 1.0) EXPECT_GT(lb, 0.0) << trial;  // separated boxes: a useful bound
    }
    // Far apart single points: the bound is the CD itself, shrunk by 1e-5 at most.
    const CloudIndex p(Cloud{Eigen::Vector3f(0, 0, 0)}), q(Cloud{Eigen::Vector3f(3, 4, 0)});
    EXPECT_NEAR(chamfer_lower_bound(p, q), 50.0, 50.0 * 1e-5);
    EXPECT_LE(chamfer_lower_bound(p, q), chamfer_distance(p, q));
}

TEST(ChamferMetric, EmptyCloudIsAnError) {
    const Cloud one = {Eigen::Vector3f(0, 0, 0)};
    EXPECT_THROW(chamfer_distance(Cloud{}, one), std::invalid_argument);
    EXPECT_THROW(chamfer_distance(one, Cloud{}), std::invalid_argument);
}

// ---------------------------------------------------------------- surface sampling

TEST(SurfaceSamplingMetric, Fnv1aPublishedTestVectors) {
    EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
    EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
    EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
    EXPECT_EQ(fnv1a64("bar", fnv1a64("foo")), fnv1a64("foobar"));  // continues a hash
}

TEST(SurfaceSamplingMetric, KeyIsTheDocumentedHashAndSeparatesFields) {
    const std::string bytes = std::string("synth-1") + '\0' + "Part_3";
    EXPECT_EQ(sample_key("synth-1", "Part_3", 7), mix64(fnv1a64(bytes) ^ mix64(7)));
    EXPECT_NE(sample_key("ab", "c", 0), sample_key("a", "bc", 0));
    EXPECT_NE(sample_key("a", "Part_1", 0), sample_key("a", "Part_1", 1));
    EXPECT_NE(sample_key("a", "Part_1", 0), sample_key("a", "Part_2", 0));
}

TEST(SurfaceSamplingMetric, PointsFollowTheDocumentedDraws) {
    // One triangle: each point is (1 - sqrt(u1)) A + sqrt(u1) (1 - u2) B + sqrt(u1) u2 C
    // after a (triangle-choosing) draw u0, from Rng(key).
    Mesh m;
    m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 3, 1}};
    m.triangles = {{0, 1, 2}};
    const uint64_t key = sample_key("asm", "Part_0", 5);
    const auto pts = sample_surface(m, 10, key);
    Rng rng(key);
    for (const auto& p : pts) {
        rng.unit();
        const double r1 = std::sqrt(rng.unit()), r2 = rng.unit();
        const Vec3 a(0, 0, 0), b(2, 0, 0), c(0, 3, 1);
        const Vec3 e = (1.0 - r1) * a + (r1 * (1.0 - r2)) * b + (r1 * r2) * c;
        EXPECT_EQ(p, e);
    }
}

TEST(SurfaceSamplingMetric, AreaWeightedOnTheSurface) {
    // Box 1 x 2 x 3: faces normal to x have area 6 each, to y 3, to z 2; total 22.
    const Mesh box = test_meshes::box(1, 2, 3);
    const size_t n = 20000;
    const auto pts = sample_surface(box, n, sample_key("box", "Part_0", 0));
    size_t on_x = 0, on_y = 0, on_z = 0;
    for (const auto& p : pts) {
        const bool fx = std::fabs(std::fabs(p.x()) - 0.5) < 1e-6, fy = std::fabs(std::fabs(p.y()) - 1.0) < 1e-6,
                   fz = std::fabs(std::fabs(p.z()) - 1.5) < 1e-6;
        ASSERT_TRUE(fx || fy || fz) << p.transpose();
        ASSERT_TRUE(std::fabs(p.x()) <= 0.5 + 1e-9 && std::fabs(p.y()) <= 1 + 1e-9 && std::fabs(p.z()) <= 1.5 + 1e-9);
        on_x += fx, on_y += fy, on_z += fz;
    }
    // Binomial: 5 standard deviations.
    for (auto [count, share] : {std::pair{on_x, 12.0 / 22}, {on_y, 6.0 / 22}, {on_z, 4.0 / 22}}) {
        const double sd = std::sqrt(share * (1 - share) / double(n));
        EXPECT_NEAR(double(count) / double(n), share, 5 * sd);
    }
}

TEST(SurfaceSamplingMetric, ZeroAreaTrianglesAreNeverChosen) {
    Mesh m = test_meshes::cube(1.0);
    const uint32_t b = uint32_t(m.vertices.size());
    m.vertices.push_back({100, 0, 0});
    m.vertices.push_back({101, 0, 0});
    m.vertices.push_back({102, 0, 0});  // collinear: area 0
    m.triangles.push_back({b, b + 1, b + 2});
    for (const auto& p : sample_surface(m, 5000, 9)) ASSERT_LT(p.x(), 1.0);
    // All triangles degenerate: still a deterministic answer on them, no crash.
    Mesh flat;
    flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    flat.triangles = {{0, 1, 2}};
    for (const auto& p : sample_surface(flat, 50, 3)) EXPECT_TRUE(p.y() == 0 && p.z() == 0 && p.x() >= 0 && p.x() <= 2);
    EXPECT_THROW(sample_surface(Mesh{}, 10, 0), std::invalid_argument);
    Mesh bad = flat;
    bad.triangles = {{0, 1, 7}};
    EXPECT_THROW(sample_surface(bad, 10, 0), std::invalid_argument);
}

TEST(SurfaceSamplingMetric, SameWhateverTheThreadsAndOrder) {
    SynthOptions so;
    so.seed = 11;
    so.count = 1;
    so.min_parts = 6;
    so.max_parts = 6;
    so.segments = 12;
    const Assembly a = synth_assembly(so, 0);
    const AssemblySamples once = sample_assembly(a, 512, 3);
    const AssemblySamples again = sample_assembly(a, 512, 3);
    // The parts drawn concurrently, in reverse order, on 4 threads.
    std::vector<std::vector<Vec3>> parallel(a.parts.size());
    {
        tbb::global_control four(tbb::global_control::max_allowed_parallelism, 4);
        tbb::parallel_for(size_t(0), a.parts.size(), [&](size_t k) {
            const size_t i = a.parts.size() - 1 - k;
            parallel[i] = sample_surface(*a.parts[i].mesh, 512, sample_key(a.id, a.parts[i].id, 3));
        });
    }
    ASSERT_EQ(once.local.size(), a.parts.size());
    for (size_t i = 0; i < a.parts.size(); ++i) {
        EXPECT_EQ(once.local[i], again.local[i]);
        EXPECT_EQ(once.local[i], parallel[i]);
    }
    EXPECT_NE(sample_assembly(a, 512, 4).local[0], once.local[0]);  // the seed matters
    // The first points of a larger sample are the smaller sample: n only truncates.
    const auto more = sample_assembly(a, 600, 3);
    EXPECT_TRUE(std::equal(once.local[1].begin(), once.local[1].end(), more.local[1].begin()));
}

// ---------------------------------------------------------------- per-assembly metrics

TEST(EvalMetrics, NormalisationIsTheGtPosedVertexBox) {
    const Assembly a = four_cubes();  // cubes of side 2 at 0, 4x, 4y, 4z: box [-1,5]^3
    const Normalisation n = gt_normalisation(a);
    EXPECT_DOUBLE_EQ(n.side, 6.0);
    EXPECT_TRUE(n.centre.isApprox(Vec3(2, 2, 2)));
    Assembly b = a;
    b.parts[3].final_pose = {0, 0, 10, 0, 0, M_PI / 4};  // lifted and turned: box z in [-1, 11]
    EXPECT_NEAR(gt_normalisation(b).side, 12.0, 1e-12);
    Assembly c = a;
    c.parts[1].mesh = nullptr;
    EXPECT_THROW(gt_normalisation(c), std::invalid_argument);
}

TEST(EvalMetrics, PartAccuracyCountsCdAtMostTau) {
    EXPECT_DOUBLE_EQ(part_accuracy({0.0, 0.01, std::nextafter(0.01, 1.0), 0.5}, 0.01), 0.5);
    EXPECT_DOUBLE_EQ(part_accuracy({0.0, 0.0, 0.0}, 0.01), 1.0);
    EXPECT_DOUBLE_EQ(part_accuracy({}, 0.01), 0.0);
    EXPECT_DOUBLE_EQ(part_accuracy({0.02, 0.03}, 0.025), 0.5);
}

TEST(EvalMetrics, HandBuiltAssemblyPartCdAndPa) {
    const Assembly a = four_cubes();
    const Dataset ds = dataset_of({a});
    const double s = gt_normalisation(a).side;  // 6
    // Part_1 nudged by 0.06 (0.01 normalised: CD <= 2e-4, accurate), Part_3 moved by 3
    // (0.5 normalised), Part_2 and the base exact.
    std::vector<Pose> pred = final_poses(a);
    pred[1][0] += 0.06;
    pred[3][1] += 3.0;
    EvalInputs in;
    in.per_assembly = {{EvalCandidate{1, pred, {}}}};
    EvalOptions opt;
    opt.points = 1024;
    const EvalReport r = evaluate(ds, in, opt);
    ASSERT_EQ(r.rows.size(), 1u);
    const EvalRow& row = r.rows[0];
    ASSERT_EQ(row.part_cd.size(), 4u);
    EXPECT_EQ(row.part_cd[0].second, 0.0);
    EXPECT_EQ(row.part_cd[2].second, 0.0);
    EXPECT_GT(row.part_cd[1].second, 0.0);
    EXPECT_LE(row.part_cd[1].second, 2 * 0.06 * 0.06 / (s * s) * (1 + 1e-5));
    // Part_3 moved by 0.5 normalised along y; the cube's side is 1/3 normalised, so every
    // moved point is at least 0.5 - 1/3 from the old cube: CD >= 2 (1/6)^2 > tau.
    EXPECT_GE(row.part_cd[3].second, 2 * (0.5 - 1.0 / 3) * (0.5 - 1.0 / 3) * (1 - 1e-5));
    EXPECT_LE(row.part_cd[3].second, 2 * 0.25 * (1 + 1e-5));
    EXPECT_DOUBLE_EQ(row.pa, 0.75);
    EXPECT_GT(row.cd, 0.0);
    EXPECT_EQ(row.side, s);
    // With tau above Part_3's CD every part counts.
    opt.tau = 1.0;
    EXPECT_DOUBLE_EQ(evaluate(ds, in, opt).rows[0].pa, 1.0);
}

TEST(EvalMetrics, AssemblyCdIsTheCdOfTheUnion) {
    const Assembly a = four_cubes();
    const AssemblySamples s = sample_assembly(a, 300, 2);
    std::vector<Pose> pred = final_poses(a);
    pred[2][2] += 1.5;
    pred[1][3] += 0.3;
    const auto gt_parts = place_parts_gt(s, a);
    const auto pred_parts = place_parts(s, pred);
    Cloud gt_all, pred_all;
    for (size_t i = 0; i < gt_parts.size(); ++i) {
        gt_all.insert(gt_all.end(), gt_parts[i].begin(), gt_parts[i].end());
        pred_all.insert(pred_all.end(), pred_parts[i].begin(), pred_parts[i].end());
    }
    EvalInputs in;
    in.per_assembly = {{EvalCandidate{1, pred, {}}}};
    EvalOptions opt;
    opt.points = 300;
    opt.seed = 2;
    const EvalReport r = evaluate(dataset_of({a}), in, opt);
    const double ref = brute_chamfer(pred_all, gt_all);
    EXPECT_NEAR(r.rows[0].cd, ref, 1e-6 * ref);
    for (size_t i = 0; i < gt_parts.size(); ++i) {
        const double pref = brute_chamfer(pred_parts[i], gt_parts[i]);
        EXPECT_NEAR(r.rows[0].part_cd[i].second, pref, 1e-6 * pref + 1e-15);
    }
}

TEST(EvalMetrics, UnionIsEveryPartAfterTheOther) {
    Rng rng(5);
    const std::vector<Cloud> parts = {random_cloud(rng, 7, 1), random_cloud(rng, 3, 1), random_cloud(rng, 5, 1)};
    const Cloud u = union_of_parts(parts);
    ASSERT_EQ(u.size(), 15u);
    EXPECT_EQ(u[0], parts[0][0]);
    EXPECT_EQ(u[7], parts[1][0]);
    EXPECT_EQ(u[14], parts[2][4]);
}

// ---------------------------------------------------------------- MMD

TEST(EvalMetrics, MmdOnAHandBuiltSet) {
    auto one = [](float x) { return CloudIndex(Cloud{Eigen::Vector3f(x, 0, 0)}); };
    std::vector<CloudIndex> g, s;
    g.push_back(one(0));
    g.push_back(one(1));
    s.push_back(one(0.1f));
    s.push_back(one(5));
    // CD of two points is 2 |x - y|^2: g0 -> s0 0.02, g1 -> s0 1.62 (s1 would be 32).
    const auto m = mmd_matches(g, s);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_EQ(m[0].index, 0u);
    EXPECT_EQ(m[1].index, 0u);
    EXPECT_NEAR(m[0].cd, 0.02, 1e-7);
    EXPECT_NEAR(m[1].cd, 1.62, 1e-6);
    EXPECT_NEAR(mmd_value(m), 0.82, 1e-6);
    EXPECT_TRUE(std::isnan(mmd_value({})));
    EXPECT_THROW(mmd_matches(g, {}), std::invalid_argument);
}

TEST(EvalMetrics, MmdMatchesBruteForceWithAndWithoutPruning) {
    Rng rng(6);
    std::vector<Cloud> gc, sc;
    for (int i = 0; i < 6; ++i) gc.push_back(random_cloud(rng, 100 + 37 * i, 1.0, {0.1 * i, 0, 0}));
    for (int i = 0; i < 6; ++i) sc.push_back(random_cloud(rng, 90 + 41 * i, 0.9, {0.1 * i + 0.05, 0.02, 0}));
    std::vector<CloudIndex> g, s;
    for (const auto& c : gc) g.emplace_back(c);
    for (const auto& c : sc) s.emplace_back(c);
    MmdOptions plain;
    plain.prune = false;
    MmdOptions paired;
    paired.paired = true;
    const auto m0 = mmd_matches(g, s, plain);
    const auto m1 = mmd_matches(g, s);
    const auto m2 = mmd_matches(g, s, paired);
    for (size_t i = 0; i < gc.size(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        size_t arg = 0;
        for (size_t j = 0; j < sc.size(); ++j) {
            const double cd = brute_chamfer(gc[i], sc[j]);
            if (cd < best) best = cd, arg = j;
        }
        EXPECT_NEAR(m0[i].cd, best, 1e-6 * best);
        EXPECT_EQ(m0[i].index, arg);
        EXPECT_EQ(m1[i].cd, m0[i].cd);  // pruning is exact: same bits, same match
        EXPECT_EQ(m1[i].index, m0[i].index);
        EXPECT_EQ(m2[i].cd, m0[i].cd);
        EXPECT_EQ(m2[i].index, m0[i].index);
    }
}

TEST(EvalMetrics, MmdPruningSkipsFarCloudsAndStaysExact) {
    // Generated clouds spread along x, some far from every GT: the box bounds drop them.
    Rng rng(10);
    std::vector<Cloud> gc, sc;
    for (int i = 0; i < 5; ++i) gc.push_back(random_cloud(rng, 200, 0.5, {1.5 * i, 0, 0}));
    for (int i = 0; i < 12; ++i) sc.push_back(random_cloud(rng, 150, 0.5, {0.7 * i, 0.1, 0}));
    std::vector<CloudIndex> g, s;
    for (const auto& c : gc) g.emplace_back(c);
    for (const auto& c : sc) s.emplace_back(c);
    MmdOptions plain;
    plain.prune = false;
    const auto m0 = mmd_matches(g, s, plain);
    const auto m1 = mmd_matches(g, s);
    for (size_t i = 0; i < gc.size(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        size_t arg = 0;
        for (size_t j = 0; j < sc.size(); ++j)
            if (const double cd = brute_chamfer(gc[i], sc[j]); cd < best) best = cd, arg = j;
        EXPECT_NEAR(m0[i].cd, best, 1e-6 * best);
        EXPECT_EQ(m0[i].index, arg);
        EXPECT_EQ(m1[i].cd, m0[i].cd);
        EXPECT_EQ(m1[i].index, m0[i].index);
    }
}

TEST(EvalMetrics, MmdTiesGoToTheLowestIndex) {
    Rng rng(7);
    const Cloud c = random_cloud(rng, 50, 1.0);
    std::vector<CloudIndex> g, s;
    for (int i = 0; i < 3; ++i) g.emplace_back(c);
    s.emplace_back(random_cloud(rng, 50, 1.0, {1, 0, 0}));
    s.emplace_back(c);
    s.emplace_back(c);  // s1 and s2 both give CD 0 to every g
    for (bool paired : {false, true}) {
        MmdOptions o;
        o.paired = paired;  // paired: g2 tries s2 first, and must still report s1
        for (const auto& m : mmd_matches(g, s, o)) {
            EXPECT_EQ(m.index, 1u) << paired;
            EXPECT_EQ(m.cd, 0.0);
        }
    }
}

// ---------------------------------------------------------------- buckets

TEST(EvalMetrics, BucketsSplitByPartCount) {
    std::vector<RowMetrics> rows = {{1, 9, 0, 1},     {2, 1, 1, 0.5},   {5, 3, 0.5, 0.5}, {4, 2, 0, 0.2},
                                    {6, 4, 0.25, 1},  {10, 6, 0.75, 2}, {11, 8, 1, 3},    {15, 10, 0, 4},
                                    {16, 100, 0, 50}};
    const auto s = summarise_buckets(rows);
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s[0].first, "all");
    EXPECT_EQ(s[1].first, "2-5");
    EXPECT_EQ(s[2].first, "6-10");
    EXPECT_EQ(s[3].first, "11-15");
    EXPECT_EQ(s[0].second.n, 9u);  // 1 and 16 parts are only in "all"
    const BucketSummary& b = s[1].second;
    EXPECT_EQ(b.n, 3u);
    EXPECT_DOUBLE_EQ(b.cd_mean, 2.0);
    EXPECT_DOUBLE_EQ(b.cd_median, 2.0);
    EXPECT_DOUBLE_EQ(b.pa, 0.5);
    EXPECT_DOUBLE_EQ(b.mmd, 0.4);
    EXPECT_EQ(s[2].second.n, 2u);
    EXPECT_DOUBLE_EQ(s[2].second.cd_median, 5.0);  // even count: mean of the middle two
    EXPECT_DOUBLE_EQ(s[3].second.pa, 0.5);
    EXPECT_DOUBLE_EQ(s[0].second.cd_median, 6.0);
    const auto empty = summarise_buckets({{3, 1, 1, 1}});
    EXPECT_EQ(empty[3].second.n, 0u);
    EXPECT_TRUE(std::isnan(empty[3].second.cd_mean) && std::isnan(empty[3].second.mmd));
    EXPECT_EQ(part_bucket(5), std::string("2-5"));
    EXPECT_EQ(part_bucket(6), std::string("6-10"));
    EXPECT_EQ(part_bucket(15), std::string("11-15"));
    EXPECT_EQ(part_bucket(1), nullptr);
}

// ---------------------------------------------------------------- poses JSONL

TEST(EvalPosesReader, GoodLinesAndEveryBadField) {
    std::istringstream in(
        "{\"assembly\": \"A\", \"poses\": {\"Part_1\": [1, 2, 3, 0.1, 0.2, 0.3], \"Part_0\": [0,0,0,0,0,0]}, \"x\": 1}\n"
        "\n"
        "{broken\n"
        "[1, 2]\n"
        "{\"poses\": {}}\n"
        "{\"assembly\": \"A\"}\n"
        "{\"assembly\": \"A\", \"poses\": [1]}\n"
        "{\"assembly\": \"A\", \"poses\": {\"Part_3\": [1, 2, 3, 4, 5]}}\n"
        "{\"assembly\": \"A\", \"poses\": {\"Part_3\": [1, 2, \"x\", 4, 5, 6]}}\n"
        "{\"assembly\": \"A\", \"poses\": {\"Part_3\": [1, 2, 3, 4, 5, 1e300]}}\n"
        "{\"assembly\": \"A\", \"poses\": {\"Part_3\": 7}}\n");
    const auto r = read_poses(in, "p.jsonl");
    ASSERT_EQ(r.size(), 10u);
    EXPECT_TRUE(r[0].error.empty()) << r[0].error;
    EXPECT_EQ(r[0].assembly, "A");
    ASSERT_EQ(r[0].poses.size(), 2u);
    EXPECT_EQ(r[0].poses[1].first, "Part_1");
    EXPECT_EQ(r[0].poses[1].second, (Pose{1, 2, 3, 0.1, 0.2, 0.3}));
    const std::pair<size_t, const char*> expect[] = {
        {3, "p.jsonl: line 3: malformed JSON"}, {4, "p.jsonl: line 4: expected a JSON object"},
        {5, "p.jsonl: line 5: assembly: missing"}, {6, "p.jsonl: line 6: poses: missing"},
        {7, "p.jsonl: line 7: poses: expected an object"}, {8, "p.jsonl: line 8: poses.Part_3: expected 6 numbers, got 5"},
        {9, "p.jsonl: line 9: poses.Part_3[2]: expected a number"}, {10, "p.jsonl: line 10: poses.Part_3[5]: "},
        {11, "p.jsonl: line 11: poses.Part_3: expected a list"}};
    for (size_t i = 0; i < std::size(expect); ++i) {
        EXPECT_EQ(r[i + 1].line, expect[i].first);
        EXPECT_EQ(r[i + 1].error.rfind(expect[i].second, 0), 0u) << r[i + 1].error;
        EXPECT_TRUE(r[i + 1].poses.empty());
    }
    EXPECT_NE(r[8].error.find("out of range"), std::string::npos);
    EXPECT_THROW(read_poses_file("/nonexistent/poses.jsonl"), DataError);
}

TEST(EvalPosesReader, ResolvedAgainstTheDataset) {
    const Assembly a = four_cubes();
    const Dataset ds = dataset_of({a});
    std::istringstream in(
        "{\"assembly\": \"hand-cubes\", \"poses\": {\"Part_1\": [4, 0, 0, 0, 0, 0], \"Part_2\": [0, 4, 0, 0, 0, 0]}}\n"
        "{\"assembly\": \"hand-cubes\", \"poses\": {\"Part_9\": [4, 0, 0, 0, 0, 0]}}\n"
        "{\"assembly\": \"ghost\", \"poses\": {}}\n");
    const EvalInputs e = inputs_from_poses(ds, read_poses(in, "p.jsonl"));
    ASSERT_EQ(e.per_assembly.size(), 1u);
    ASSERT_EQ(e.per_assembly[0].size(), 1u);
    const EvalCandidate& c = e.per_assembly[0][0];
    EXPECT_EQ(c.poses[0], a.parts[0].final_pose);    // base left out: never moves
    EXPECT_EQ(c.poses[1], (Pose{4, 0, 0, 0, 0, 0}));
    EXPECT_EQ(c.poses[3], a.parts[3].initial_pose);  // movable left out: initial pose, noted
    ASSERT_EQ(c.notes.size(), 1u);
    EXPECT_NE(c.notes[0].find("Part_3"), std::string::npos);
    ASSERT_EQ(e.bad_lines.size(), 2u);
    EXPECT_EQ(e.bad_lines[0].error, "line 2: poses.Part_9: not a part of assembly hand-cubes");
    EXPECT_EQ(e.bad_lines[1].error, "line 3: unknown assembly ghost");
}

// ---------------------------------------------------------------- dataset-level evaluation

TEST(EvalMetrics, PickFirstOrBest) {
    const Assembly a = four_cubes();
    const Dataset ds = dataset_of({a});
    std::vector<Pose> far = final_poses(a), near = final_poses(a);
    far[1][2] += 5;
    near[2][0] += 0.2;
    EvalInputs in;
    in.per_assembly = {{EvalCandidate{3, far, {}}, EvalCandidate{5, near, {}}, EvalCandidate{8, final_poses(a), {}},
                        EvalCandidate{9, final_poses(a), {}}}};
    EvalOptions opt;
    opt.points = 256;
    const EvalReport first = evaluate(ds, in, opt);
    EXPECT_EQ(first.rows[0].line, 3u);
    EXPECT_EQ(first.rows[0].candidates, 4u);
    EXPECT_GT(first.rows[0].cd, 0.0);
    opt.pick = Pick::Best;
    const EvalReport best = evaluate(ds, in, opt);
    EXPECT_EQ(best.rows[0].line, 8u);  // CD 0, and the earlier of the two exact ones
    EXPECT_EQ(best.rows[0].cd, 0.0);
    EXPECT_DOUBLE_EQ(best.rows[0].pa, 1.0);
}

TEST(EvalMetrics, UnmeasurableAssemblyIsSkippedNotFatal) {
    Assembly broken = four_cubes();
    broken.id = "hand-broken";
    broken.parts[2].mesh = nullptr;
    Assembly unnamed = four_cubes();
    unnamed.id = "hand-unnamed";
    const Dataset ds = dataset_of({four_cubes(), broken, unnamed});
    EvalInputs in;
    in.per_assembly.resize(3);
    in.per_assembly[0].push_back({1, final_poses(ds.assemblies[0]), {}});
    in.per_assembly[1].push_back({2, final_poses(ds.assemblies[1]), {}});
    EvalOptions opt;
    opt.points = 64;
    const EvalReport r = evaluate(ds, in, opt);
    ASSERT_EQ(r.rows.size(), 1u);
    EXPECT_EQ(r.rows[0].id, "hand-cubes");
    ASSERT_EQ(r.skipped.size(), 2u);
    EXPECT_EQ(r.skipped[0].id, "hand-broken");
    EXPECT_NE(r.skipped[0].reason.find("Part_2 has no mesh"), std::string::npos) << r.skipped[0].reason;
    EXPECT_EQ(r.skipped[1].id, "hand-unnamed");
    EXPECT_EQ(r.skipped[1].reason, "no candidate line");
    EXPECT_EQ(bucket(r, "all").n, 1u);
}

TEST(EvalMetrics, MmdOfTheReportIsAtMostMeanCdAndSameForAnyThreadCount) {
    SynthOptions so;
    so.seed = 21;
    so.count = 5;
    so.min_parts = 2;
    so.max_parts = 12;
    so.segments = 8;
    const Dataset ds = dataset_of(synth_dataset(so));
    EvalInputs in;
    in.per_assembly.resize(ds.assemblies.size());
    Rng rng(8);
    for (size_t i = 0; i < ds.assemblies.size(); ++i) {
        std::vector<Pose> p = final_poses(ds.assemblies[i]);
        for (size_t k = 0; k < p.size(); ++k)
            if (int(k) != ds.assemblies[i].base_index())
                for (int c = 0; c < 3; ++c) p[k][size_t(c)] += rng.uniform(-0.3, 0.3);
        in.per_assembly[i].push_back({1 + i, p, {}});
    }
    EvalOptions opt;
    opt.points = 256;
    std::string reports[3];
    for (int t : {1, 2, 3}) {
        opt.threads = t;
        const EvalReport r = evaluate(ds, in, opt);
        ASSERT_EQ(r.rows.size(), 5u);
        // The paired prediction is one of the candidates of each GT: MMD <= mean CD.
        EXPECT_LE(bucket(r, "all").mmd, bucket(r, "all").cd_mean);
        for (const auto& row : r.rows) EXPECT_LE(row.mmd_cd, row.cd);
        EvalRunInfo info;
        info.options = opt;
        info.options.threads = 0;
        reports[t - 1] = eval_report_json(r, info).dump();
    }
    EXPECT_EQ(reports[0], reports[1]);
    EXPECT_EQ(reports[0], reports[2]);
}

TEST(EvalMetrics, GroundTruthGivesZeroCdAndFullPaOnSyntheticData) {
    SynthOptions so;
    so.seed = 4;
    so.count = 6;
    so.min_parts = 2;
    so.max_parts = 15;
    so.segments = 8;
    const Dataset ds = dataset_of(synth_dataset(so));
    // GT rollouts (executed: initial + trajectory) and GT poses (the final poses themselves).
    std::vector<RolloutRecord> recs;
    std::ostringstream poses;
    size_t line = 0;
    for (const auto& a : ds.assemblies) {
        RolloutRecord r;
        r.line = ++line;
        r.assembly = r.group = a.id;
        r.mode = ResponseMode::Plain;
        r.text = gt_plain_text(a);
        recs.push_back(r);
        nlohmann::json j = {{"assembly", a.id}, {"poses", nlohmann::json::object()}};
        for (const auto& p : a.parts) j["poses"][p.id] = p.final_pose;
        poses << j.dump() << "\n";
    }
    std::istringstream pin(poses.str());
    EvalOptions opt;
    opt.points = 512;
    for (const EvalInputs& in : {inputs_from_rollouts(ds, recs), inputs_from_poses(ds, read_poses(pin, "p"))}) {
        EXPECT_TRUE(in.bad_lines.empty());
        const EvalReport r = evaluate(ds, in, opt);
        ASSERT_EQ(r.rows.size(), ds.assemblies.size());
        for (const auto& row : r.rows) {
            EXPECT_LT(row.cd, 1e-12) << row.id;  // executed poses equal the final ones to rounding
            EXPECT_EQ(row.pa, 1.0) << row.id;
            for (const auto& [id, cd] : row.part_cd) EXPECT_LT(cd, 1e-12) << row.id << " " << id;
            EXPECT_TRUE(row.notes.empty()) << row.id;
        }
        EXPECT_LT(bucket(r, "all").mmd, 1e-12);
        EXPECT_EQ(bucket(r, "all").pa, 1.0);
    }
}

TEST(EvalMetrics, GroundTruthGivesZeroCdAndFullPaOnRealData) {
    const fs::path root = fs::path(CADMATE_REAL_DATA_DIR).lexically_normal();
    if (!fs::is_directory(root)) GTEST_SKIP() << "real data folder " << root << " not found; skipping";
    const Dataset ds = load_dataset(root.string());
    ASSERT_FALSE(ds.assemblies.empty());
    // Final poses for every assembly; executed GT rollouts where a trajectory exists.
    EvalInputs in;
    in.per_assembly.resize(ds.assemblies.size());
    std::vector<RolloutRecord> recs;
    for (size_t i = 0; i < ds.assemblies.size(); ++i) {
        const Assembly& a = ds.assemblies[i];
        in.per_assembly[i].push_back({i + 1, final_poses(a), {}});
        bool traj = a.has_order;
        for (const auto& p : a.parts) traj = traj && (p.id == a.base || p.has_trajectory);
        if (!traj) continue;
        RolloutRecord r;
        r.line = recs.size() + 1;
        r.assembly = r.group = a.id;
        r.text = gt_plain_text(a);
        recs.push_back(r);
    }
    EXPECT_GE(recs.size(), 40u);  // the AutoMate plugs
    EvalOptions opt;
    opt.points = 512;
    for (const EvalInputs& e : {in, inputs_from_rollouts(ds, recs)}) {
        EXPECT_TRUE(e.bad_lines.empty());
        const EvalReport r = evaluate(ds, e, opt);
        EXPECT_FALSE(r.rows.empty());
        for (const auto& row : r.rows) {
            EXPECT_LT(row.cd, 1e-12) << row.id;
            EXPECT_EQ(row.pa, 1.0) << row.id;
            EXPECT_NEAR(row.side, 10.0, 1e-4) << row.id;  // the real set is normalised (README)
        }
        EXPECT_EQ(bucket(r, "all").pa, 1.0);
        EXPECT_LT(bucket(r, "all").mmd, 1e-12);
    }
}
