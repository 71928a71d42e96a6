// Rewards JSONL of SPEC 9: one line per rollout, in input order.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <vector>

#include "parse/rollout_reader.hpp"
#include "score/batch.hpp"

namespace cadmate {

// The JSON object of one output line. Bad lines keep their ids (where readable), carry
// `error`, and have "reward": null so they can never be mistaken for a score.
nlohmann::ordered_json reward_line(const RolloutRecord& record, const RolloutResult& result, const CollisionSettings& c);

void write_rewards(std::ostream& out, const std::vector<RolloutRecord>& records,
                   const std::vector<RolloutResult>& results, const CollisionSettings& c);

}  // namespace cadmate
