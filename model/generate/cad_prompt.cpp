#include "model/generate/cad_prompt.hpp"

#include <fmt/format.h>

namespace cadmate::model {

namespace {

// Fig. 13 of the paper, verbatim apart from the image placeholders (a text model gets none).
const char* kSystem =
    "You are a CAD assembly assistant. For the given parts, generate operation instructions to move and "
    "assemble ALL parts. Each part must be represented by exactly ONE trajectory, and each trajectory can "
    "contain multiple actions (separated by commas). Use as few actions as possible for each trajectory, and "
    "ensure that during movement, collisions or mesh penetrations are avoided as much as possible.\n\n"
    "Inputs:\n\n"
    "1. Complete assembly design (Reference Image)\n"
    "2. Multi-view images of each part with its object ID (<|Part_ID|>)\n"
    "3. 6-DoF pose of each part ([x, y, z, rx, ry, rz])\n"
    "4. One part is fixed as the base; all others are assembled onto it.\n\n"
    "Task: Output exactly one trajectory per part to assemble. Each output must include the <|Part_ID|> of "
    "the operated part and its action sequence.\n\n"
    "CRITICAL - OUTPUT REQUIREMENTS:\n\n"
    "- ONLY output trajectory blocks in the exact format shown in examples\n"
    "- DO NOT include ANY reasoning, analysis, explanatory text, or thinking process\n"
    "- DO NOT add comments, descriptions, or additional information\n"
    "- Start your response directly with <trajectory> tags\n"
    "- Follow the exact output format from the examples below\n"
    "- The number of <trajectory> blocks MUST be exactly equal to the number of moveable parts\n\n"
    "Motion Planning Guidelines:\n\n"
    "- Move ALL parts except the fixed part; each part must have only one trajectory\n"
    "- Each trajectory can contain multiple actions (separated by commas), Use the fewest possible action "
    "steps for each trajectory\n"
    "- Plan trajectories that avoid collision with existing parts (both fixed and already assembled parts)\n"
    "- Each action vector contains six floating-point values: [\u0394x , \u0394y , \u0394z , \u0394r_x , "
    "\u0394r_y , \u0394r_z]\n"
    "- \u0394x , \u0394y , \u0394z : relative translation toward final assembled pose (in units)\n"
    "- \u0394r_x , \u0394r_y , \u0394r_z : relative rotation parameters (in radians)\n\n"
    "Few-shot Examples: INPUT:\n\n"
    "Object initial 6-DoF pose:\n\n"
    "Fixed object: <|Part_1|> [-0.01, -2.35, -0.24, 0.00, 0.00, 0.00]\n\n"
    "Moveable object:\n\n"
    "<|Part_0|> [2.62, 0.05, 9.43, 0.00, 0.00, 0.00]\n\n"
    "<|Part_2|> [-1.23, -10.33, 0.17, 0.00, 0.00, 0.00]\n\n"
    "<|Part_3|> [-2.79, 5.99, -0.01, 0.00, 0.00, 0.00]\n\n"
    "OUTPUT:\n\n"
    "<trajectory>Select <|Part_3|> to assemble, <|begin_of_action|>[0.7, -1.33, -0.02, 0.00, 0.00, 0.00], "
    "[0.00, -5.05, 0.00, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n\n"
    "<trajectory>Select <|Part_2|> to assemble, <|begin_of_action|>[1.25, 4.84, -0.16, 0.00, 0.00, 0.00], "
    "[0.00, 6.06, 0.00, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n\n"
    "<trajectory>Select <|Part_0|> to assemble, <|begin_of_action|>[-0.51, -0.46, -1.88, 0.00, 0.00, 0.00], "
    "[0.00, 0.00, -7.57, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n\n"
    "Please refer to the EXAMPLE above. For the following INPUT, output ONLY the trajectories for the given "
    "input, following the exact format and not providing any explanation or extra text.\n\n"
    "Output Format (STRICT):\n\n"
    "- One <trajectory>...</trajectory> block per part to assemble\n"
    "- Inside each trajectory: 'Select <|Part_ID|> to assemble, <|begin_of_action|>...<|end_of_action|>'\n"
    "- Multiple trajectories separated by \\n\n"
    "- NO additional text outside this format";

}  // namespace

std::string format_pose(const std::array<double, 6>& p) {
    return fmt::format("[{:.2f}, {:.2f}, {:.2f}, {:.2f}, {:.2f}, {:.2f}]", p[0], p[1], p[2], p[3], p[4], p[5]);
}

std::vector<ChatMessage> fig13_messages(const PromptPart& fixed, const std::vector<PromptPart>& movable) {
    std::string user = "INPUT:\n\nObject initial 6-DoF pose:\n\nFixed object: <|" + fixed.id + "|> " +
                       format_pose(fixed.pose) + "\n\nMoveable object:\n\n";
    for (std::size_t i = 0; i < movable.size(); ++i)
        user += (i ? "\n\n" : "") + std::string("<|") + movable[i].id + "|> " + format_pose(movable[i].pose);
    user += "\n\nOUTPUT:";
    return {{"system", kSystem}, {"user", user}};
}

}  // namespace cadmate::model
