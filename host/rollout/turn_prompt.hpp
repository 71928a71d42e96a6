// A conversation's next input as segments (model/generate/cot_prompt.hpp): the first one
// from the assembly's initial poses, a later one from the state the turns left. `views`
// (vision mode) supplies the images; null: text mode.
#pragma once

#include "model/generate/cot_prompt.hpp"
#include "rollout/conversation.hpp"
#include "rollout/state_views.hpp"

namespace cadmate::rollout {

// Every part's initial pose, in the assembly's part order (the state turn 1 shows).
std::vector<Pose> initial_poses(const Assembly& a);
// System message, turn-1 user message and generation prompt.
model::Segments first_input(const Assembly& a, StateViews* views, bool think);
// After the conversation's last turn: the state, the instruction, the generation prompt.
model::Segments next_input(const Conversation& c, StateViews* views, bool close_assistant, bool think);
// The parts of the text-mode update: fixed, assembled (current poses), remaining.
model::CotState cot_state(const Conversation& c);

}  // namespace cadmate::rollout
