#include "score/reward_config.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "data/errors.hpp"

namespace cadmate {

const char* rotation_metric_name(RotationMetric m) {
    return m == RotationMetric::Geodesic ? "geodesic" : "euler";
}
const char* std_convention_name(StdConvention s) {
    return s == StdConvention::Population ? "population" : "unbiased";
}

RewardConfig parse_reward_config(const std::string& text, const std::string& name, RewardConfig c) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number beyond double
        throw DataError(name, "", std::string("invalid JSON: ") + e.what());
    }
    if (!j.is_object()) throw DataError(name, "", "expected a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& key = it.key();
        const auto& v = it.value();
        auto number = [&](double& dst, bool positive) {
            if (!v.is_number()) throw DataError(name, key, "expected a number");
            const double x = v.get<double>();
            if (!std::isfinite(x) || (positive && x <= 0) || x < 0)
                throw DataError(name, key, positive ? "expected a finite number > 0" : "expected a finite number >= 0");
            dst = x;
        };
        if (key == "w_spatial") number(c.w_spatial, false);
        else if (key == "w_collision") number(c.w_collision, false);
        else if (key == "w_format") number(c.w_format, false);
        else if (key == "tau_t") number(c.tau_t, true);
        else if (key == "tau_r") number(c.tau_r, true);
        else if (key == "pass_dt") number(c.pass_dt, false);
        else if (key == "pass_dr") number(c.pass_dr, false);
        else if (key == "advantage_eps") number(c.advantage_eps, false);
        else if (key == "rotation") {
            const std::string s = v.is_string() ? v.get<std::string>() : "";
            if (s == "euler") c.rotation = RotationMetric::EulerWrapped;
            else if (s == "geodesic") c.rotation = RotationMetric::Geodesic;
            else throw DataError(name, key, "expected \"euler\" or \"geodesic\"");
        } else if (key == "std") {
            const std::string s = v.is_string() ? v.get<std::string>() : "";
            if (s == "unbiased") c.std_convention = StdConvention::Unbiased;
            else if (s == "population") c.std_convention = StdConvention::Population;
            else throw DataError(name, key, "expected \"unbiased\" or \"population\"");
        } else if (key == "comment" || key == "_comment") {
            continue;
        } else {
            throw DataError(name, key, "unknown key");
        }
    }
    return c;
}

RewardConfig load_reward_config(const std::string& path, RewardConfig base) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw DataError(path, "", "cannot open config file");
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_reward_config(ss.str(), path, base);
}

}  // namespace cadmate
