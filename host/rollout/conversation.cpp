#include "rollout/conversation.hpp"

#include "parse/action_parser.hpp"

namespace cadmate::rollout {

Conversation::Conversation(const Assembly& assembly, int sample, int max_turns)
    : a_(&assembly), sample_(sample), max_turns_(max_turns), ex_(execute_rollout(assembly, parse_cot({}))) {}

std::vector<std::string> Conversation::turn_texts() const {
    std::vector<std::string> out;
    for (const TurnRecord& t : turns_) out.push_back(t.text);
    return out;
}

bool Conversation::add_turn(TurnRecord turn) {
    turns_.push_back(std::move(turn));
    const size_t moves_before = ex_.moves.size();
    // Re-executing the whole prefix keeps one definition of a turn's effect: the scorer's.
    ex_ = execute_rollout(*a_, parse_cot(turn_texts()));
    turns_.back().moved = ex_.moves.size() > moves_before;
    return turns_.back().moved;
}

bool Conversation::placed(size_t part) const {
    return int(part) == a_->base_index() || ex_.move_of_part[part] >= 0;
}

bool Conversation::all_placed() const { return ex_.moves.size() == a_->movable_count(); }

bool Conversation::done() const { return all_placed() || turns_.size() >= size_t(max_turns_); }

}  // namespace cadmate::rollout
