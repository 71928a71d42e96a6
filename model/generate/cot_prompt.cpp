#include "model/generate/cot_prompt.hpp"

namespace cadmate::model {

namespace {

const char* kIntro =
    "You are a CAD assembly assistant. Assemble the given parts onto the fixed part, ONE part per turn. In each "
    "turn, select exactly one part that is not assembled yet and generate its trajectory: a sequence of relative "
    "actions (separated by commas) that moves it from its current pose to its assembled pose. Use as few actions "
    "as possible for each trajectory, and ensure that during movement, collisions or mesh penetrations with the "
    "fixed part and the already assembled parts are avoided as much as possible.\n\n";

const char* kCoordinates =
    "Coordinates: the world is Z-up and right-handed. A pose [x, y, z, rx, ry, rz] is the position of the part's "
    "bounding-box centre and its rotation as XYZ Euler angles in radians.\n\n";

const char* kFormat =
    "Output format of each turn (STRICT):\n\n"
    "<description>The selected part's shape and features, and the current assembled object.</description>\n"
    "<constraint>Why the part can be assembled with the current sub-assembly: geometric fit, matching features "
    "and alignment.</constraint>\n"
    "Select <|Part_ID|> to assemble, <|begin_of_action|>[\u0394x, \u0394y, \u0394z, \u0394r_x, \u0394r_y, "
    "\u0394r_z], ...<|end_of_action|>\n\n"
    "Rules:\n\n"
    "- Each action vector contains six floating-point values: [\u0394x , \u0394y , \u0394z , \u0394r_x , "
    "\u0394r_y , \u0394r_z]\n"
    "- \u0394x , \u0394y , \u0394z : relative translation toward final assembled pose (in units)\n"
    "- \u0394r_x , \u0394r_y , \u0394r_z : relative rotation parameters (in radians)\n"
    "- Select every movable part exactly once and never the fixed part\n"
    "- Plan trajectories that avoid collision with existing parts (both fixed and already assembled parts)\n"
    "- Write nothing after <|end_of_action|>";

const char* kFirstInstruction = "Select the first object to assemble and generate its assembly trajectory.";
const char* kNextInstruction = "Select the next object to assemble and generate its assembly trajectory.";

std::string part_line(const PromptPart& p) { return "<|" + p.id + "|> " + format_pose(p.pose); }

std::string part_list(const std::vector<PromptPart>& parts) {
    if (parts.empty()) return "none";
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? "\n\n" : "") + part_line(parts[i]);
    return out;
}

void add_views(Segments& out, const StateImages& views) {
    for (const auto& v : views) out.push_back(Segment::of_image(v));
}

std::string generation_prompt(bool think) {
    return think ? "<|im_start|>assistant\n" : "<|im_start|>assistant\n<think>\n\n</think>\n\n";
}

}  // namespace

std::string cot_system_message(bool images) {
    std::string s = kIntro;
    s += images ? "Inputs:\n\n"
                  "1. Complete assembly design (Reference Image, first turn)\n"
                  "2. Multi-view images of the current state (initial disassembled state first, then after every turn)\n"
                  "3. Initial 6-DoF pose of each part with its object ID (<|Part_ID|>) ([x, y, z, rx, ry, rz])\n"
                  "4. One part is fixed as the base; all others are assembled onto it.\n\n"
                : "Inputs:\n\n"
                  "1. 6-DoF pose of each part with its object ID (<|Part_ID|>) ([x, y, z, rx, ry, rz]): the initial "
                  "poses first, then the current poses after every turn\n"
                  "2. One part is fixed as the base; all others are assembled onto it.\n\n";
    return s + kCoordinates + kFormat;
}

Segments cot_first_user(const PromptPart& fixed, const std::vector<PromptPart>& movable,
                        const std::shared_ptr<const RgbImage>& reference, const StateImages* initial) {
    Segments out;
    if (reference) {
        out.push_back(Segment::of_text("Reference Image: "));
        out.push_back(Segment::of_image(reference));
        out.push_back(Segment::of_text("\n\n"));
    }
    if (initial) {
        out.push_back(Segment::of_text("Images of initial disassembled state: "));
        add_views(out, *initial);
        out.push_back(Segment::of_text("\n\n"));
    }
    out.push_back(Segment::of_text("Object initial 6-DoF pose:\n\nFixed object: " + part_line(fixed) +
                                   "\n\nMoveable object:\n\n" + part_list(movable) + "\n\n" + kFirstInstruction));
    return join_text(out);
}

Segments cot_next_user(const CotState& state, const StateImages* views) {
    Segments out;
    if (views) {
        out.push_back(Segment::of_text("Images of current assembled state: "));
        add_views(out, *views);
        out.push_back(Segment::of_text(std::string("\n\n") + kNextInstruction));
        return out;
    }
    out.push_back(Segment::of_text("Current 6-DoF pose:\n\nFixed object: " + part_line(state.fixed) +
                                   "\n\nAssembled object:\n\n" + part_list(state.assembled) +
                                   "\n\nMoveable object:\n\n" + part_list(state.remaining) + "\n\n" + kNextInstruction));
    return out;
}

Segments cot_first_input(const std::string& system, const Segments& user, bool think) {
    Segments out{Segment::of_text("<|im_start|>system\n" + system + "<|im_end|>\n<|im_start|>user\n")};
    out.insert(out.end(), user.begin(), user.end());
    out.push_back(Segment::of_text("<|im_end|>\n" + generation_prompt(think)));
    return join_text(out);
}

Segments cot_next_input(const Segments& user, bool close_assistant, bool think) {
    Segments out{Segment::of_text(std::string(close_assistant ? "<|im_end|>" : "") + "\n<|im_start|>user\n")};
    out.insert(out.end(), user.begin(), user.end());
    out.push_back(Segment::of_text("<|im_end|>\n" + generation_prompt(think)));
    return join_text(out);
}

}  // namespace cadmate::model
