#include "data/manifest.hpp"

#include <nlohmann/json.hpp>

#include "data/errors.hpp"

namespace cadmate::detail {

std::vector<ManifestEntry> parse_manifest(const std::string& text, const std::string& file,
                                          std::map<std::string, std::string>& failed) {
    std::vector<ManifestEntry> entries;
    std::map<std::string, size_t> first_line;
    size_t pos = 0, line_no = 0;
    while (pos < text.size()) {
        size_t nl = text.find('\n', pos);
        if (nl == std::string::npos) nl = text.size();
        std::string line = text.substr(pos, nl - pos);
        pos = nl + 1;
        ++line_no;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines are fine
        const std::string key = "manifest.jsonl:" + std::to_string(line_no);
        const std::string where = "line " + std::to_string(line_no);
        auto bad = [&](const std::string& msg) { failed[key] = DataError(file, where, msg).what(); };
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(line);
        } catch (const nlohmann::json::exception& e) {
            bad(std::string("invalid JSON: ") + e.what());
            continue;
        }
        if (!j.is_object()) {
            bad("expected an object {\"id\": ..., \"path\": ...}");
            continue;
        }
        const auto id = j.find("id");
        const auto path = j.find("path");
        if (id == j.end() || !id->is_string() || id->get<std::string>().empty()) {
            bad("\"id\" must be a non-empty string");
            continue;
        }
        if (path == j.end() || !path->is_string() || path->get<std::string>().empty()) {
            bad("\"path\" must be a non-empty string");
            continue;
        }
        ManifestEntry e{id->get<std::string>(), path->get<std::string>(), line_no};
        if (const auto [it, fresh] = first_line.emplace(e.id, line_no); !fresh) {
            bad("duplicate id \"" + e.id + "\" (first listed on line " + std::to_string(it->second) + ")");
            continue;
        }
        entries.push_back(std::move(e));
    }
    return entries;
}

}  // namespace cadmate::detail
