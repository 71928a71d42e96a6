// The scoring flags shared by `reward` and `serve` (collisions, eps, step, collide-with,
// sweep, device, threads and the reward parameters) and the engine set-up they select, so
// both commands score with exactly the same options and sweep functions.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "cli/reward_flags.hpp"
#include "device/device_select.hpp"
#include "score/batch.hpp"
#include "sweep/sweep_rollout.hpp"

namespace cadmate::cli {

struct ScoringFlags {
    std::string collisions = "off";
    std::string collide_with = "placed";
    std::string device = "auto";
    std::string sweep = "skip";
    std::string move_reuse = "on";
    double eps = 0.01;
    double step = -1;  // default: eps
    int threads = 0;
    RewardFlags reward;
};

void add_scoring_flags(CLI::App& app, ScoringFlags& flags);

// What score_batch needs: the options and, with collisions on, the sweep function over a
// geometry cache owned here (so keep this alive while scoring). Logs the choices.
struct Scoring {
    DeviceChoice device;
    BatchOptions options;
    std::unique_ptr<GeometryCache> cache = std::make_unique<GeometryCache>();
    std::unique_ptr<SweepTotals> totals = std::make_unique<SweepTotals>();
};

// Throws when --device cannot be honoured (DeviceUnavailable, naming the flag) and DataError
// for a bad --config file.
Scoring make_scoring(const ScoringFlags& flags);

}  // namespace cadmate::cli
