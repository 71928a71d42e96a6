// A batch of moves to sweep, flattened for the GPU (and its CPU twin): each move's moving
// part, the parts it is checked against with their fixed transforms, its actions, and the
// dense schedule of checked poses that pose integration produces (SPEC 5).
#pragma once

#include "sweep/hd/hd_pose.hpp"

namespace cadmate::hd {

struct MoveDesc {
    uint32_t moving_geom;                // index into the geometry table
    uint32_t first_other, num_others;    // into the OtherDesc array
    uint32_t first_action, num_actions;  // into the action array (6 doubles each)
    uint32_t first_pose, num_poses;      // into the pose array (filled by integration)
    double radius;                       // the moving part's bounding radius
    double start[6];                     // the moving part's pose when the move starts
};

struct OtherDesc {
    uint32_t geom;  // index into the geometry table
    uint32_t part;  // index of the part in its assembly (for the contact report)
    Rigid T;        // its fixed transform during the move
};

struct PoseDesc {
    double pose[6];  // the moving part's pose
    double s;        // along its action
    double step;     // the action's per-step displacement bound (PairTolerance::step)
    double cum;      // displacement bound accumulated from the move's first pose
    uint32_t move, action, local;  // local: index among the move's poses
};

// Number of dense poses of a move: the first action's n + 1 (its start pose included), n for
// each further action (its start is the previous one's end).
CADMATE_HD uint32_t move_pose_count(const MoveDesc& m, const double* actions, double step) {
    double count = 0;
    for (uint32_t a = 0; a < m.num_actions; ++a) {
        const double* act = actions + 6 * size_t(m.first_action + a);
        const double n = action_steps(action_displacement_bound(act, m.radius), step);
        count += a == 0 ? n + 1 : n;
    }
    return count > 4294967295.0 ? UINT32_MAX : uint32_t(count);
}

// Writes the move's poses to out[m.first_pose ...], in sweep order, exactly as the CPU sweep
// visits them (same start accumulation, s = k / n, same per-step bound).
CADMATE_HD void integrate_move(const MoveDesc& m, uint32_t move_index, const double* actions, double step,
                               PoseDesc* out) {
    double start[6];
    for (int i = 0; i < 6; ++i) start[i] = m.start[i];
    uint32_t local = 0;
    double cum = 0;
    for (uint32_t a = 0; a < m.num_actions; ++a) {
        const double* act = actions + 6 * size_t(m.first_action + a);
        const double bound = action_displacement_bound(act, m.radius);
        const double n = action_steps(bound, step);
        const double per_step = bound / n;
        for (double k = a == 0 ? 0 : 1; k <= n; k += 1) {
            PoseDesc& p = out[m.first_pose + local];
            if (k > 0) cum += per_step;
            p.s = k / n;
            lerp_pose(start, act, p.s, p.pose);
            p.step = per_step;
            p.cum = cum;
            p.move = move_index;
            p.action = a;
            p.local = local++;
        }
        for (int i = 0; i < 6; ++i) start[i] = start[i] + act[i];
    }
}

}  // namespace cadmate::hd
