// The reward-parameter flags shared by `reward` and the later subcommands that score:
// --config FILE then individual overrides (SPEC 6: weights, taus, std and rotation convention).
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "score/reward_config.hpp"

namespace cadmate::cli {

struct RewardFlags {
    std::string config_file;
    std::optional<double> w_spatial, w_collision, w_format, tau_t, tau_r;
    std::string rotation, std_convention;
    // Config file (if any), then the flags given.
    RewardConfig resolve() const;
};

void add_reward_flags(CLI::App& app, RewardFlags& flags);

}  // namespace cadmate::cli
