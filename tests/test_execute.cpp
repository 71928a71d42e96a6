// Execution semantics of SPEC 4 and R_f of SPEC 6.
#include <gtest/gtest.h>

#include "execute/execute.hpp"
#include "parse/action_format.hpp"
#include "test_fixtures.hpp"

using namespace cadmate;

namespace {

const Assembly kA = fixtures::three_movable_parts();

std::string block(const std::string& id) { return format_plain_block(id, kA.parts[kA.part_index(id)].trajectory); }
std::string turn(const std::string& id) {
    return format_cot_turn(id, kA.parts[kA.part_index(id)].trajectory, "d", "c");
}
bool has_error(const Execution& ex, const std::string& needle) {
    for (const auto& e : ex.errors)
        if (e.find(needle) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST(Execute, MovesComposeFromTheCurrentPose) {
    const Execution ex = execute_rollout(kA, parse_plain(block("Part_3") + block("Part_0") + block("Part_2")));
    for (size_t i = 0; i < kA.parts.size(); ++i)
        for (int k = 0; k < 6; ++k) EXPECT_NEAR(ex.final_poses[i][k], kA.parts[i].final_pose[k], 1e-12);
    ASSERT_EQ(ex.moves.size(), 3u);
    // Placed set at the second move: the base and Part_3 (finished first), not Part_0 itself or Part_2.
    const ExecutedMove& m = ex.moves[1];
    EXPECT_EQ(kA.parts[m.part].id, "Part_0");
    EXPECT_EQ(m.placed, (std::vector<char>{0, 1, 0, 1}));
    // The world snapshot holds Part_3 at its final pose and Part_2 at its initial pose.
    EXPECT_NEAR(m.world[3][1], kA.parts[3].final_pose[1], 1e-12);
    EXPECT_EQ(m.world[2], kA.parts[2].initial_pose);
    EXPECT_DOUBLE_EQ(ex.format_reward, 1.0);  // any order is fine for R_f
}

TEST(Execute, DuplicateBaseAndUnknownSelectionsMoveNothing) {
    const std::string text = block("Part_3") + format_plain_block("Part_3", {{100, 0, 0, 0, 0, 0}}) +
                             format_plain_block("Part_1", {{0, 0, 5, 0, 0, 0}}) +
                             format_plain_block("Part_9", {{0, 0, 5, 0, 0, 0}});
    const Execution ex = execute_rollout(kA, parse_plain(text));
    EXPECT_EQ(ex.moves.size(), 1u);
    EXPECT_NEAR(ex.final_poses[3][0], kA.parts[3].final_pose[0], 1e-12);  // the duplicate did not move it
    EXPECT_EQ(ex.final_poses[1], kA.parts[1].initial_pose);                // the base never moves
    EXPECT_TRUE(has_error(ex, "block 2: duplicate_selection"));
    EXPECT_TRUE(has_error(ex, "block 3: base_selected"));
    EXPECT_TRUE(has_error(ex, "block 4: unknown_part"));
    EXPECT_DOUBLE_EQ(ex.format_reward, 0.0);
}

TEST(Execute, BadNumberTurnMovesNothingButMissingDescriptionStillExecutes) {
    std::string bad = turn("Part_2");
    bad.replace(bad.find('['), 1, "[1.2.3, ");
    const std::string no_description = format_selection("Part_0", kA.parts[0].trajectory);
    const Execution ex = execute_rollout(kA, parse_cot({turn("Part_3"), bad, no_description}));
    EXPECT_EQ(ex.move_of_part[2], -1);
    EXPECT_EQ(ex.final_poses[2], kA.parts[2].initial_pose);
    EXPECT_GE(ex.move_of_part[0], 0);
    EXPECT_NEAR(ex.final_poses[0][2], kA.parts[0].final_pose[2], 1e-12);
    // R_f (cot): valid turns / max(N-1, turns) = 1 / 3 (only turn 1 matches the grammar).
    EXPECT_EQ(ex.valid_turns, 1u);
    EXPECT_NEAR(ex.format_reward, 1.0 / 3.0, 1e-15);
}

TEST(Execute, CotExtraTurnsCountAgainstFormat) {
    const Execution ex = execute_rollout(
        kA, parse_cot({turn("Part_3"), turn("Part_2"), turn("Part_0"), format_cot_turn("Part_1", {{0, 0, 1, 0, 0, 0}}, "d", "c")}));
    EXPECT_EQ(ex.valid_turns, 3u);
    EXPECT_NEAR(ex.format_reward, 3.0 / 4.0, 1e-15);
}

TEST(Execute, CotFewerTurnsThanParts) {
    const Execution ex = execute_rollout(kA, parse_cot({turn("Part_3")}));
    EXPECT_NEAR(ex.format_reward, 1.0 / 3.0, 1e-15);
    EXPECT_EQ(ex.moves.size(), 1u);
}

TEST(Execute, PlainStrayTextKeepsBlocksButZeroesFormat) {
    const Execution ex = execute_rollout(kA, parse_plain("Here you go: " + block("Part_3") + block("Part_2") + block("Part_0")));
    EXPECT_EQ(ex.moves.size(), 3u);
    EXPECT_DOUBLE_EQ(ex.format_reward, 0.0);
    EXPECT_TRUE(has_error(ex, "response: unexpected_text"));
}

TEST(Execute, PlainMissingOrExtraBlocksZeroFormat) {
    EXPECT_DOUBLE_EQ(execute_rollout(kA, parse_plain(block("Part_3") + block("Part_2"))).format_reward, 0.0);
    EXPECT_DOUBLE_EQ(execute_rollout(kA, parse_plain(block("Part_3") + block("Part_2") + block("Part_0") + block("Part_0")))
                         .format_reward,
                     0.0);
}
