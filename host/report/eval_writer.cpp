// JSON report and text table of `cadmate eval`.
#include "report/eval_writer.hpp"

#include <fmt/format.h>

#include <cmath>

namespace cadmate {
namespace {

const char* pick_name(Pick p) { return p == Pick::Best ? "best" : "first"; }

nlohmann::ordered_json bucket_json(const BucketSummary& b) {
    return {{"n", b.n}, {"mmd", b.mmd}, {"cd_mean", b.cd_mean}, {"cd_median", b.cd_median}, {"pa", b.pa}};
}

std::string cell(double v, double scale) { return std::isfinite(v) ? fmt::format("{:.2f}", v * scale) : "-"; }

}  // namespace

nlohmann::ordered_json eval_report_json(const EvalReport& rep, const EvalRunInfo& info) {
    nlohmann::ordered_json j;
    j["format"] = "cadmate-eval/1";
    j["dataset"] = info.dataset;
    j["input"] = info.input;
    j["input_kind"] = info.input_kind;
    j["device"] = info.device;
    j["device_detail"] = info.device_detail;
    j["pick"] = pick_name(info.options.pick);
    j["points"] = info.options.points;
    j["seed"] = info.options.seed;
    j["tau"] = info.options.tau;
    j["normalisation"] = "(x - c) / s, c and s the centre and largest side of the GT-posed mesh vertices' box";
    nlohmann::ordered_json summary = nlohmann::ordered_json::object();
    for (const auto& [name, b] : rep.summary) summary[name] = bucket_json(b);
    j["summary"] = std::move(summary);

    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const EvalRow& r : rep.rows) {
        nlohmann::ordered_json part_cd = nlohmann::ordered_json::object();
        for (const auto& [id, cd] : r.part_cd) part_cd[id] = cd;
        nlohmann::ordered_json row;
        row["id"] = r.id;
        row["parts"] = r.parts;
        row["cd"] = r.cd;
        row["pa"] = r.pa;
        row["part_cd"] = std::move(part_cd);
        row["bucket"] = part_bucket(r.parts) ? nlohmann::ordered_json(part_bucket(r.parts)) : nlohmann::ordered_json();
        row["line"] = r.line;
        row["candidates"] = r.candidates;
        row["side"] = r.side;
        row["mmd_cd"] = r.mmd_cd;
        row["mmd_match"] = rep.rows.at(r.mmd_match).id;
        row["errors"] = r.notes;
        rows.push_back(std::move(row));
    }
    j["assemblies"] = std::move(rows);

    nlohmann::ordered_json skipped = nlohmann::ordered_json::array();
    for (const auto& s : rep.skipped) skipped.push_back({{"id", s.id}, {"reason", s.reason}});
    j["skipped"] = std::move(skipped);
    nlohmann::ordered_json bad = nlohmann::ordered_json::array();
    for (const auto& b : rep.bad_lines) bad.push_back({{"line", b.line}, {"error", b.error}});
    j["bad_lines"] = std::move(bad);
    return j;
}

void print_eval_table(std::ostream& out, const EvalReport& rep, const EvalRunInfo& info) {
    // The paper's column order: 2-5, 6-10, 11-15, then all (Table 1 has no "all"; it is ours).
    const char* order[] = {"2-5", "6-10", "11-15", "all"};
    auto find = [&](const std::string& name) -> const BucketSummary& {
        for (const auto& [n, b] : rep.summary)
            if (n == name) return b;
        static const BucketSummary none{};
        return none;
    };
    std::string title = fmt::format("cadmate eval: {} assemblies ({} skipped, {} bad lines), pick {}, {} points per part, seed {}",
                                    rep.rows.size(), rep.skipped.size(), rep.bad_lines.size(),
                                    pick_name(info.options.pick), info.options.points, info.options.seed);
    std::string h1 = fmt::format("{:<10}", ""), h2 = fmt::format("{:<10}", ""), v = fmt::format("{:<10}", "cadmate");
    std::string med = fmt::format("{:<10}", "CD median");
    for (const char* name : order) {
        const BucketSummary& b = find(name);
        const std::string label = std::string(name) == "all" ? "all" : std::string(name) + " parts";
        h1 += fmt::format(" | {:^29}", label);
        h2 += fmt::format(" | {:>5} {:>7} {:>7} {:>7}", "n", "MMD", "CD", "PA");
        v += fmt::format(" | {:>5} {:>7} {:>7} {:>7}", b.n, cell(b.mmd, 1000), cell(b.cd_mean, 1000), cell(b.pa, 100));
        med += fmt::format(" | {:>29}", cell(b.cd_median, 1000));
    }
    auto rtrim = [](std::string t) { return t.erase(t.find_last_not_of(' ') + 1); };
    out << title << "\n" << "(MMD and CD x 1000, PA in %; CD: mean over assemblies)\n"
        << rtrim(h1) << "\n" << h2 << "\n" << v << "\n" << med << "\n";
}

}  // namespace cadmate
