#include "score/rewards.hpp"

#include <cmath>

namespace cadmate {

double spatial_translation_reward(double dt, const RewardConfig& c) { return std::exp(-dt / c.tau_t); }
double spatial_rotation_reward(double dr, const RewardConfig& c) { return std::exp(-dr / c.tau_r); }

double rotation_error(const Pose& pred, const Pose& gt, const RewardConfig& c) {
    return c.rotation == RotationMetric::Geodesic ? geodesic_angle(pred, gt) : euler_wrapped_distance(pred, gt);
}

RolloutScore score_rollout(const Assembly& assembly, const Execution& ex, const RewardConfig& c,
                           const std::vector<TurnCollision>* collisions) {
    RolloutScore out;
    const int base = assembly.base_index();
    double sum_spatial = 0, sum_free = 0;
    bool passed = true;
    for (size_t i = 0; i < assembly.parts.size(); ++i) {
        if (static_cast<int>(i) == base) continue;
        PartScore ps;
        ps.id = assembly.parts[i].id;
        const Pose& pred = ex.final_poses[i];
        const Pose& gt = assembly.parts[i].final_pose;
        ps.dt = translation_distance(pred, gt);
        ps.dr = rotation_error(pred, gt, c);
        ps.R_t = spatial_translation_reward(ps.dt, c);
        ps.R_r = spatial_rotation_reward(ps.dr, c);
        ps.executed = ex.move_of_part[i] >= 0;
        if (ps.executed && collisions) {
            const TurnCollision& tc = (*collisions)[ex.move_of_part[i]];
            ps.collided = tc.collided;
            ps.contact = tc.contact;
        }
        sum_spatial += 0.5 * (ps.R_t + ps.R_r);
        sum_free += ps.collision_free() ? 1.0 : 0.0;
        // NaN-safe: a non-finite distance never passes.
        if (!(ps.dt <= c.pass_dt && ps.dr <= c.pass_dr)) passed = false;
        out.parts.push_back(std::move(ps));
    }
    const double m = static_cast<double>(out.parts.size());
    // An assembly with no movable part has nothing to get wrong: every mean is 1.
    out.spatial = m > 0 ? sum_spatial / m : 1.0;
    out.collision_free = m > 0 ? sum_free / m : 1.0;
    out.format = ex.format_reward;
    out.passed = passed;
    out.reward = c.w_spatial * out.spatial + c.w_collision * out.collision_free + c.w_format * out.format;
    return out;
}

}  // namespace cadmate
