// The engine's pair test (host/sweep/pair_test.hpp) against closed forms and against the
// brute-force reference (tests/collision_reference.hpp). SPEC 5 contract: collide whenever
// max(P, D) >= eps + delta, never when max(P, D) <= eps - delta (eps = 0.01, delta = eps / 4).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

#include "collision_reference.hpp"
#include "inside_test_util.hpp"
#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "sweep/pair_test.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;

namespace {

// eps 0.01, delta 0.0025; step = eps as in the default sweep, so clearances are refined.
const PairTolerance kTol{0.01, 0.0025, 0.01};
const double kEps = kTol.eps, kDelta = kTol.delta;
const double kMargin = kEps - kDelta;  // at or below: must be clear
const double kHair = 1e-6;             // float32 vertices; far below delta
const Pose kOrigin{0, 0, 0, 0, 0, 0};

struct Shape {
    std::string name;
    Mesh mesh;
    std::shared_ptr<const PartGeometry> geom;
};

Shape shape(std::string name, Mesh mesh) {
    auto g = build_part_geometry(mesh);
    return {std::move(name), std::move(mesh), std::move(g)};
}

Pose at(double x, double y, double z, double rx = 0, double ry = 0, double rz = 0) { return {x, y, z, rx, ry, rz}; }

std::string str(const Pose& p) {
    std::ostringstream o;
    o.precision(17);
    o << "[" << p[0] << ", " << p[1] << ", " << p[2] << ", " << p[3] << ", " << p[4] << ", " << p[5] << "]";
    return o.str();
}

// Pose of G * pose_transform(p) (XYZ Euler: R = Rz Ry Rx), to move a whole configuration rigidly.
Pose compose(const RigidTransform& G, const Pose& p) {
    const RigidTransform T = pose_transform(p);
    const Mat3 R = G.R * T.R;
    const Vec3 t = G.R * T.t + G.t;
    const double ry = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    return {t.x(), t.y(), t.z(), std::atan2(R(2, 1), R(2, 2)), ry, std::atan2(R(1, 0), R(0, 0))};
}

PairResult engine(const Shape& A, const Pose& pa, const Shape& B, const Pose& pb) {
    return test_pair(*A.geom, pose_transform(pa), *B.geom, pose_transform(pb), kTol);
}

ref::Measures reference(const Shape& A, const Pose& pa, const Shape& B, const Pose& pb, double h = 0.004) {
    return ref::measure(ref::place(A.mesh, pa), ref::place(B.mesh, pb), {h, h});
}

std::string describe(const Shape& A, const Pose& pa, const Shape& B, const Pose& pb) {
    return A.name + " at " + str(pa) + " vs " + B.name + " at " + str(pb);
}

// The engine's verdict for both argument orders, and (when colliding) its depth is a lower
// bound of the true max(P, D), here given as `true_upper`.
void expect_verdict(bool collide, const Shape& A, const Pose& pa, const Shape& B, const Pose& pb,
                    double true_upper = 1e300) {
    for (int order = 0; order < 2; ++order) {
        const PairResult r = order == 0 ? engine(A, pa, B, pb) : engine(B, pb, A, pa);
        const std::string what = (order == 0 ? describe(A, pa, B, pb) : describe(B, pb, A, pa));
        EXPECT_EQ(r.collide, collide) << what << " depth " << r.depth << " clearance " << r.clearance;
        if (r.collide) {
            EXPECT_GT(r.depth, kMargin) << what;
            EXPECT_LE(r.depth, true_upper + kHair) << what;
        } else {
            EXPECT_GE(r.clearance, 0.0) << what;
        }
    }
}

const Shape& unit_cube() {
    static const Shape s = shape("cube(1)", cube(1));
    return s;
}

// Tight fit of SPEC 5: peg of radius r, 24 segments inscribed, in a 40-segment circumscribed
// hole of the same radius r through a 2 x 2 x 0.4 plate. The peg's polygon lies inside the
// circle, the hole's contains it: no contact deeper than 0 anywhere.
constexpr double kPegR = 0.3;
const Shape& peg() {
    static const Shape s = shape("peg(r 0.3, h 0.8, 24 inscribed)", cylinder(kPegR, 0.8, 24, Polygon::Inscribed));
    return s;
}
const Shape& plate() {
    static const Shape s = shape("plate(2 x 2 x 0.4, hole r 0.3, 40 circumscribed)", plate_with_hole(2, 0.4, kPegR, 40));
    return s;
}

}  // namespace

// Unit boxes overlapping by o along x: P = o, D = o / 2 (see test_collision_reference.cpp).
TEST(PairTest, BoxesOverlappingByHalfEpsDoNotCollide) {
    const Pose pb = at(1 - 0.5 * kEps, 0, 0);
    expect_verdict(false, unit_cube(), kOrigin, unit_cube(), pb);
    EXPECT_LE(reference(unit_cube(), kOrigin, unit_cube(), pb, 0.002).hi(), kMargin);
}

TEST(PairTest, BoxesOverlappingByTwoEpsCollide) {
    const Pose pb = at(1 - 2 * kEps, 0, 0);
    expect_verdict(true, unit_cube(), kOrigin, unit_cube(), pb, 2 * kEps);
    EXPECT_GE(reference(unit_cube(), kOrigin, unit_cube(), pb).lo(), kEps + kDelta);
}

// Flush faces: P = D = 0 (every surface point is at most on the other's surface).
TEST(PairTest, FlushFacesDoNotCollide) {
    expect_verdict(false, unit_cube(), kOrigin, unit_cube(), at(1, 0, 0));
    expect_verdict(false, unit_cube(), kOrigin, unit_cube(), at(0.3, -0.2, 1));  // offset, partial face overlap
    const Shape small = shape("box(0.4, 0.3, 0.2)", box(0.4, 0.3, 0.2));
    const Shape big = shape("box(3, 2, 1)", box(3, 2, 1));
    expect_verdict(false, small, at(0.5, 0.2, 0.6), big, kOrigin);  // resting on the top face
    // The same configuration moved rigidly anywhere stays flush.
    const RigidTransform G = pose_transform(at(1.3, -0.7, 2.1, 0.4, -1.1, 2.5));
    expect_verdict(false, small, compose(G, at(0.5, 0.2, 0.6)), big, compose(G, kOrigin));
    expect_verdict(false, unit_cube(), compose(G, kOrigin), unit_cube(), compose(G, at(1, 0, 0)));
    // In contact, the clearance promise caps it at eps - delta (pushing A into B by it must
    // leave P below eps - delta).
    const PairResult r = engine(unit_cube(), kOrigin, unit_cube(), at(1, 0, 0));
    EXPECT_LE(r.clearance, kMargin + kHair);
}

TEST(PairTest, TightPegInHoleDoesNotCollide) {
    expect_verdict(false, peg(), kOrigin, plate(), kOrigin);
    expect_verdict(false, peg(), at(0, 0, 0.45), plate(), kOrigin);  // half inserted
    const RigidTransform G = pose_transform(at(-0.4, 0.9, 0.2, 0.3, -0.5, 1.1));
    expect_verdict(false, peg(), compose(G, kOrigin), plate(), compose(G, kOrigin));
    // The peg's polygon lies strictly inside the hole's (true P = D = 0): no sample of either
    // surface is inside the other (coarse samples: the surfaces run 1e-4 apart, nothing prunes).
    EXPECT_LE(reference(peg(), kOrigin, plate(), kOrigin, 0.02).lo(), kHair);
}

// The peg shifted by 3 eps along x: its vertical edge at angle 0, x = 0.33, is
// 0.33 - r / cos(pi / 40) = 0.029073 from the hole's vertex at angle 0 (the nearest point of
// the hole wall), so P >= 0.029073; by symmetry the 45-degree shift (both polygons have a
// vertex at 45 degrees) is the same. The y shift goes along no vertex of the hole but still
// pushes a peg vertex ~0.029 into the wall.
TEST(PairTest, TightPegShiftedSidewaysByThreeEpsCollides) {
    const double s = 3 * kEps;
    const double p_lower = 0.33 - kPegR / std::cos(M_PI / 40);
    const ref::Measures m = reference(peg(), at(s, 0, 0), plate(), kOrigin, 0.005);
    EXPECT_GE(m.lo(), kEps + kDelta);
    EXPECT_GE(m.hi(), p_lower - kHair);
    expect_verdict(true, peg(), at(s, 0, 0), plate(), kOrigin, m.hi());
    expect_verdict(true, peg(), at(0, s, 0), plate(), kOrigin);
    expect_verdict(true, peg(), at(s * std::sqrt(0.5), s * std::sqrt(0.5), 0.1), plate(), kOrigin);
}

// A 2 x 2 x 0.012 plate pierced by a rod of radius 0.2: the rod's surface is at most 0.006
// deep in the plate and D <= 0.006, but the plate's faces run through the rod (the plate's
// top-face point on the axis is ~0.196 from the rod's side): only P(plate in rod) decides.
TEST(PairTest, ThinPlatePiercedByRodCollides) {
    const Shape thin = shape("box(2, 2, 0.012)", box(2, 2, 0.012));
    const Shape rod = shape("rod(r 0.2, h 1, 16 inscribed)", cylinder(0.2, 1, 16, Polygon::Inscribed));
    expect_verdict(true, rod, kOrigin, thin, kOrigin, 0.2);
    expect_verdict(true, rod, at(0.3, -0.4, 0.1, 0.5, 0.2, 0), thin, kOrigin, 0.2);
    const ref::Measures one_way = ref::surface_penetration(ref::place(rod.mesh, kOrigin), ref::place(thin.mesh, kOrigin), {0.004, 0.004});
    EXPECT_LE(one_way.P, 0.006 + kHair);  // the rod's surface alone would not collide
}

TEST(PairTest, PartInsideAnotherCollides) {
    const Shape small = shape("cube(0.3)", cube(0.3));
    const Shape big = shape("cube(2)", cube(2));
    expect_verdict(true, small, at(0.3, -0.2, 0.1, 0.2, 0.3, 0.4), big, kOrigin, 1.0);
    // Tucked inside with every face 0.005 from the outer one: P = 0.005, D = 0.495.
    const Shape tucked = shape("cube(0.99)", cube(0.99));
    expect_verdict(true, tucked, kOrigin, unit_cube(), kOrigin, 0.495);
}

// Identical parts placed on each other: coincident surfaces (P = 0), D = the largest ball.
TEST(PairTest, IdenticalPartsPlacedOnEachOtherCollide) {
    const Pose p = at(0.2, 0.4, -0.3, 0.7, -0.2, 0.1);
    expect_verdict(true, unit_cube(), p, unit_cube(), p, 0.5);
    expect_verdict(true, peg(), p, peg(), p, kPegR);
    expect_verdict(true, plate(), p, plate(), p, 0.2);
    // Shifted by half eps: P = 0.005 (the end faces), D = 0.4975 (the shared box).
    expect_verdict(true, unit_cube(), kOrigin, unit_cube(), at(0.5 * kEps, 0, 0), 0.5);
}

// A unit cube rotated 45 degrees about x, its lower edge o below the top face of a box:
// P = o, D = o (sqrt 2 - 1) (test_collision_reference.cpp).
TEST(PairTest, RotatedEdgeIntoFace) {
    const Shape slab = shape("box(3, 3, 1)", box(3, 3, 1));
    const RigidTransform G = pose_transform(at(0.5, 1, -2, -0.6, 0.9, 0.3));
    for (double o : {0.5 * kEps, 2 * kEps}) {
        const Pose pa = at(0, 0, std::sqrt(0.5) - o, M_PI / 4, 0, 0), pb = at(0.2, 0.1, -0.5);
        expect_verdict(o > kEps, unit_cube(), pa, slab, pb, o);
        expect_verdict(o > kEps, unit_cube(), compose(G, pa), slab, compose(G, pb), o);
    }
}

// Parts apart by a gap g = 0.1 (clear), with A's unit direction towards B.
struct GapCase {
    const char* what;
    Shape a, b;
    Pose pa, pb;
    Vec3 towards;
    double gap;
};

std::vector<GapCase> gap_cases() {
    const double g = 0.1;
    const double d = (1 + g) / std::sqrt(2.0);  // two cubes turned 45 deg about z, faces 0.1 apart along (1, 1)
    return {
        {"boxes along x", unit_cube(), unit_cube(), kOrigin, at(1 + g, 0.2, -0.1), Vec3::UnitX(), g},
        {"diamonds (bounding boxes overlap, solids apart)", unit_cube(), unit_cube(), at(0, 0, 0, 0, 0, M_PI / 4),
         at(d, d, 0.3, 0, 0, M_PI / 4), Vec3(1, 1, 0).normalized(), g},
        {"edge above a face", unit_cube(), shape("box(3, 3, 1)", box(3, 3, 1)),
         at(0, 0, std::sqrt(0.5) + g, M_PI / 4, 0, 0), at(0, 0, -0.5), -Vec3::UnitZ(), g},
    };
}

// The clearance promise: no point of A moving more than the clearance may bring max(P, D)
// to eps - delta, so pushing A straight at B shows clearance <= g + eps - delta; and pushing
// (or turning) A by the clearance minus a hair stays clear for the engine and the reference.
TEST(PairTest, GapGivesAnHonestClearance) {
    for (const GapCase& c : gap_cases()) {
        SCOPED_TRACE(c.what);
        const PairResult r = engine(c.a, c.pa, c.b, c.pb);
        ASSERT_FALSE(r.collide);
        EXPECT_LE(r.clearance, c.gap + kMargin + kHair);
        const double move = r.clearance - kHair;
        Pose pushed = c.pa;
        for (int k = 0; k < 3; ++k) pushed[k] += move * c.towards[k];
        EXPECT_FALSE(engine(c.a, pushed, c.b, c.pb).collide) << describe(c.a, pushed, c.b, c.pb);
        EXPECT_LT(reference(c.a, pushed, c.b, c.pb, 0.004).lo(), kMargin) << describe(c.a, pushed, c.b, c.pb);
        // A turn about A's centre moves no point more than angle * radius.
        const double radius = c.a.geom->radius;
        Pose turned = c.pa;
        turned[3] += move / radius;
        EXPECT_FALSE(engine(c.a, turned, c.b, c.pb).collide) << describe(c.a, turned, c.b, c.pb);
    }
}

// Not a contract but what makes conservative advancement work: parts a gap g apart, also
// where their bounding boxes overlap, get a clearance beyond the bare margin eps - delta,
// i.e. a proven positive separation. (The separation is a patch-level lower bound, d - rho,
// so it can be well below g for large triangles; docs/collisions.md.)
TEST(PairTest, ClearanceIsUsefulForSeparatedParts) {
    for (const GapCase& c : gap_cases()) {
        const PairResult r = engine(c.a, c.pa, c.b, c.pb);
        EXPECT_GT(r.clearance, kMargin) << c.what << ": " << describe(c.a, c.pa, c.b, c.pb);
    }
}

// Verdicts against the brute-force reference's bracket of max(P, D), counted.
struct PairTally {
    int collide = 0, clear = 0, ambiguous = 0, clear_overlapping = 0, disagreements = 0;
    std::string summary(int pairs) const {
        std::ostringstream o;
        o << pairs << " pairs: must collide " << collide << ", must be clear " << clear << " (of which overlapping "
          << clear_overlapping << "), within the reference's error band " << ambiguous << ", disagreements "
          << disagreements;
        return o.str();
    }
};

// One pair against the reference: the verdict (the depth a lower bound), and a clearance
// checked by pushing A that far (minus a hair) along u, towards B.
void check_against_reference(const Shape& A, const Pose& pa, const Shape& B, const Pose& pb, const Vec3& u,
                             const std::string& what, PairTally& tally) {
    const ref::Measures m = ref::measure(ref::place(A.mesh, pa), ref::place(B.mesh, pb), {0.004, 0.004});
    const PairResult r = engine(A, pa, B, pb);
    const bool must_collide = m.lo() >= kEps + kDelta, must_clear = m.hi() <= kMargin;
    tally.collide += must_collide;
    tally.clear += must_clear;
    tally.ambiguous += !must_collide && !must_clear;
    tally.clear_overlapping += must_clear && m.lo() > 0;
    const bool wrong = (must_collide && !r.collide) || (must_clear && r.collide) ||
                       (r.collide && r.depth > m.hi() + kHair);  // the depth is a lower bound
    if (wrong) {
        ++tally.disagreements;
        ADD_FAILURE() << what << ": " << describe(A, pa, B, pb) << "\n  reference P " << m.P << " (+" << m.P_err
                      << ") D " << m.D << " (+" << m.D_err << ")\n  engine collide " << r.collide << " depth "
                      << r.depth << " clearance " << r.clearance;
    }
    if (!r.collide && r.clearance > 0) {
        Pose pushed = pa;
        for (int k = 0; k < 3; ++k) pushed[k] += (r.clearance - kHair) * u[k];
        EXPECT_FALSE(engine(A, pushed, B, pb).collide) << "clearance " << r.clearance << ": pushed "
                                                       << describe(A, pushed, B, pb);
        const ref::Measures mp = ref::measure(ref::place(A.mesh, pushed), ref::place(B.mesh, pb), {0.004, 0.004});
        EXPECT_LT(mp.lo(), kMargin) << "clearance " << r.clearance << " too large: pushed " << describe(A, pushed, B, pb);
    }
}

// B (turned by pb's angles) placed with its lowest feature along u at `target`, pushed o
// along -u: pb's position set.
void place_lowest_feature(const Shape& B, const Vec3& target, const Vec3& u, double o, Pose& pb) {
    const ref::PlacedMesh b0 = ref::place(B.mesh, {0, 0, 0, pb[3], pb[4], pb[5]});
    double lowest = 1e300;
    for (const Vec3& w : b0.v) lowest = std::min(lowest, w.dot(u));
    Vec3 feature = Vec3::Zero();
    int count = 0;
    for (const Vec3& w : b0.v)
        if (w.dot(u) < lowest + 1e-6) feature += w, ++count;
    feature /= count;
    const Vec3 cb = target - feature - o * u;
    for (int k = 0; k < 3; ++k) pb[k] = cb[k];
}

// Random pairs near contact against the reference. A is placed anywhere; u is the outward
// normal of a random triangle of A (a supporting plane: the shapes are convex); B, turned
// at random (or like A, for face-on contacts), has its lowest feature along u put on a
// random point of that triangle, then pushed o along -u, o uniform in [-5 eps, 5 eps] (one
// pair in four in [0, 0.4 eps]: overlapping but clear). Every verdict against the brute-
// force reference's bracket of max(P, D), and every clearance checked by a push.
void expect_random_pairs_agree_with_reference(const std::vector<Shape>& shapes, uint64_t seed, int kPairs) {
    Rng rng(seed);
    PairTally tally;
    for (int trial = 0; trial < kPairs; ++trial) {
        const Shape& A = shapes[rng.next() % shapes.size()];
        const Shape& B = shapes[rng.next() % shapes.size()];
        Pose pa;
        for (int k = 0; k < 3; ++k) pa[k] = rng.uniform(-1, 1);
        for (int k = 3; k < 6; ++k) pa[k] = rng.uniform(-M_PI, M_PI);
        Pose pb = pa;
        if (rng.uniform() < 0.75)
            for (int k = 3; k < 6; ++k) pb[k] = rng.uniform(-M_PI, M_PI);
        const ref::PlacedMesh a_world = ref::place(A.mesh, pa);
        const auto& t = A.mesh.triangles[rng.next() % A.mesh.triangles.size()];
        const Vec3 v0 = a_world.v[t[0]], v1 = a_world.v[t[1]], v2 = a_world.v[t[2]];
        const Vec3 u = (v1 - v0).cross(v2 - v0).normalized();
        double w0 = rng.uniform(), w1 = rng.uniform();
        if (w0 + w1 > 1) w0 = 1 - w0, w1 = 1 - w1;
        const Vec3 target = v0 + w0 * (v1 - v0) + w1 * (v2 - v0);
        // One pair in four is pushed in only slightly: overlapping, yet required clear.
        const double o = trial % 4 == 3 ? rng.uniform(0, 0.4 * kEps) : rng.uniform(-5 * kEps, 5 * kEps);
        place_lowest_feature(B, target, u, o, pb);
        check_against_reference(A, pa, B, pb, u, "pair " + std::to_string(trial) + " offset " + std::to_string(o), tally);
    }
    std::cout << "[ random pairs ] " << tally.summary(kPairs) << "\n";
    EXPECT_GE(tally.collide, kPairs / 5);
    EXPECT_GE(tally.clear, kPairs / 5);
    EXPECT_GE(tally.clear_overlapping, kPairs / 20);
    EXPECT_EQ(tally.disagreements, 0);
}

TEST(PairTest, RandomPairsNearContactAgreeWithReference) {
    const std::vector<Shape> shapes = {
        shape("cube(1)", cube(1)),
        shape("box(1.5, 0.7, 0.5)", box(1.5, 0.7, 0.5)),
        shape("box(3, 0.5, 0.6)", box(3, 0.5, 0.6)),
        shape("cube(0.5)", cube(0.5)),
        shape("cylinder(0.4, 1.2, 16 inscribed)", cylinder(0.4, 1.2, 16, Polygon::Inscribed)),
        shape("cylinder(0.6, 0.5, 12 circumscribed)", cylinder(0.6, 0.5, 12, Polygon::Circumscribed)),
    };
    expect_random_pairs_agree_with_reference(shapes, 20240611, 300);
}

// Closed form for a peg of cylinder(r, h, n, Inscribed) turned by rz about its axis and offset
// by (ox, oy) in plate_with_hole(side, t, r, n), upright, spanning the plate's thickness: in
// every horizontal section between the plate's faces the peg and the hole are the same two
// convex n-gons, and within eps of the wall the faces are farther than any depth here, so P
// is the 2-d one. The peg's boundary outside the hole: distance to the hole's polygon,
// convex, so largest at a peg vertex. The hole's boundary inside the peg: distance to the
// peg's boundary, the least over its edge lines, concave, so sampled along each hole edge
// (to ~1e-5 here). D <= P (a ball in both lies in the lens between the two boundaries).
double pressed_peg_depth(double r, int n, double rz, double ox, double oy) {
    const double ri = vertex_radius(r, n, Polygon::Circumscribed);
    const auto vertex = [&](double radius, double turn, double x0, double y0, int k) {
        const double a = 2 * M_PI * k / n + turn;
        return Eigen::Vector2d(x0 + radius * std::cos(a), y0 + radius * std::sin(a));
    };
    // Signed distance inside a counter-clockwise convex polygon (negative outside near an edge).
    const auto inside_distance = [&](const Eigen::Vector2d& x, double radius, double turn, double x0, double y0) {
        double d = 1e300;
        for (int k = 0; k < n; ++k) {
            const Eigen::Vector2d a = vertex(radius, turn, x0, y0, k), b = vertex(radius, turn, x0, y0, k + 1);
            const Eigen::Vector2d e = (b - a).normalized();
            d = std::min(d, e.x() * (x.y() - a.y()) - e.y() * (x.x() - a.x()));
        }
        return d;
    };
    const auto outside_distance = [&](const Eigen::Vector2d& x, double radius, double turn, double x0, double y0) {
        if (inside_distance(x, radius, turn, x0, y0) >= 0) return 0.0;
        double d = 1e300;
        for (int k = 0; k < n; ++k) {
            const Eigen::Vector2d a = vertex(radius, turn, x0, y0, k), b = vertex(radius, turn, x0, y0, k + 1);
            const double s = std::clamp((x - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
            d = std::min(d, (x - (a + s * (b - a))).norm());
        }
        return d;
    };
    double P = 0;
    for (int k = 0; k < n; ++k) P = std::max(P, outside_distance(vertex(r, rz, ox, oy, k), ri, 0, 0, 0));
    constexpr int kSamples = 400;
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d a = vertex(ri, 0, 0, 0, k), b = vertex(ri, 0, 0, 0, k + 1);
        for (int j = 0; j <= kSamples; ++j)
            P = std::max(P, inside_distance(a + (double(j) / kSamples) * (b - a), r, rz, ox, oy));
    }
    return P;
}

// A peg pressed into its hole's wall, the pose issue 5's throughput batch got stuck on (a pin
// offset sideways by the model's noise, sliding down its hole with its side up to eps deep in
// the wall): a fine 64-segment peg, its long side triangles running out past both faces of the
// plate, in a 64-segment hole, offset by o in [0.3 eps, 2 eps] in a random direction, turned
// at random, at random heights. The free space in front of the wall is convex (the hole), which
// the pair test's convex free-space bound uses near the rims too (the plate's faces hide behind
// the wall's planes). Verdicts, both argument orders, against pressed_peg_depth: clear at or
// below eps - delta, colliding at or above eps + delta (beyond a 1e-4 margin for the float
// vertices and the sampling), the depth found never above P; both verdicts must occur.
// The trials of the test below for a peg of height h: pressed_peg_depth holds while the
// peg's side runs through the whole plate (0.4 thick), heights within +-0.15 keep it so.
static void expect_pressed_peg_verdicts(const char* name, double h, uint64_t seed) {
    constexpr int kSegments = 64;
    const Shape pin = shape(name, cylinder(kPegR, h, kSegments, Polygon::Inscribed));
    const Shape holed = shape("plate(2 x 2 x 0.4, hole r 0.3, 64 circumscribed)", plate_with_hole(2, 0.4, kPegR, kSegments));
    constexpr double kSlack = 1e-4;
    Rng rng(seed);
    int must_collide = 0, must_clear = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const double o = rng.uniform(0.3 * kEps, 2 * kEps), angle = rng.uniform(-M_PI, M_PI);
        const double rz = rng.uniform(-M_PI, M_PI);
        const Pose pa = at(o * std::cos(angle), o * std::sin(angle), rng.uniform(-0.15, 0.15), 0, 0, rz);
        const double P = pressed_peg_depth(kPegR, kSegments, rz, pa[0], pa[1]);
        if (P <= kMargin - kSlack) {
            ++must_clear;
            expect_verdict(false, pin, pa, holed, kOrigin);
        } else if (P >= kEps + kDelta + kSlack) {
            ++must_collide;
            expect_verdict(true, pin, pa, holed, kOrigin, P);
        }
    }
    EXPECT_GE(must_collide, 15);
    EXPECT_GE(must_clear, 10);
}

TEST(PairTest, PegPressedIntoItsHoleWallAgreesWithClosedForm) {
    expect_pressed_peg_verdicts("peg(r 0.3, h 0.8, 64 inscribed)", 0.8, 20261225);
}

// The same with a peg 7.5 times the plate's thickness, like the throughput batch's pins (5.2
// long through a 1.16 plate): its side triangles are slivers of radius ~1.5 = 150 eps, above
// hd::kCertifyRadius, so the test splits them without trying the contact certificates until
// the pieces are small enough, then certifies those; the verdicts must not change.
TEST(PairTest, LongPegPressedIntoItsHoleWallAgreesWithClosedForm) {
    ASSERT_GT(1.5, hd::kCertifyRadius * kEps);
    expect_pressed_peg_verdicts("peg(r 0.3, h 3, 64 inscribed)", 3.0, 20261226);
}

// Two boxes welded along a common edge (its four faces, two each way, make it non-manifold):
// not watertight, so no pseudo-normal shortcut, but every edge is walked equally often each
// way, so the winding number is an integer off the surface and the pair test may use its
// disjointness and shifted-patch certificates (real AutoMate parts such as 00471's Part_1 are
// like this). Their verdicts must still be the reference's, with this part on either side.
TEST(PairTest, BoxesWeldedAlongAnEdgeAgreeWithReference) {
    Mesh m = inside_test::merged(box(0.8, 0.8, 1), box(0.8, 0.8, 1), Eigen::Vector3f(0.8f, 0.8f, 0));
    // The second box's copies of the two shared corners replaced by the first box's.
    const uint32_t n = uint32_t(m.vertices.size() / 2);
    for (auto& t : m.triangles)
        for (uint32_t& i : t)
            for (uint32_t j = 0; j < n; ++j)
                if (i >= n && m.vertices[i] == m.vertices[j]) i = j;
    const MeshTopology topo = mesh_topology(m);
    ASSERT_EQ(topo.nonmanifold_edges, 1u);
    ASSERT_TRUE(topo.unbalanced.empty());
    const Shape welded = shape("two boxes welded along an edge", m);
    ASSERT_TRUE(welded.geom->integer_winding);
    ASSERT_FALSE(welded.geom->closed);
    // Pairs with the welded part on both sides, and the reentrant corner at the weld (where
    // a patch meets both boxes) reached by a small cube.
    const std::vector<Shape> shapes = {welded, welded, shape("cube(0.5)", cube(0.5)),
                                       shape("cylinder(0.3, 0.9, 12 inscribed)", cylinder(0.3, 0.9, 12, Polygon::Inscribed))};
    expect_random_pairs_agree_with_reference(shapes, 20261218, 300);
    // A cube tucked into the reentrant corner beside the weld, flush with both boxes' faces
    // there: clear; pushed 3 eps into one of them: a collision.
    const Shape small = shape("cube(0.4)", cube(0.4));
    expect_verdict(false, welded, kOrigin, small, at(0.6, 0.2, 0));
    expect_verdict(true, welded, kOrigin, small, at(0.6 - 3 * kEps, 0.2, 0));
}

// A unit cube with a 1/8 x 1/8 window in its top face: an open surface whose inside region
// (winding number >= 0.5) ends at the window's plane across the window, not at a surface. A
// part poking through the window, or a larger one pressed onto the face over it, has surface
// points inside at the depth of their distance to the window's rim (up to 1/16 = 6.25 eps
// at its centre): the pair test must find them (rules that took a ball's side from its
// centre missed some) and still clear parts that stay above the window's plane.
TEST(PairTest, PartsAtAWindowInAnOpenSurfaceAgreeWithReference) {
    const Shape windowed = shape("cube(1) with a 0.125 window", cube_with_window(1, 0.125));
    ASSERT_FALSE(windowed.geom->integer_winding);
    ASSERT_EQ(windowed.geom->boundary.size(), 4u);
    const Shape big = shape("cube(0.5)", cube(0.5));
    // Pressed 0.25 eps onto the face over the window: under the window's centre its bottom face
    // is inside at depth ~1/16 (at most the window's half-diagonal, 0.089). Lifted as much: clear.
    expect_verdict(true, windowed, kOrigin, big, at(0, 0, 0.75 - 0.25 * kEps), 0.09);
    expect_verdict(false, windowed, kOrigin, big, at(0, 0, 0.75 + 0.25 * kEps));
    // A thin stick through the window's middle, 3 eps below its plane and clear of the rim:
    // its end is inside at depth ~1/16 - 0.015.
    const Shape stick = shape("box(0.03, 0.03, 0.3)", box(0.03, 0.03, 0.3));
    expect_verdict(true, windowed, kOrigin, stick, at(0, 0, 0.65 - 3 * kEps), 0.075);
    expect_verdict(false, windowed, kOrigin, stick, at(0, 0, 0.65 + 0.5 * kEps));

    // Random probes over the window (and the ring around it), turned at random (one in four
    // square to the face), the lowest feature along the face's normal put on the face's plane
    // and pushed in by -2 eps .. 8 eps; the whole configuration moved rigidly at random.
    const std::vector<Shape> probes = {big, stick, shape("cube(0.06)", cube(0.06)),
                                       shape("cylinder(0.04, 0.2, 12 inscribed)", cylinder(0.04, 0.2, 12, Polygon::Inscribed))};
    Rng rng(20261224);
    PairTally tally;
    const int kPairs = 80;
    for (int trial = 0; trial < kPairs; ++trial) {
        const Shape& B = probes[rng.next() % probes.size()];
        Pose pb{0, 0, 0, 0, 0, 0};
        if (trial % 4 != 0)
            for (int k = 3; k < 6; ++k) pb[k] = rng.uniform(-M_PI, M_PI);
        const Vec3 up(0, 0, 1);
        const Vec3 target(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), 0.5);
        place_lowest_feature(B, target, up, rng.uniform(-2 * kEps, 8 * kEps), pb);
        Pose move;
        for (int k = 0; k < 3; ++k) move[k] = rng.uniform(-1, 1);
        for (int k = 3; k < 6; ++k) move[k] = rng.uniform(-M_PI, M_PI);
        const RigidTransform G = pose_transform(move);
        const Pose pa = compose(G, kOrigin), pbw = compose(G, pb);
        const Vec3 u = G.R * up;
        const std::string what = "probe " + std::to_string(trial);
        check_against_reference(windowed, pa, B, pbw, u, what, tally);
        check_against_reference(B, pbw, windowed, pa, -u, what + " (swapped)", tally);
    }
    std::cout << "[ window probes ] " << tally.summary(2 * kPairs) << "\n";
    EXPECT_GE(tally.collide, kPairs / 2);
    EXPECT_GE(tally.clear, kPairs / 4);
    EXPECT_EQ(tally.disagreements, 0);
}

// A fold: a tetrahedron of height 1e-6 over a unit triangle is watertight, but at each base
// vertex the base's -z and the sides' nearly +z cancel, so the pseudo-normals there are
// numerically arbitrary. Such vertices and fin edges must go to the winding number (they
// made points 0.87 outside a real AutoMate part read as inside), and inside-ness must then
// agree with the brute-force winding number everywhere around the fold.
TEST(PairTest, FoldedFeaturesAreDecidedByTheWindingNumber) {
    Mesh m;
    m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3f, 0.3f, 1e-6f}};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    const auto g = build_part_geometry(m);
    ASSERT_TRUE(g->integer_winding);
    for (int i = 0; i < 3; ++i) EXPECT_FALSE(g->vertex_reliable[i]) << "base vertex " << i;
    for (size_t t = 0; t < g->tri.size(); ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = g->tri[t][k], b = g->tri[t][(k + 1) % 3];
            if (a != 3 && b != 3) EXPECT_FALSE(g->edge_reliable[3 * t + k]) << "base edge " << a << "-" << b;
        }
    const hd::GeomView v = view(*g);
    const ref::PlacedMesh placed = ref::place(m, kOrigin);
    Rng rng(5);
    int disagreements = 0;
    for (int i = 0; i < 3000; ++i) {
        const Vec3 x(rng.uniform(-1, 2), rng.uniform(-1, 2), rng.uniform(-1, 1));
        disagreements += hd::inside(v, hd::V3{x.x(), x.y(), x.z()}) != ref::inside(placed, x);
    }
    EXPECT_EQ(disagreements, 0);
}
