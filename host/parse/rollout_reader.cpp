#include "parse/rollout_reader.hpp"

#include <fmt/format.h>

#include <oneapi/tbb/parallel_for.h>

#include <fstream>
#include <unordered_map>

#include "data/errors.hpp"

namespace cadmate {
namespace {

std::string at(const std::string& source, size_t line_no, const std::string& field) {
    return fmt::format("{}: line {}{}{}", source, line_no, field.empty() ? "" : ": ", field);
}

// An index every JSON reader holds exactly (2^53: a double's integers), so the output echoes
// what came in: a larger one would wrap (unsigned above 2^63) or overflow the next default.
bool rollout_index_ok(const nlohmann::json& v) {
    constexpr long long kMax = 1LL << 53;
    if (v.is_number_unsigned()) return v.get<unsigned long long>() <= static_cast<unsigned long long>(kMax);
    if (!v.is_number_integer()) return false;
    const long long x = v.get<long long>();
    return x >= -kMax && x <= kMax;
}

}  // namespace

RolloutRecord parse_rollout_line(std::string_view line, size_t line_no, const std::string& source) {
    RolloutRecord r;
    r.line = line_no;
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(line.begin(), line.end());
    } catch (const nlohmann::json::exception& e) {
        r.error = at(source, line_no, "") + ": malformed JSON: " + e.what();
        return r;
    }
    if (!j.is_object()) {
        r.error = at(source, line_no, "") + ": expected a JSON object";
        return r;
    }
    auto fail = [&](const std::string& field, const std::string& msg) {
        r.error = at(source, line_no, field) + ": " + msg;
        return r;
    };
    // Keep the ids even when a later field is bad, so the error line can name them.
    if (auto it = j.find("assembly"); it != j.end() && it->is_string()) r.assembly = it->get<std::string>();
    if (auto it = j.find("group"); it != j.end() && it->is_string()) r.group = it->get<std::string>();
    if (auto it = j.find("rollout"); it != j.end() && rollout_index_ok(*it)) {
        r.rollout = it->get<long long>();
        r.has_rollout = true;
    }

    auto a = j.find("assembly");
    if (a == j.end()) return fail("assembly", "missing");
    if (!a->is_string() || a->get_ref<const std::string&>().empty()) return fail("assembly", "expected a non-empty string");
    if (auto g = j.find("group"); g != j.end() && !g->is_string()) return fail("group", "expected a string");
    if (r.group.empty()) r.group = r.assembly;
    if (auto ro = j.find("rollout"); ro != j.end() && !rollout_index_ok(*ro))
        return fail("rollout", "expected an integer within +-2^53");

    auto turns = j.find("turns");
    auto text = j.find("text");
    if (turns != j.end() && text != j.end()) return fail("turns", "give either \"turns\" or \"text\", not both");
    if (turns == j.end() && text == j.end()) return fail("turns", "missing: give \"turns\" (list of strings) or \"text\"");
    if (turns != j.end()) {
        if (!turns->is_array()) return fail("turns", "expected a list of strings");
        for (size_t i = 0; i < turns->size(); ++i) {
            if (!(*turns)[i].is_string()) return fail(fmt::format("turns[{}]", i), "expected a string");
            r.turns.push_back((*turns)[i].get<std::string>());
        }
        r.has_turns = true;
    } else {
        if (!text->is_string()) return fail("text", "expected a string");
        r.text = text->get<std::string>();
    }

    // Default mode follows the shape: a list of turns is a cot conversation, one text is plain.
    r.mode = r.has_turns ? ResponseMode::Cot : ResponseMode::Plain;
    if (auto m = j.find("mode"); m != j.end()) {
        const std::string s = m->is_string() ? m->get<std::string>() : "";
        if (s == "cot") r.mode = ResponseMode::Cot;
        else if (s == "plain") r.mode = ResponseMode::Plain;
        else return fail("mode", "expected \"cot\" or \"plain\"");
    }
    for (const char* key : {"token_ids", "logprobs"})
        if (auto it = j.find(key); it != j.end()) r.passthrough[key] = *it;
    return r;
}

std::vector<RolloutRecord> read_rollouts(std::istream& in, const std::string& source) {
    // Read sequentially, parse in parallel: JSON decoding dominates end-to-end scoring.
    std::vector<std::string> lines;
    std::vector<size_t> numbers;
    std::string line;
    size_t line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.find_first_not_of(" \t\r\n") == std::string::npos) continue;
        lines.push_back(std::move(line));
        numbers.push_back(line_no);
    }
    std::vector<RolloutRecord> out(lines.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, lines.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) out[i] = parse_rollout_line(lines[i], numbers[i], source);
    });
    std::unordered_map<std::string, long long> next;
    for (auto& r : out) {
        if (!r.error.empty()) continue;
        long long& n = next[r.group];
        if (!r.has_rollout) r.rollout = n;
        n = std::max(n, r.rollout) + 1;
    }
    return out;
}

std::vector<RolloutRecord> read_rollouts_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw DataError(path, "", "cannot open rollouts file");
    return read_rollouts(in, path);
}

ParsedResponse parse_record(const RolloutRecord& r) {
    if (r.mode == ResponseMode::Cot) return r.has_turns ? parse_cot(r.turns) : parse_cot_text(r.text);
    if (!r.has_turns) return parse_plain(r.text);
    // A plain response given as a list: the pieces are one response, joined by newlines.
    std::string joined;
    for (size_t i = 0; i < r.turns.size(); ++i) {
        if (i) joined += '\n';
        joined += r.turns[i];
    }
    return parse_plain(joined);
}

}  // namespace cadmate
