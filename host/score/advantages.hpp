// GRPO group advantages and the pass@k data filter (SPEC 6).
#pragma once

#include <string>
#include <vector>

#include "score/reward_config.hpp"

namespace cadmate {

// A_j = (R_j - mean) / (std + eps) over one group; std unbiased (ddof = 1, TRL/verl) or
// population per the config. A group of one gets 0.
std::vector<double> group_advantages(const std::vector<double>& rewards, const RewardConfig& config);

// Advantages for a batch: rollouts with equal `groups[i]` form one group. Entries with
// valid[i] == false (bad lines) are left out of every group and get 0.
std::vector<double> batch_advantages(const std::vector<std::string>& groups, const std::vector<double>& rewards,
                                     const std::vector<char>& valid, const RewardConfig& config);

// pass@k filter: keep a sample whose K rollouts pass c times with 1 <= c <= K - 1.
bool passk_keep(size_t passed, size_t k);

}  // namespace cadmate
