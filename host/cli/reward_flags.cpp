#include "cli/reward_flags.hpp"

namespace cadmate::cli {

void add_reward_flags(CLI::App& app, RewardFlags& f) {
    app.add_option("--config", f.config_file, "Reward config JSON (see configs/reward.json)")->check(CLI::ExistingFile);
    app.add_option("--w-spatial", f.w_spatial, "Weight of R_s (default 0.5)")->check(CLI::NonNegativeNumber);
    app.add_option("--w-collision", f.w_collision, "Weight of R_p (default 0.4)")->check(CLI::NonNegativeNumber);
    app.add_option("--w-format", f.w_format, "Weight of R_f (default 0.1)")->check(CLI::NonNegativeNumber);
    app.add_option("--tau-t", f.tau_t, "tau of R_t (default 0.5)")->check(CLI::PositiveNumber);
    app.add_option("--tau-r", f.tau_r, "tau of R_r in radians (default pi/18)")->check(CLI::PositiveNumber);
    app.add_option("--rotation", f.rotation, "euler (wrapped per axis) | geodesic")
        ->check(CLI::IsMember({"euler", "geodesic"}));
    app.add_option("--std", f.std_convention, "GRPO std: unbiased (ddof=1, TRL/verl) | population")
        ->check(CLI::IsMember({"unbiased", "population"}));
}

RewardConfig RewardFlags::resolve() const {
    RewardConfig c = config_file.empty() ? RewardConfig{} : load_reward_config(config_file);
    if (w_spatial) c.w_spatial = *w_spatial;
    if (w_collision) c.w_collision = *w_collision;
    if (w_format) c.w_format = *w_format;
    if (tau_t) c.tau_t = *tau_t;
    if (tau_r) c.tau_r = *tau_r;
    if (rotation == "geodesic") c.rotation = RotationMetric::Geodesic;
    if (rotation == "euler") c.rotation = RotationMetric::EulerWrapped;
    if (std_convention == "population") c.std_convention = StdConvention::Population;
    if (std_convention == "unbiased") c.std_convention = StdConvention::Unbiased;
    return c;
}

}  // namespace cadmate::cli
