#include "score/passk_filter.hpp"

#include <nlohmann/json.hpp>
#include <unordered_map>

#include "score/advantages.hpp"

namespace cadmate {

std::vector<GroupPass> tally_passk(std::istream& in, std::vector<std::string>& errors) {
    std::vector<GroupPass> groups;
    std::unordered_map<std::string, size_t> index;
    std::string line;
    size_t line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.find_first_not_of(" \t\r\n") == std::string::npos) continue;
        nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded() || !j.is_object()) {
            errors.push_back("line " + std::to_string(line_no) + ": not a JSON object");
            continue;
        }
        std::string group = j.value("group", std::string());
        if (group.empty()) group = j.value("assembly", std::string());
        if (group.empty()) {
            errors.push_back("line " + std::to_string(line_no) + ": no \"group\" or \"assembly\"");
            continue;
        }
        auto [it, inserted] = index.try_emplace(group, groups.size());
        if (inserted) groups.push_back({group, j.value("assembly", std::string())});
        GroupPass& g = groups[it->second];
        const auto passed = j.find("passed");
        if (j.value("reward", nlohmann::json()).is_null() || passed == j.end() || !passed->is_boolean()) {
            ++g.bad;
            continue;
        }
        ++g.k;
        if (passed->get<bool>()) ++g.passed;
    }
    for (auto& g : groups) g.keep = passk_keep(g.passed, g.k);
    return groups;
}

}  // namespace cadmate
