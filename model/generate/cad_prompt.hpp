// The paper's plain-mode prompt (Fig. 13: system message, instructions, one few-shot
// example) with an assembly's initial poses as text. Images are the vision issue's: this
// text-only prompt leaves out the <image> placeholders.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "model/tokenizer/chat_template.hpp"

namespace cadmate::model {

struct PromptPart {
    std::string id;  // "Part_3"
    std::array<double, 6> pose{};
};

// Poses print as in Fig. 13: two decimals, "[2.62, 0.05, 9.43, 0.00, 0.00, 0.00]".
std::string format_pose(const std::array<double, 6>& p);
std::vector<ChatMessage> fig13_messages(const PromptPart& fixed, const std::vector<PromptPart>& movable);

}  // namespace cadmate::model
