// Issue 2 acceptance: the GT rollout of every synthetic assembly scores R_s = R_f = 1 and
// passes, in both modes; its trajectories satisfy initial + sum(trajectory) == final.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "score/rewards.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

TEST(SynthGroundTruth, EveryAssemblyScoresOneInBothModes) {
    SynthOptions so;
    so.seed = 11;
    so.count = 200;
    so.segments = 12;
    const auto assemblies = synth_dataset(so);
    ASSERT_EQ(assemblies.size(), 200u);
    for (const Assembly& a : assemblies) {
        ASSERT_TRUE(a.has_order) << a.id;
        for (const Part& p : a.parts) {
            Pose end = p.initial_pose;
            for (const Action& s : p.trajectory) end = add(end, s);
            for (int k = 0; k < 6; ++k) ASSERT_NEAR(end[k], p.final_pose[k], 1e-9) << a.id << " " << p.id;
        }
        for (const ParsedResponse& r : {parse_plain(gt_plain_text(a)), parse_cot(gt_cot_turns(a))}) {
            const Execution ex = execute_rollout(a, r);
            EXPECT_TRUE(ex.errors.empty()) << a.id << ": " << (ex.errors.empty() ? "" : ex.errors.front());
            const RolloutScore s = score_rollout(a, ex, RewardConfig{}, nullptr);
            EXPECT_DOUBLE_EQ(s.format, 1.0) << a.id;
            EXPECT_NEAR(s.spatial, 1.0, 1e-12) << a.id;
            EXPECT_TRUE(s.passed) << a.id;
        }
    }
}

// rollouts_around_gt edits the GT's text and its first and last moves; an assembly with no
// movable part (FurnitureBench's, which come without an order) has none to edit: it gets no
// lines, and the assemblies beside it get theirs (this used to throw out of the whole call).
TEST(SynthGroundTruth, RolloutsAroundGtSkipAssembliesWithoutMovableParts) {
    SynthOptions so;
    so.seed = 5;
    so.count = 1;
    so.min_parts = so.max_parts = 3;
    Assembly movable = synth_assembly(so, 0), still = movable;
    still.id = "no-order";
    still.order.clear();
    still.has_order = false;
    Dataset ds;
    ds.assemblies = {still, movable};
    ds.reindex();
    const std::vector<std::string> lines = rollouts_around_gt(ds, 16, 1);
    ASSERT_EQ(lines.size(), 16u);
    for (const std::string& l : lines) EXPECT_EQ(nlohmann::json::parse(l).at("assembly"), movable.id);
    EXPECT_EQ(nlohmann::json::parse(lines[0]).at("text"), gt_plain_text(movable));
}
