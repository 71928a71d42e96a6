// The winding number's sum of solid angles (hd::AngleSum: one atan2 for all the terms, the
// turns counted) against the plain sum of one atan2 a term: on random terms of any size, on
// terms that turn the product many times round, on the axis cases; and the hierarchical
// winding number with no dipoles against the exact per-triangle sum on closed meshes of
// winding numbers -1, 0, 1 and 2.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "inside_test_util.hpp"
#include "mesh_builders.hpp"
#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;
using namespace cadmate::inside_test;

namespace {

// The reference: atan2 of each term.
double atan2_sum(const std::vector<std::pair<double, double>>& terms) {
    double s = 0;
    for (const auto& [x, y] : terms) s += std::atan2(y, x);
    return s;
}

double angle_sum(const std::vector<std::pair<double, double>>& terms) {
    hd::AngleSum a;
    for (const auto& [x, y] : terms) a.add(x, y);
    return a.value();
}

}  // namespace

TEST(WindingNumber, AngleSumIsTheSumOfAtan2OnRandomTermsOfAnySize) {
    Rng rng(41);
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 1 + int(rng.uniform(0, 3000));
        const double spread = trial % 2 ? 200.0 : 3.0;  // magnitudes 10^[-spread, spread]
        std::vector<std::pair<double, double>> terms;
        for (int i = 0; i < n; ++i) {
            const double scale = std::pow(10.0, rng.uniform(-spread, spread));
            terms.emplace_back(scale * rng.uniform(-1, 1), scale * rng.uniform(-1, 1));
        }
        EXPECT_NEAR(angle_sum(terms), atan2_sum(terms), 1e-12 * n) << "trial " << trial << ", " << n << " terms";
    }
}

// Terms of nearly a half turn each, the same way or alternating: the product goes round
// hundreds of times (or none), and every turn must be counted.
TEST(WindingNumber, AngleSumCountsEveryTurn) {
    for (double angle : {3.1, -3.1, 2.0, -0.5, 3.14159}) {
        std::vector<std::pair<double, double>> terms;
        for (int i = 0; i < 1000; ++i) terms.emplace_back(std::cos(angle), std::sin(angle));
        EXPECT_NEAR(angle_sum(terms), 1000 * std::atan2(std::sin(angle), std::cos(angle)), 1e-9) << angle;
        std::vector<std::pair<double, double>> alternating;
        for (int i = 0; i < 1000; ++i) alternating.emplace_back(std::cos(angle), (i % 2 ? -1 : 1) * std::sin(angle));
        EXPECT_NEAR(angle_sum(alternating), 0.0, 1e-9) << angle;
    }
}

// The axes, exactly as atan2 takes them: +pi for y = +0 with x < 0 and -pi for y = -0, 0 for
// x > 0, nothing for (0, 0), +-pi/2 on the imaginary axis; alone, after each other, and
// after products that sit on an axis (at angle 0 or pi).
TEST(WindingNumber, AngleSumOnTheAxes) {
    const double pi = M_PI;
    struct Case {
        std::vector<std::pair<double, double>> terms;
        double sum;
    };
    const Case cases[] = {
        {{{-1, 0.0}}, pi},
        {{{-1, -0.0}}, -pi},
        {{{-1, 0.0}, {-2, 0.0}}, 2 * pi},
        {{{-1, -0.0}, {-2, -0.0}}, -2 * pi},
        {{{-1, 0.0}, {-2, -0.0}}, 0.0},
        {{{-1, -0.0}, {-2, 0.0}}, 0.0},
        {{{-1, 0.0}, {-1, 0.0}, {-1, 0.0}}, 3 * pi},
        {{{-1, -0.0}, {-1, -0.0}, {-1, -0.0}}, -3 * pi},
        {{{2, 0.0}, {3, -0.0}}, 0.0},
        {{{0, 0}, {0, 0}}, 0.0},
        {{{0, 1}, {0, 1}}, pi},
        {{{0, -1}, {0, -1}, {0, -1}}, -1.5 * pi},
        {{{0, 1}, {-1, 0.0}}, 1.5 * pi},
        {{{0, 1}, {-1, -0.0}}, -0.5 * pi},
        {{{0, -1}, {-1, 0.0}}, 0.5 * pi},
        {{{0, -1}, {-1, -0.0}}, -1.5 * pi},
        {{{-1, 0.0}, {0, -1}, {0, -1}}, 0.0},
        {{{0, 0}, {-1, -0.0}, {5, 0.0}, {0, 1}}, -0.5 * pi},
    };
    for (size_t c = 0; c < std::size(cases); ++c) {
        EXPECT_NEAR(angle_sum(cases[c].terms), cases[c].sum, 1e-14) << "case " << c;
        EXPECT_NEAR(atan2_sum(cases[c].terms), cases[c].sum, 1e-14) << "case " << c << " (the reference)";
    }
    // Random mixes of axis terms and others: every sign of zero, every order.
    Rng rng(47);
    const std::pair<double, double> axis[] = {{-1, 0.0}, {-1, -0.0}, {1, 0.0}, {1, -0.0}, {0, 1}, {0, -1}, {0, 0}};
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<std::pair<double, double>> terms;
        const int n = 1 + int(rng.uniform(0, 12));
        for (int i = 0; i < n; ++i)
            terms.push_back(rng.uniform(0, 1) < 0.7 ? axis[int(rng.uniform(0, 7)) % 7]
                                                    : std::pair<double, double>{rng.uniform(-1, 1), rng.uniform(-1, 1)});
        EXPECT_NEAR(angle_sum(terms), atan2_sum(terms), 1e-12) << "trial " << trial;
    }
}

// With beta so large that no node is far enough for its dipole, the hierarchical winding
// number is the exact sum over every triangle, term for term but for the summation: on
// random points and points just off the surface of closed meshes whose winding numbers are
// -1 (inside out), 0, 1 and 2 (nested the same way round).
TEST(WindingNumber, WithoutDipolesItIsTheExactSum) {
    struct Case {
        const char* name;
        Mesh mesh;
    };
    const Case cases[] = {
        {"box", box(2.0, 1.0, 0.6)},
        {"inverted box", inverted(box(1, 1, 1))},
        {"nested boxes", merged(box(2, 2, 2), box(1, 1, 1))},
        {"fine tube", tube(0.5, 0.3, 0.8, 256)},
        {"plate with hole", plate_with_hole(1.0, 0.2, 0.25, 32)},
    };
    for (const Case& c : cases) {
        const auto g = build_part_geometry(c.mesh);
        double lo = 1e300, hi = -1e300;
        size_t n = 0;
        for (const Vec3& p : probe_points(*g, 43, 300)) {
            const double exact = winding_number_exact(*g, p);
            EXPECT_NEAR(winding_number(*g, p, 1e300), exact, 1e-10) << c.name << " at " << p.transpose();
            lo = std::min(lo, exact), hi = std::max(hi, exact);
            ++n;
        }
        EXPECT_GT(n, 300u) << c.name;
        // The points reach every winding number the mesh has: -1 or 2 where there is one.
        if (std::string(c.name) == "inverted box") EXPECT_LT(lo, -0.9) << c.name;
        if (std::string(c.name) == "nested boxes") EXPECT_GT(hi, 1.9) << c.name;
    }
}
