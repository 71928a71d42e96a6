// Pose math of SPEC 1 against hand-computed matrices and the closed form of Rz Ry Rx.
#include <gtest/gtest.h>

#include <cmath>

#include "core/pose.hpp"

using namespace cadmate;

static void expect_matrix(const Mat3& got, const double (&want)[3][3], double tol) {
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got(r, c), want[r][c], tol) << "entry (" << r << "," << c << ")";
}

TEST(Pose, QuarterTurnsMatchHandComputedMatrices) {
    // Rx(90): y -> z.
    expect_matrix(euler_xyz_matrix(M_PI / 2, 0, 0), {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, 1e-15);
    // Ry(90) * Rx(90), multiplied out by hand.
    expect_matrix(euler_xyz_matrix(M_PI / 2, M_PI / 2, 0), {{0, 1, 0}, {0, 0, -1}, {-1, 0, 0}}, 1e-15);
    // Rz(90) * Rx(90); columns are the images: x -> x -> y, y -> z -> z, z -> -y -> x.
    expect_matrix(euler_xyz_matrix(M_PI / 2, 0, M_PI / 2), {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, 1e-15);
}

TEST(Pose, GeneralAnglesMatchClosedForm) {
    const double rx = 0.3, ry = -0.7, rz = 1.1;
    const double cx = std::cos(rx), sx = std::sin(rx), cy = std::cos(ry), sy = std::sin(ry), cz = std::cos(rz),
                 sz = std::sin(rz);
    // The textbook expansion of Rz(rz) Ry(ry) Rx(rx).
    const double want[3][3] = {{cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz},
                               {cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz},
                               {-sy, sx * cy, cx * cy}};
    expect_matrix(euler_xyz_matrix(rx, ry, rz), want, 1e-14);
}

TEST(Pose, TransformPlacesLocalPointAtRxPlusT) {
    const Pose p{1, 2, 3, 0, 0, M_PI / 2};
    const Vec3 x = pose_transform(p).apply(Vec3(1, 0, 0));  // Rz(90) (1,0,0) = (0,1,0), + t
    EXPECT_NEAR(x.x(), 1.0, 1e-15);
    EXPECT_NEAR(x.y(), 3.0, 1e-15);
    EXPECT_NEAR(x.z(), 3.0, 1e-15);
}

TEST(Pose, WrapAngleIntoHalfOpenInterval) {
    EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-15);
    EXPECT_DOUBLE_EQ(wrap_angle(M_PI), M_PI);
    EXPECT_DOUBLE_EQ(wrap_angle(-M_PI), M_PI);  // -pi is outside (-pi, pi]
    EXPECT_NEAR(wrap_angle(2 * M_PI + 0.1), 0.1, 1e-14);
    EXPECT_NEAR(wrap_angle(-7 * M_PI + 0.25), M_PI + 0.25 - 2 * M_PI, 1e-13);
    EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
}

TEST(Pose, DistancesAndLerp) {
    const Pose a{0, 0, 0, 0, 0, 0}, b{3, 4, 0, 0.3, 0, 2 * M_PI - 0.4};
    EXPECT_DOUBLE_EQ(translation_distance(a, b), 5.0);
    // wrap: rz difference -(2pi - 0.4) wraps to 0.4 -> sqrt(0.3^2 + 0.4^2) = 0.5
    EXPECT_NEAR(euler_wrapped_distance(a, b), 0.5, 1e-12);
    // geodesic of a single-axis rotation is that angle
    EXPECT_NEAR(geodesic_angle(a, Pose{0, 0, 0, 0, 0.7, 0}), 0.7, 1e-12);
    EXPECT_NEAR(geodesic_angle(a, Pose{0, 0, 0, 0, 0, 2 * M_PI - 0.4}), 0.4, 1e-12);
    const Pose mid = lerp_action(a, b, 0.5);
    EXPECT_DOUBLE_EQ(mid[0], 1.5);
    EXPECT_DOUBLE_EQ(mid[1], 2.0);
    EXPECT_EQ(add(a, b), b);
}
