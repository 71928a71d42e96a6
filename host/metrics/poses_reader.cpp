// Reading the poses JSONL; errors say "<file>: line <n>: <field>: <what is wrong>".
#include "metrics/poses_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "data/errors.hpp"

namespace cadmate {

PoseRecord parse_pose_line(std::string_view line, size_t line_no, const std::string& source) {
    PoseRecord r;
    r.line = line_no;
    auto fail = [&](const std::string& field, const std::string& msg) {
        r.error = fmt::format("{}: line {}{}{}: {}", source, line_no, field.empty() ? "" : ": ", field, msg);
        r.poses.clear();
        return r;
    };
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(line.begin(), line.end());
    } catch (const nlohmann::json::exception& e) {
        return fail("", std::string("malformed JSON: ") + e.what());
    }
    if (!j.is_object()) return fail("", "expected a JSON object");
    auto a = j.find("assembly");
    if (a == j.end()) return fail("assembly", "missing");
    if (!a->is_string() || a->get_ref<const std::string&>().empty()) return fail("assembly", "expected a non-empty string");
    r.assembly = a->get<std::string>();

    auto p = j.find("poses");
    if (p == j.end()) return fail("poses", "missing");
    if (!p->is_object()) return fail("poses", "expected an object {\"Part_n\": [6 numbers], ...}");
    for (auto it = p->begin(); it != p->end(); ++it) {
        const std::string field = "poses." + it.key();
        const auto& v = it.value();
        if (!v.is_array()) return fail(field, "expected a list of 6 numbers [tx, ty, tz, rx, ry, rz]");
        if (v.size() != 6) return fail(field, fmt::format("expected 6 numbers, got {}", v.size()));
        Pose pose{};
        for (size_t k = 0; k < 6; ++k) {
            if (!v[k].is_number()) return fail(fmt::format("{}[{}]", field, k), "expected a number");
            pose[k] = v[k].get<double>();
            if (!std::isfinite(pose[k]) || std::fabs(pose[k]) > kMaxPoseComponent)
                return fail(fmt::format("{}[{}]", field, k), fmt::format("{} is out of range (|x| <= {:g})", pose[k], kMaxPoseComponent));
        }
        r.poses.emplace_back(it.key(), pose);
    }
    return r;
}

std::vector<PoseRecord> read_poses(std::istream& in, const std::string& source) {
    std::vector<PoseRecord> out;
    std::string line;
    size_t no = 0;
    while (std::getline(in, line)) {
        ++no;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find_first_not_of(" \t") == std::string::npos) continue;
        out.push_back(parse_pose_line(line, no, source));
    }
    return out;
}

std::vector<PoseRecord> read_poses_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw DataError(path, "", "cannot open the poses file");
    return read_poses(in, path);
}

}  // namespace cadmate
