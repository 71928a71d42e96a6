// Output of `cadmate eval` (issue 4 scope 3): the JSON report, raw values (CD and MMD not
// scaled, PA in [0, 1]),
//   {"summary": {"all"|"2-5"|"6-10"|"11-15": {"n", "mmd", "cd_mean", "cd_median", "pa"}},
//    "assemblies": [{"id", "parts", "cd", "pa", "part_cd": {"Part_0": ...}, ...}], ...}
// and the paper's Table 1 layout as text (CD and MMD x 1000, PA in %).
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "metrics/evaluate.hpp"

namespace cadmate {

// What the report says about its own run, echoed at the top of the JSON.
struct EvalRunInfo {
    std::string dataset, input, input_kind;  // input_kind: "rollouts" | "poses"
    std::string device = "cpu";              // which device computed the metrics: "cpu" | "cuda"
    std::string device_detail = "cpu";       // e.g. "cuda:0 (NVIDIA H100 80GB HBM3, 132 SMs)"
    EvalOptions options;
};

// Empty buckets have null statistics (nlohmann writes NaN as null).
nlohmann::ordered_json eval_report_json(const EvalReport& report, const EvalRunInfo& info);

// Table 1 layout: one column group per bucket (2-5, 6-10, 11-15, all) with n, MMD, CD, PA,
// then the CD medians; "-" where a bucket is empty.
void print_eval_table(std::ostream& out, const EvalReport& report, const EvalRunInfo& info);

}  // namespace cadmate
