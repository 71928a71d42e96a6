// The sweep's shared pose code (host/sweep/hd/hd_pose.hpp, hd_moves.hpp): portable sin/cos
// against the C library, the Euler matrix against Eigen's axis-angle product, and the dense
// pose schedule against the CPU sweep's own count of poses.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.hpp"
#include "sweep/hd/hd_moves.hpp"
#include "sweep/sweep.hpp"

using namespace cadmate;

TEST(HdPose, PortableSinCosMatchesLibm) {
    Rng rng(11);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        const double scale = i % 4 == 0 ? 1.0 : (i % 4 == 1 ? 10.0 : (i % 4 == 2 ? 1e3 : 1e-3));
        const double x = rng.uniform(-scale, scale);
        const hd::SinCos sc = hd::sincos_portable(x);
        worst = std::max({worst, std::abs(sc.s - std::sin(x)), std::abs(sc.c - std::cos(x))});
    }
    // A few ulp of 1 (the reduction by a two-part pi/2 loses about |k| * 1e-27 more).
    EXPECT_LT(worst, 1e-15);
    // Exact points.
    EXPECT_EQ(hd::sincos_portable(0.0).s, 0.0);
    EXPECT_EQ(hd::sincos_portable(0.0).c, 1.0);
    EXPECT_NEAR(hd::sincos_portable(M_PI / 2).s, 1.0, 1e-16);
    EXPECT_NEAR(hd::sincos_portable(-M_PI).c, -1.0, 1e-16);
    // Large and non-finite angles stay finite (or NaN for NaN/inf), never crash.
    EXPECT_TRUE(std::isfinite(hd::sincos_portable(1e200).s));
    EXPECT_TRUE(std::isnan(hd::sincos_portable(INFINITY).s));
    EXPECT_TRUE(std::isnan(hd::sincos_portable(NAN).c));
}

TEST(HdPose, EulerMatrixMatchesEigenProduct) {
    Rng rng(5);
    for (int i = 0; i < 10000; ++i) {
        const double rx = rng.uniform(-7, 7), ry = rng.uniform(-7, 7), rz = rng.uniform(-7, 7);
        const Mat3 ref = euler_xyz_matrix(rx, ry, rz);
        const hd::M3 R = hd::euler_xyz(rx, ry, rz);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) ASSERT_NEAR(R.m[3 * r + c], ref(r, c), 2e-15) << rx << " " << ry << " " << rz;
    }
}

TEST(HdPose, ScheduleHasTheCpuSweepsPoseCount) {
    // integrate_move's pose list must be the dense sweep's: same count (SweepStats::poses on a
    // sweep with no other part, which never stops early), s = k / n ending at 1 per action,
    // and the last pose equal to start + sum of actions.
    Rng rng(3);
    for (int trial = 0; trial < 200; ++trial) {
        hd::MoveDesc m{};
        m.radius = rng.uniform(0.05, 2.0);
        for (int i = 0; i < 6; ++i) m.start[i] = rng.uniform(-1, 1);
        const int na = int(rng.integer(1, 4));
        std::vector<double> actions;
        for (int a = 0; a < na; ++a)
            for (int i = 0; i < 6; ++i) actions.push_back(i < 3 ? rng.uniform(-0.5, 0.5) : rng.uniform(-0.3, 0.3));
        m.num_actions = uint32_t(na);
        const double step = 0.01;
        const uint32_t n = hd::move_pose_count(m, actions.data(), step);
        // The CPU sweep's count: sum over actions of n_a, plus the first start pose.
        uint64_t expected = 1;
        for (int a = 0; a < na; ++a) {
            Action act;
            for (int i = 0; i < 6; ++i) act[i] = actions[6 * a + i];
            expected += uint64_t(std::max(1.0, std::ceil(action_displacement_bound(act, m.radius) / step)));
        }
        ASSERT_EQ(n, expected);
        std::vector<hd::PoseDesc> poses(n);
        hd::integrate_move(m, 7, actions.data(), step, poses.data());
        EXPECT_EQ(poses.front().s, 0.0);
        EXPECT_EQ(poses.back().s, 1.0);
        EXPECT_EQ(poses.back().action, uint32_t(na - 1));
        for (uint32_t k = 0; k < n; ++k) {
            EXPECT_EQ(poses[k].local, k);
            EXPECT_EQ(poses[k].move, 7u);
            if (k > 0) {
                EXPECT_NEAR(poses[k].cum - poses[k - 1].cum, poses[k].step, 1e-12);
                EXPECT_LE(poses[k].step, step * (1 + 1e-12));
            }
        }
        for (int i = 0; i < 6; ++i) {
            double end = m.start[i];
            for (int a = 0; a < na; ++a) end += actions[6 * a + i];
            EXPECT_NEAR(poses.back().pose[i], end, 1e-12);
        }
    }
}
