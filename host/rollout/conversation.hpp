// One multi-turn rollout (cot, Fig. 11) of one assembly: its assistant turns so far, the
// state they leave the parts in, and when it is over. The state is the reward engine's own:
// after every turn the turns are parsed (parse_cot) and executed (execute_rollout) from the
// initial poses, so what the next prompt shows is exactly what `cadmate reward` will score.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "execute/execute.hpp"

namespace cadmate::rollout {

struct TurnRecord {
    std::string text;              // the assistant message: decoded ids without a final stop token
    std::vector<int> ids;          // generated ids (the stop token included)
    std::vector<float> logprobs;   // one per id
    std::string finish;            // "end_of_action" | "im_end" | "stop_token" | "length"
    std::vector<int> input_ids;    // fed right before this turn's generation (prompt / user message)
    bool moved = false;            // the turn's selection was executed
};

class Conversation {
public:
    // `max_turns` >= 0; the conversation is over when every movable part is placed or it
    // has that many turns.
    Conversation(const Assembly& assembly, int sample, int max_turns);

    const Assembly& assembly() const { return *a_; }
    int sample() const { return sample_; }
    int max_turns() const { return max_turns_; }
    const std::vector<TurnRecord>& turns() const { return turns_; }
    std::vector<std::string> turn_texts() const;

    // Appends the turn and executes it from the current state; returns TurnRecord::moved.
    bool add_turn(TurnRecord turn);
    bool done() const;
    bool all_placed() const;
    bool placed(size_t part) const;  // the base, and every part a turn has moved
    const std::vector<Pose>& poses() const { return ex_.final_poses; }  // every part, now
    const Execution& execution() const { return ex_; }

    int seq = -1;  // the model sequence that held it (released when run_rollouts returns)

private:
    const Assembly* a_;
    int sample_, max_turns_;
    std::vector<TurnRecord> turns_;
    Execution ex_;
};

}  // namespace cadmate::rollout
