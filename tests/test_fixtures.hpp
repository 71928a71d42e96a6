// Small hand-built assemblies for tests that need poses but not geometry.
#pragma once

#include "data/assembly.hpp"

namespace cadmate::fixtures {

// Base Part_1 at the origin; Part_0, Part_2, Part_3 movable with two-action GT trajectories.
inline Assembly three_movable_parts() {
    Assembly a;
    a.id = "hand-4";
    a.base = "Part_1";
    auto part = [](const char* id, Pose init, std::vector<Action> traj) {
        Part p;
        p.id = id;
        p.initial_pose = init;
        p.trajectory = traj;
        p.has_trajectory = true;
        p.final_pose = init;
        for (const auto& s : traj) p.final_pose = add(p.final_pose, s);
        return p;
    };
    a.parts.push_back(part("Part_0", {2.5, 0, 9, 0, 0, 0.5}, {{-0.5, 0, 0, 0, 0, -0.5}, {0, 0, -7, 0, 0, 0}}));
    a.parts.push_back(part("Part_1", {0, 0, 0, 0, 0, 0}, {}));
    a.parts.push_back(part("Part_2", {-1, -10, 0, 0, 0, 0}, {{1, 1, 0, 0, 0, 0}, {0, 6, 0, 0, 0, 0}}));
    a.parts.push_back(part("Part_3", {-3, 6, 0, 0.2, 0, 0}, {{0.5, -1, 0, -0.2, 0, 0}, {0, -5, 0, 0, 0, 0}}));
    a.has_order = true;
    a.order = {"Part_3", "Part_2", "Part_0"};
    return a;
}

}  // namespace cadmate::fixtures
