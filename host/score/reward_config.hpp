// Reward parameters of SPEC 6 (paper Sec. 4.3 defaults). Loaded from a JSON config file
// (configs/reward.json) and overridden by command-line flags.
#pragma once

#include <cmath>
#include <string>

namespace cadmate {

enum class RotationMetric { EulerWrapped, Geodesic };
enum class StdConvention { Unbiased, Population };

struct RewardConfig {
    double w_spatial = 0.5;     // lambda_s
    double w_collision = 0.4;   // lambda_c
    double w_format = 0.1;      // lambda_f
    double tau_t = 0.5;         // R_t = exp(-dt / tau_t)
    double tau_r = M_PI / 18;   // R_r = exp(-dr / tau_r)
    double pass_dt = 0.5;       // passed iff dt <= pass_dt and dr <= pass_dr for every part
    double pass_dr = M_PI / 18;
    RotationMetric rotation = RotationMetric::EulerWrapped;
    StdConvention std_convention = StdConvention::Unbiased;  // TRL / verl use ddof = 1
    double advantage_eps = 1e-6;
};

// Reads the keys of RewardConfig from a JSON file ("w_spatial", ..., "rotation":
// "euler"|"geodesic", "std": "unbiased"|"population"); unknown keys are an error naming
// the file and key. Throws DataError.
RewardConfig load_reward_config(const std::string& path, RewardConfig base = {});
// Same from JSON text (for tests and the embedded default).
RewardConfig parse_reward_config(const std::string& json_text, const std::string& name,
                                 RewardConfig base = {});

const char* rotation_metric_name(RotationMetric m);
const char* std_convention_name(StdConvention s);

}  // namespace cadmate
