// pass@k data filter (SPEC 6, paper Sec. 4.3): per sample (GRPO group) count how many of
// its K rollouts pass; keep samples with 1 <= c <= K - 1 (neither always nor never solved).
#pragma once

#include <istream>
#include <string>
#include <vector>

namespace cadmate {

struct GroupPass {
    std::string group;
    std::string assembly;
    size_t k = 0;        // scored rollouts in the group
    size_t passed = 0;
    size_t bad = 0;      // error lines of the group (not counted in k)
    bool keep = false;
};

// Reads a rewards JSONL (the output of `cadmate reward`); groups in first-seen order.
// Lines that are not JSON objects with "group" are reported in `errors` ("line N: ...").
std::vector<GroupPass> tally_passk(std::istream& rewards, std::vector<std::string>& errors);

}  // namespace cadmate
