// The paper's multi-turn (cot) conversation (Fig. 11), the counterpart of cad_prompt's
// one-shot Fig. 13 prompt: a system message, a first user message with the fixed base and
// the movable parts' initial poses, and after every assistant turn a user message with the
// updated state and the instruction to select the next object. Text mode gives the state
// as poses; vision mode as the images (reference, the three standard views) the paper
// gives. docs/rollout.md shows every message.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "model/generate/cad_prompt.hpp"
#include "model/generate/message.hpp"

namespace cadmate::model {

// The three standard views (SPEC 8: azimuth 45, 135, 315 degrees) of one state.
using StateImages = std::array<std::shared_ptr<const RgbImage>, 3>;

// The paper does not print its system message; this one is Fig. 13's adapted to one
// object per turn and the cot tags. `images`: it lists the image inputs too.
std::string cot_system_message(bool images);

// Turn 1. `reference` and `initial` (vision mode) put Fig. 11's images first: the
// reference image of the assembled design, then the views of the initial state.
Segments cot_first_user(const PromptPart& fixed, const std::vector<PromptPart>& movable,
                        const std::shared_ptr<const RgbImage>& reference = nullptr,
                        const StateImages* initial = nullptr);

// Turn t+1. Text mode (`views` null): every part's current pose, fixed / assembled /
// not yet assembled; vision mode: the three views of the current state instead.
struct CotState {
    PromptPart fixed;
    std::vector<PromptPart> assembled;  // placed in an earlier turn, at their current poses
    std::vector<PromptPart> remaining;  // never placed: at their initial poses
};
Segments cot_next_user(const CotState& state, const StateImages* views = nullptr);

// ChatML framing as render_chat writes it: the first input is system + user + generation
// prompt (for text segments exactly render_chat({system, user}, true, think)).
Segments cot_first_input(const std::string& system, const Segments& user, bool think);
// A later input, fed after the assistant turn's own ids: the <|im_end|> that closes the
// turn (unless the model emitted it), the user message, the generation prompt.
Segments cot_next_input(const Segments& user, bool close_assistant, bool think);

}  // namespace cadmate::model
