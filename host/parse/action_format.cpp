#include "parse/action_format.hpp"

#include <fmt/format.h>

namespace cadmate {

std::string format_action(const Action& a) {
    // {} in fmt prints the shortest representation that round-trips exactly.
    return fmt::format("[{}, {}, {}, {}, {}, {}]", a[0], a[1], a[2], a[3], a[4], a[5]);
}

std::string format_selection(const std::string& part_id, const std::vector<Action>& actions) {
    std::string out = "Select <|" + part_id + "|> to assemble, <|begin_of_action|>";
    for (size_t i = 0; i < actions.size(); ++i) {
        if (i) out += ", ";
        out += format_action(actions[i]);
    }
    out += "<|end_of_action|>";
    return out;
}

std::string format_plain_block(const std::string& part_id, const std::vector<Action>& actions) {
    return "<trajectory>" + format_selection(part_id, actions) + "</trajectory>";
}

std::string format_cot_turn(const std::string& part_id, const std::vector<Action>& actions,
                            const std::string& description, const std::string& constraint) {
    return "<description>" + description + "</description>\n<constraint>" + constraint +
           "</constraint>\n" + format_selection(part_id, actions);
}

}  // namespace cadmate
