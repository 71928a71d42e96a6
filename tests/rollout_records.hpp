// Rollout lines (e.g. rollouts_around_gt's) parsed into records, line numbers from 1: the
// batch sweep tests execute them with execute_for_sweeps (sweep/sweep_rollout.hpp).
#pragma once

#include <string>
#include <vector>

#include "parse/rollout_reader.hpp"

namespace cadmate::test {

inline std::vector<RolloutRecord> records_of(const std::vector<std::string>& lines) {
    std::vector<RolloutRecord> out;
    for (size_t i = 0; i < lines.size(); ++i) out.push_back(parse_rollout_line(lines[i], i + 1, "<test>"));
    return out;
}

}  // namespace cadmate::test
