#include "model/tokenizer/chat_template.hpp"

#include "model/common/model_error.hpp"

namespace cadmate::model {

std::string render_chat(const std::vector<ChatMessage>& messages, bool add_generation_prompt, bool enable_thinking) {
    std::string out;
    for (const auto& m : messages) {
        if (m.role != "system" && m.role != "user" && m.role != "assistant")
            throw ModelError("chat: unknown role '" + m.role + "' (want system, user or assistant)");
        out += "<|im_start|>" + m.role + "\n" + m.content + "<|im_end|>\n";
    }
    if (add_generation_prompt) {
        out += "<|im_start|>assistant\n";
        if (!enable_thinking) out += "<think>\n\n</think>\n\n";
    }
    return out;
}

}  // namespace cadmate::model
