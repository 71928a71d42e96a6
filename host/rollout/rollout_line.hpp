// A finished conversation as a SPEC 9 rollouts line, which `cadmate reward` scores as it is:
// {"assembly", "group", "rollout", "mode": "cot", "turns": [assistant texts],
//  "token_ids": [[ids] per turn], "logprobs": [[...] per turn], "finish": [per turn]}
// and, when asked, "input_ids": [[ids] per turn]: what was fed before each turn (the
// prompt, then each user message with its ChatML framing), so that input_ids[0] +
// token_ids[0] + input_ids[1] + ... is the conversation's whole token sequence.
#pragma once

#include <nlohmann/json.hpp>

#include "rollout/conversation.hpp"

namespace cadmate::rollout {

nlohmann::ordered_json rollout_line(const Conversation& c, bool with_input_ids);

}  // namespace cadmate::rollout
