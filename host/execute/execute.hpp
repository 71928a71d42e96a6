// Executing a parsed rollout (SPEC 4): selections in order, each trajectory applied from
// the part's current pose, the placed set tracked for the collision sweep.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "parse/action_parser.hpp"

namespace cadmate {

// One executed selection: the part moves from `start` through `actions`.
struct ExecutedMove {
    int part = -1;            // index into Assembly::parts
    size_t turn = 0;          // index of the turn (cot) or block (plain) it came from
    Pose start{};
    std::vector<Action> actions;
    std::vector<Pose> world;  // every part's pose when this move starts
    std::vector<char> placed; // 1 for the base and parts whose move finished before this one
};

struct Execution {
    std::vector<Pose> final_poses;   // per part, after all moves
    std::vector<int> move_of_part;   // per part: index into `moves`, -1 if never selected
    std::vector<ExecutedMove> moves; // in execution order
    size_t turns = 0;                // turns (cot) or blocks (plain) in the response
    size_t valid_turns = 0;          // turns matching the grammar and naming a fresh movable part
    double format_reward = 0.0;      // R_f of SPEC 6
    std::vector<std::string> errors; // "turn 2: bad_number: ..." (format errors, in order)
};

Execution execute_rollout(const Assembly& assembly, const ParsedResponse& response);

}  // namespace cadmate
