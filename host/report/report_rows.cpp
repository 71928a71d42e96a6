// Tolerant reading of rewards lines: types are checked field by field, so one odd line
// (hand-edited, from another version) costs one row, not the report.
#include "report/report_rows.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace cadmate {
namespace {

double num(const nlohmann::json& j, const char* key, std::vector<std::string>& problems) {
    auto it = j.find(key);
    if (it == j.end() || !it->is_number()) {
        problems.push_back(fmt::format("field '{}' missing or not a number", key));
        return 0.0;
    }
    return it->get<double>();
}

std::string str(const nlohmann::json& j, const char* key) {
    auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

ReportRow parse_rewards_line(const std::string& text, size_t line_no) {
    ReportRow row;
    row.line = line_no;
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
        row.errors.push_back(fmt::format("line {}: not a JSON object", line_no));
        return row;
    }
    row.assembly = str(j, "assembly");
    row.group = str(j, "group");
    if (auto it = j.find("rollout"); it != j.end() && it->is_number_integer()) row.rollout = it->get<long long>();
    if (auto it = j.find("line"); it != j.end() && it->is_number_unsigned()) row.rollout_line = it->get<size_t>();
    row.collisions = str(j, "collisions");
    if (auto it = j.find("eps"); it != j.end() && it->is_number() && it->get<double>() > 0) row.eps = it->get<double>();
    if (auto it = j.find("errors"); it != j.end() && it->is_array())
        for (const auto& e : *it)
            if (e.is_string()) row.errors.push_back(e.get<std::string>());
    auto reward = j.find("reward");
    if (reward == j.end() || !reward->is_number()) {
        const std::string err = str(j, "error");
        if (row.errors.empty()) row.errors.push_back(err.empty() ? "not scored (no reward)" : err);
        return row;
    }
    std::vector<std::string> problems;
    row.reward = reward->get<double>();
    row.spatial = num(j, "spatial", problems);
    row.collision_free = num(j, "collision_free", problems);
    row.format = num(j, "format", problems);
    row.advantage = num(j, "advantage", problems);
    if (auto it = j.find("passed"); it != j.end() && it->is_boolean()) row.passed = it->get<bool>();
    row.scored = true;
    if (auto parts = j.find("parts"); parts != j.end() && parts->is_array())
        for (const auto& p : *parts) {
            auto c = p.find("contact");
            if (c == p.end() || !c->is_object()) continue;
            auto n = [&](const char* k) { return c->contains(k) && (*c)[k].is_number() ? (*c)[k].get<double>() : 0.0; };
            row.first_contact = fmt::format("{} hit {} (action {}, s {:.2f}, depth {:.3f})", str(p, "id"), str(*c, "with"),
                                            int(n("action")) + 1, n("s"), n("depth"));
            row.contact_part = str(p, "id");
            row.contact_with = str(*c, "with");
            row.contact_action = size_t(std::max(0.0, n("action")));
            row.contact_s = n("s");
            break;  // parts are listed in the assembly's order; the first contact there
        }
    for (auto& p : problems) row.errors.push_back(fmt::format("line {}: {}", line_no, p));
    return row;
}

std::vector<ReportRow> read_rewards_rows(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the rewards file");
    std::vector<ReportRow> rows;
    std::string line;
    size_t n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        rows.push_back(parse_rewards_line(line, n));
    }
    return rows;
}

}  // namespace cadmate
