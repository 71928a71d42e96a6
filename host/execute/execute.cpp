#include "execute/execute.hpp"

#include <fmt/format.h>

namespace cadmate {
namespace {

std::string where(ResponseMode mode, size_t i) {
    return fmt::format("{} {}", mode == ResponseMode::Cot ? "turn" : "block", i + 1);
}

}  // namespace

Execution execute_rollout(const Assembly& assembly, const ParsedResponse& response) {
    const size_t n = assembly.parts.size();
    const int base = assembly.base_index();
    Execution ex;
    ex.final_poses.resize(n);
    ex.move_of_part.assign(n, -1);
    for (size_t i = 0; i < n; ++i) ex.final_poses[i] = assembly.parts[i].initial_pose;
    std::vector<char> placed(n, 0);
    if (base >= 0) placed[base] = 1;

    for (const auto& e : response.errors)
        ex.errors.push_back(fmt::format("response: {}: {}", error_kind_name(e.kind), e.message));

    ex.turns = response.turns.size();
    for (size_t ti = 0; ti < response.turns.size(); ++ti) {
        const ParsedTurn& turn = response.turns[ti];
        for (const auto& e : turn.errors)
            ex.errors.push_back(
                fmt::format("{}: {}: {}", where(response.mode, ti), error_kind_name(e.kind), e.message));
        if (!turn.has_selection) continue;

        // Semantic checks of SPEC 4: these selections are format errors and move nothing.
        const int p = assembly.part_index(turn.part_id);
        std::string semantic;
        if (p < 0) {
            semantic = fmt::format("unknown_part: {} is not a part of {}", turn.part_id, assembly.id);
        } else if (p == base) {
            semantic = fmt::format("base_selected: {} is the base and never moves", turn.part_id);
        } else if (ex.move_of_part[p] >= 0) {
            semantic = fmt::format("duplicate_selection: {} was already selected in {}", turn.part_id,
                                   where(response.mode, ex.moves[ex.move_of_part[p]].turn));
        }
        if (!semantic.empty()) {
            ex.errors.push_back(fmt::format("{}: {}", where(response.mode, ti), semantic));
            continue;
        }
        if (turn.well_formed) ++ex.valid_turns;

        ExecutedMove mv;
        mv.part = p;
        mv.turn = ti;
        mv.start = ex.final_poses[p];
        mv.actions = turn.actions;
        mv.world = ex.final_poses;
        mv.placed = placed;
        Pose pose = mv.start;
        for (const Action& a : mv.actions) pose = add(pose, a);
        ex.final_poses[p] = pose;
        ex.move_of_part[p] = static_cast<int>(ex.moves.size());
        ex.moves.push_back(std::move(mv));
        placed[p] = 1;
    }

    // R_f (SPEC 6).
    const size_t expected = assembly.movable_count();
    if (response.mode == ResponseMode::Cot) {
        const size_t denom = std::max(expected, ex.turns);
        ex.format_reward = denom == 0 ? 1.0 : double(ex.valid_turns) / double(denom);
    } else {
        const bool exact = response.errors.empty() && ex.turns == expected &&
                           ex.valid_turns == expected && ex.moves.size() == expected;
        ex.format_reward = exact ? 1.0 : 0.0;
    }
    return ex;
}

}  // namespace cadmate
