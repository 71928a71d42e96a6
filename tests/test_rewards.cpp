// Rewards of SPEC 6 against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "data/errors.hpp"
#include "execute/execute.hpp"
#include "parse/action_format.hpp"
#include "score/advantages.hpp"
#include "score/reward_config.hpp"
#include "score/rewards.hpp"
#include "test_fixtures.hpp"

using namespace cadmate;

namespace {

std::string plain_gt(const Assembly& a, const std::string& skip = "") {
    std::string text;
    for (const auto& id : a.order)
        if (id != skip) text += format_plain_block(id, a.parts[a.part_index(id)].trajectory) + "\n";
    return text;
}

RolloutScore score_plain(const Assembly& a, const std::string& text, const RewardConfig& c = {}) {
    const Execution ex = execute_rollout(a, parse_plain(text));
    return score_rollout(a, ex, c, nullptr);
}

}  // namespace

TEST(Rewards, ExponentialDecayValues) {
    RewardConfig c;
    EXPECT_DOUBLE_EQ(spatial_translation_reward(0.0, c), 1.0);
    EXPECT_NEAR(spatial_translation_reward(0.5, c), std::exp(-1.0), 1e-15);
    EXPECT_NEAR(spatial_translation_reward(1.0, c), 0.1353352832366127, 1e-15);  // e^-2
    EXPECT_NEAR(spatial_rotation_reward(M_PI / 18, c), 0.36787944117144233, 1e-15);  // e^-1
    EXPECT_NEAR(spatial_rotation_reward(M_PI / 9, c), 0.1353352832366127, 1e-15);
}

TEST(Rewards, GroundTruthScoresOne) {
    const Assembly a = fixtures::three_movable_parts();
    const RolloutScore s = score_plain(a, plain_gt(a));
    EXPECT_DOUBLE_EQ(s.spatial, 1.0);
    EXPECT_DOUBLE_EQ(s.format, 1.0);
    EXPECT_DOUBLE_EQ(s.collision_free, 1.0);
    EXPECT_DOUBLE_EQ(s.reward, 1.0);
    EXPECT_TRUE(s.passed);
    ASSERT_EQ(s.parts.size(), 3u);  // movable parts only, in part order
    EXPECT_EQ(s.parts[0].id, "Part_0");
    EXPECT_EQ(s.parts[2].id, "Part_3");
}

TEST(Rewards, KnownOffsetGivesExactDtDr) {
    Assembly a = fixtures::three_movable_parts();
    // Part_2 ends 0.24 off in x and 0.32 in y (dt = 0.4), 0.1 rad off in rz (dr = 0.1).
    std::string text;
    for (const auto& id : a.order) {
        auto traj = a.parts[a.part_index(id)].trajectory;
        if (id == "Part_2") {
            traj.back()[0] += 0.24;
            traj.back()[1] += 0.32;
            traj.back()[5] += 0.1;
        }
        text += format_plain_block(id, traj);
    }
    const RolloutScore s = score_plain(a, text);
    const PartScore& p2 = s.parts[1];
    ASSERT_EQ(p2.id, "Part_2");
    EXPECT_NEAR(p2.dt, 0.4, 1e-12);
    EXPECT_NEAR(p2.dr, 0.1, 1e-12);
    EXPECT_NEAR(p2.R_t, std::exp(-0.8), 1e-12);
    EXPECT_NEAR(p2.R_r, std::exp(-0.1 / (M_PI / 18)), 1e-12);
    const double rs = (1.0 + 1.0 + 0.5 * (p2.R_t + p2.R_r)) / 3.0;
    EXPECT_NEAR(s.spatial, rs, 1e-12);
    EXPECT_NEAR(s.reward, 0.5 * rs + 0.4 + 0.1, 1e-12);
    EXPECT_TRUE(s.passed);  // dt = 0.4 <= 0.5 and dr = 0.1 <= pi/18
}

TEST(Rewards, PassedNeedsEveryPartWithinTolerance) {
    Assembly a = fixtures::three_movable_parts();
    std::string text;
    for (const auto& id : a.order) {
        auto traj = a.parts[a.part_index(id)].trajectory;
        if (id == "Part_0") traj.back()[3] += M_PI / 18 + 1e-9;
        text += format_plain_block(id, traj);
    }
    EXPECT_FALSE(score_plain(a, text).passed);
}

TEST(Rewards, RotationErrorWrapsAndGeodesicOption) {
    Assembly a = fixtures::three_movable_parts();
    std::string text;
    for (const auto& id : a.order) {
        auto traj = a.parts[a.part_index(id)].trajectory;
        if (id == "Part_3") traj.back()[5] += 2 * M_PI;  // a full turn: same orientation
        text += format_plain_block(id, traj);
    }
    RolloutScore s = score_plain(a, text);
    EXPECT_NEAR(s.parts[2].dr, 0.0, 1e-12);
    RewardConfig geo;
    geo.rotation = RotationMetric::Geodesic;
    s = score_plain(a, text, geo);
    EXPECT_NEAR(s.parts[2].dr, 0.0, 1e-7);
}

TEST(Rewards, MissingPartStaysAtInitialPoseAndFailsItsTurn) {
    const Assembly a = fixtures::three_movable_parts();
    const RolloutScore s = score_plain(a, plain_gt(a, "Part_2"));
    const PartScore& p2 = s.parts[1];
    EXPECT_FALSE(p2.executed);
    // initial (-1,-10,0) vs final (0,-3,0): dt = sqrt(1 + 49)
    EXPECT_NEAR(p2.dt, std::sqrt(50.0), 1e-12);
    EXPECT_NEAR(s.collision_free, 2.0 / 3.0, 1e-15);
    EXPECT_DOUBLE_EQ(s.format, 0.0);  // plain: not exactly N-1 blocks
    EXPECT_FALSE(s.passed);
}

TEST(Rewards, WeightsAreConfigurable) {
    const Assembly a = fixtures::three_movable_parts();
    RewardConfig c;
    c.w_spatial = 1.0;
    c.w_collision = 0.0;
    c.w_format = 0.0;
    const RolloutScore s = score_plain(a, plain_gt(a, "Part_2"), c);
    EXPECT_NEAR(s.reward, s.spatial, 1e-15);
}

TEST(Advantages, KnownGroupUnbiasedAndPopulation) {
    RewardConfig c;
    // mean 2.5; unbiased std sqrt(5/3) = 1.2909944487358056; population sqrt(1.25) = 1.118033988749895
    auto a = group_advantages({1, 2, 3, 4}, c);
    EXPECT_NEAR(a[0], -1.5 / (1.2909944487358056 + 1e-6), 1e-12);
    EXPECT_NEAR(a[3], 1.5 / (1.2909944487358056 + 1e-6), 1e-12);
    EXPECT_NEAR(a[1], -0.5 / (1.2909944487358056 + 1e-6), 1e-12);
    c.std_convention = StdConvention::Population;
    a = group_advantages({1, 2, 3, 4}, c);
    EXPECT_NEAR(a[0], -1.5 / (1.118033988749895 + 1e-6), 1e-12);
}

TEST(Advantages, SingletonAndConstantGroupsGetZero) {
    RewardConfig c;
    EXPECT_EQ(group_advantages({0.7}, c), std::vector<double>{0.0});
    for (double v : group_advantages({0.3, 0.3, 0.3}, c)) EXPECT_DOUBLE_EQ(v, 0.0);
    // advantage_eps = 0 is a valid config (the bare std); a constant group must not give 0 / 0.
    c.advantage_eps = 0.0;
    for (double v : group_advantages({1.0, 1.0, 1.0, 1.0}, c)) EXPECT_EQ(v, 0.0);
    const auto a = group_advantages({1, 3}, c);  // unbiased std sqrt(2)
    EXPECT_NEAR(a[0], -1.0 / std::sqrt(2.0), 1e-15);
    EXPECT_NEAR(a[1], 1.0 / std::sqrt(2.0), 1e-15);
}

TEST(Advantages, BatchGroupsByKeyAndSkipsBadLines) {
    RewardConfig c;
    const std::vector<std::string> groups{"a", "b", "a", "a", "b"};
    const std::vector<double> rewards{1, 5, 2, 100, 7};
    const std::vector<char> valid{1, 1, 1, 0, 1};  // the 100 is a bad line
    const auto adv = batch_advantages(groups, rewards, valid, c);
    const double sd = std::sqrt(0.5);  // {1,2}: ddof=1 std = sqrt(0.5); {5,7}: sqrt(2)
    EXPECT_NEAR(adv[0], -0.5 / (sd + 1e-6), 1e-12);
    EXPECT_NEAR(adv[2], 0.5 / (sd + 1e-6), 1e-12);
    EXPECT_DOUBLE_EQ(adv[3], 0.0);
    EXPECT_NEAR(adv[1], -1.0 / (std::sqrt(2.0) + 1e-6), 1e-12);
}

TEST(Advantages, PassAtKFilter) {
    EXPECT_FALSE(passk_keep(0, 8));
    EXPECT_TRUE(passk_keep(1, 8));
    EXPECT_TRUE(passk_keep(7, 8));
    EXPECT_FALSE(passk_keep(8, 8));
    EXPECT_FALSE(passk_keep(1, 1));
}

TEST(RewardConfig, ParsesKeysAndRejectsUnknownOnes) {
    const RewardConfig c = parse_reward_config(R"({"w_spatial": 0.7, "tau_t": 0.25, "std": "population",
        "rotation": "geodesic"})", "cfg.json");
    EXPECT_DOUBLE_EQ(c.w_spatial, 0.7);
    EXPECT_DOUBLE_EQ(c.tau_t, 0.25);
    EXPECT_EQ(c.std_convention, StdConvention::Population);
    EXPECT_EQ(c.rotation, RotationMetric::Geodesic);
    EXPECT_DOUBLE_EQ(c.w_collision, 0.4);  // untouched default
    try {
        parse_reward_config(R"({"w_spatail": 1})", "cfg.json");
        FAIL() << "unknown key accepted";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("cfg.json: w_spatail: unknown key"), std::string::npos) << e.what();
    }
    EXPECT_THROW(parse_reward_config(R"({"tau_r": 0})", "c"), std::exception);
    EXPECT_THROW(parse_reward_config(R"({"std": "ddof2"})", "c"), std::exception);
    // A number beyond double's range is nlohmann's out_of_range, not a parse_error: it too
    // must be a DataError naming the file (fuzz_config_texts found it escaping).
    try {
        parse_reward_config(R"({"w_spatial": 1e400})", "cfg.json");
        FAIL() << "an overflowing number accepted";
    } catch (const DataError& e) {
        EXPECT_EQ(e.file(), "cfg.json");
        EXPECT_NE(std::string(e.what()).find("invalid JSON"), std::string::npos) << e.what();
    }
}

TEST(RewardConfig, ShippedConfigEqualsBuiltInDefaults) {
    const RewardConfig file = load_reward_config(std::string(CADMATE_SOURCE_DIR) + "/configs/reward.json");
    const RewardConfig def;
    EXPECT_DOUBLE_EQ(file.w_spatial, def.w_spatial);
    EXPECT_DOUBLE_EQ(file.w_collision, def.w_collision);
    EXPECT_DOUBLE_EQ(file.w_format, def.w_format);
    EXPECT_DOUBLE_EQ(file.tau_t, def.tau_t);
    EXPECT_DOUBLE_EQ(file.tau_r, def.tau_r);
    EXPECT_DOUBLE_EQ(file.pass_dr, def.pass_dr);
}
