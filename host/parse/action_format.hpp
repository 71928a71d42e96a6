// The inverse of the parser: writes trajectories in the action language (SPEC 3), for
// GT rollouts, the embedded default and prompts. Numbers are printed in their shortest round-trip form so the
// parser reads back exactly the same doubles.
#pragma once

#include <string>
#include <vector>

#include "core/pose.hpp"

namespace cadmate {

// "Select <|Part_3|> to assemble, <|begin_of_action|>[a, b, c, d, e, f], [...]<|end_of_action|>"
std::string format_selection(const std::string& part_id, const std::vector<Action>& actions);
// "<trajectory>SELECTION</trajectory>"
std::string format_plain_block(const std::string& part_id, const std::vector<Action>& actions);
// "<description>D</description>\n<constraint>C</constraint>\nSELECTION"
std::string format_cot_turn(const std::string& part_id, const std::vector<Action>& actions,
                            const std::string& description, const std::string& constraint);
// "[a, b, c, d, e, f]", shortest round-trip numbers.
std::string format_action(const Action& a);

}  // namespace cadmate
