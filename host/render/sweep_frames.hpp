// The animation of a rollout: the poses SPEC 5's dense sweep checks along every executed
// move (no point moves more than `step` between consecutive poses, end poses included:
// the schedule of host/sweep/sweep.cpp), and one frame per `every` of them, plus each
// move's end pose and the pose of each reported contact.
#pragma once

#include <optional>
#include <vector>

#include "data/assembly.hpp"
#include "execute/execute.hpp"
#include "score/rewards.hpp"

namespace cadmate {

struct SweepFrame {
    size_t move = 0;              // index into Execution::moves
    size_t action = 0;            // action within the move
    double s = 0;                 // parameter along that action
    size_t pose_index = 0;        // position on the rollout's dense schedule (all moves)
    std::vector<Pose> world;      // every part's pose in this frame
    bool contact = false;         // the first colliding pose of this move's sweep
};

// Poses of every part after move m (the moving part at its end pose).
std::vector<Pose> state_after_move(const Execution& ex, size_t m);

// `radius[i]`: part i's bounding radius (max |v| about its local origin), as the sweep uses.
// `contacts`, when given, has one entry per move. `every` >= 1.
std::vector<SweepFrame> sweep_frames(const Execution& ex, const std::vector<double>& radius, double step, size_t every,
                                     const std::vector<TurnCollision>* contacts, size_t* dense_poses = nullptr);

}  // namespace cadmate
