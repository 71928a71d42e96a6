// The Qwen chat format (ChatML): <|im_start|>role\ncontent<|im_end|>\n per turn, and
// "<|im_start|>assistant\n" as the generation prompt. Qwen3's template adds an empty think
// block to the generation prompt when thinking is switched off.
#pragma once

#include <string>
#include <vector>

namespace cadmate::model {

struct ChatMessage {
    std::string role;  // system | user | assistant
    std::string content;
};

std::string render_chat(const std::vector<ChatMessage>& messages, bool add_generation_prompt,
                        bool enable_thinking = true);

}  // namespace cadmate::model
