// Rewards of SPEC 6: per-part spatial terms, R_s, R_p, R_f, R, `passed`.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "execute/execute.hpp"
#include "score/reward_config.hpp"

namespace cadmate {

// First collision of a turn's sweep (SPEC 5, 9).
struct Contact {
    size_t action = 0;   // index of the action within the turn's trajectory
    double s = 0.0;      // parameter along that action, in [0, 1]
    std::string with;    // id of the other part
    double depth = 0.0;  // estimated max(P, D) at that pose
};

// Result of sweeping one executed move; `collided == false` means every checked pose is clear.
struct TurnCollision {
    bool collided = false;
    std::optional<Contact> contact;
};

struct PartScore {
    std::string id;
    double dt = 0, dr = 0, R_t = 0, R_r = 0;
    bool executed = false;   // selected by a parsable, valid selection
    bool collided = false;   // a checked pose of its sweep collided
    std::optional<Contact> contact;
    // SPEC 6 collision-free flag: executed and not collided (never-selected parts fail).
    bool collision_free() const { return executed && !collided; }
};

struct RolloutScore {
    double reward = 0, spatial = 0, collision_free = 0, format = 0;
    bool passed = false;
    std::vector<PartScore> parts;  // movable parts, in the assembly's part order
};

double spatial_translation_reward(double dt, const RewardConfig& c);  // exp(-dt / tau_t)
double spatial_rotation_reward(double dr, const RewardConfig& c);     // exp(-dr / tau_r)
// dr of SPEC 6 under the configured metric.
double rotation_error(const Pose& pred, const Pose& gt, const RewardConfig& c);

// `collisions`: one entry per executed move (Execution::moves), or nullptr when collision
// checking is off (then every executed part counts as collision-free and the output must
// say "collisions": "off").
RolloutScore score_rollout(const Assembly& assembly, const Execution& execution, const RewardConfig& config,
                           const std::vector<TurnCollision>* collisions);

}  // namespace cadmate
