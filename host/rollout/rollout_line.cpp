#include "rollout/rollout_line.hpp"

namespace cadmate::rollout {

nlohmann::ordered_json rollout_line(const Conversation& c, bool with_input_ids) {
    nlohmann::ordered_json turns = nlohmann::ordered_json::array(), ids = nlohmann::ordered_json::array(),
                           logprobs = nlohmann::ordered_json::array(), finish = nlohmann::ordered_json::array(),
                           inputs = nlohmann::ordered_json::array();
    for (const TurnRecord& t : c.turns()) {
        turns.push_back(t.text);
        ids.push_back(t.ids);
        logprobs.push_back(t.logprobs);
        finish.push_back(t.finish);
        inputs.push_back(t.input_ids);
    }
    nlohmann::ordered_json j = {{"assembly", c.assembly().id}, {"group", c.assembly().id}, {"rollout", c.sample()},
                                {"mode", "cot"}, {"turns", turns}, {"token_ids", ids}, {"logprobs", logprobs},
                                {"finish", finish}};
    if (with_input_ids) j["input_ids"] = inputs;
    return j;
}

}  // namespace cadmate::rollout
