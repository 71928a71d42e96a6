// `cadmate rollout`'s loop (issue 11): K multi-turn cot conversations per assembly
// (Fig. 11), all assemblies' conversations advancing together.
//
// Turn 1: each assembly's first input (system, user message with the initial state,
// generation prompt) is encoded and prefilled once, then forked into its K conversations.
// Every turn: all still-active conversations generate one assistant turn in one batched
// decode (model::continue_many); a turn ends at <|end_of_action|>, <|im_end|>, any other
// stop id, or max-new tokens. The engine parses the turn and executes its selection from
// the current state (rollout/conversation.hpp); a conversation is over when every movable
// part is placed or it has max-turns turns. The next user message (the new state) is
// appended to the same sequence: the KV cache is continued, the history never re-fed.
// docs/rollout.md has the message formats, stop rules and seeds.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "model/generate/generate.hpp"
#include "model/generate/message.hpp"
#include "rollout/conversation.hpp"
#include "rollout/state_views.hpp"

namespace cadmate::rollout {

struct TurnProgress {
    int turn = 0;               // 1-based
    size_t active = 0;          // conversations that generated this turn
    size_t conversations = 0;   // all of them
    size_t new_tokens = 0;      // generated this turn
    size_t input_tokens = 0;    // fed before the generation (prompts, user messages)
    double seconds = 0;
};

struct RolloutOptions {
    int samples = 8;
    int max_turns = 0;                // 0: the assembly's movable parts + 2
    model::GenerateOptions generate;  // max_new, sampling; stop ids/strings besides the turn ends
    std::uint64_t seed = 0;
    bool think = false;               // Qwen3 thinking on (no empty think block)
    StateViews* views = nullptr;      // vision mode (images in the user messages); null: text
    std::function<void(const TurnProgress&)> progress;
};

struct RolloutStats {
    size_t conversations = 0, turns = 0, new_tokens = 0, input_tokens = 0;
    double seconds = 0;
    // Where the seconds went (wall time, summed): the model's forwards and decoding; building
    // each input (the state's three views rendered, in vision mode, plus the prompt text);
    // encoding it (tokenizer, image preprocessing and the vision encoder); the engine
    // (parsing and executing each turn).
    double model_s = 0, inputs_s = 0, encode_s = 0, engine_s = 0;
};

// Conversation a * samples + k is sample k of assemblies[a]. The sequences it used are
// released before it returns (also on an exception). Throws ModelError for what the model
// refuses (a token outside its vocab, an image for a text-only encoder).
std::vector<Conversation> run_rollouts(model::CausalLm& lm, model::MessageEncoder& encoder,
                                       const model::BpeTokenizer& tokenizer,
                                       const std::vector<const Assembly*>& assemblies, const RolloutOptions& options,
                                       RolloutStats* stats = nullptr);

// A conversation's random stream, continued over its turns: the stream `cadmate generate`
// gives rollout `sample` of that assembly: (seed xor FNV-1a(assembly id), sample).
model::SampleRng conversation_stream(std::uint64_t seed, const std::string& assembly_id, int sample);

// Turns of an assembly when --max-turns is 0.
int default_max_turns(const Assembly& a);

}  // namespace cadmate::rollout
