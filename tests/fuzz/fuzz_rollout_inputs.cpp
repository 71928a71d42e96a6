// libFuzzer target for the two ways rollouts reach the scorer (SPEC 9, docs/serve.md): an
// even first byte makes the rest a rollouts JSONL stream for `cadmate reward`, an odd one a
// POST /get_reward body for `cadmate serve` (at most 64 items). Both are scored against the
// embedded default's assemblies (collisions off: the sweep reads meshes, not text) and
// written as the commands write them. A bad line or body is an answer (an error record, a
// 400 reason); anything else - an exception escaping, a sanitizer report, a score outside
// what SPEC 6 allows, an output that does not say what it scored - is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "data/embedded_default.hpp"
#include "parse/rollout_reader.hpp"
#include "report/rewards_writer.hpp"
#include "score/batch.hpp"
#include "serve/request_shapes.hpp"
#include "serve/reward_response.hpp"

namespace {

using namespace cadmate;

const Dataset& dataset() {
    static const Dataset d = make_embedded_default().dataset;
    return d;
}

BatchOptions options() {
    BatchOptions o;
    o.threads = 1;
    return o;
}

bool in_unit(double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; }

// SPEC 6 on a scored rollout: every term in [0, 1], R their weighted sum, one part record
// per movable part of the assembly, `passed` only with every part within the thresholds.
void check_score(const RolloutRecord& rec, const RolloutResult& res, const RewardConfig& c) {
    if (!res.ok) {
        if (res.error.empty()) std::abort();
        return;
    }
    const RolloutScore& s = res.score;
    if (!in_unit(s.spatial) || !in_unit(s.collision_free) || !in_unit(s.format)) std::abort();
    const double r = c.w_spatial * s.spatial + c.w_collision * s.collision_free + c.w_format * s.format;
    if (!std::isfinite(s.reward) || std::abs(s.reward - r) > 1e-12) std::abort();
    const Assembly* a = dataset().find(rec.assembly);
    if (a == nullptr) std::abort();  // scored against an assembly the dataset lacks
    if (s.parts.size() != a->movable_count()) std::abort();
    bool all_within = true;
    for (const PartScore& p : s.parts) {
        if (!std::isfinite(p.dt) || !std::isfinite(p.dr) || p.dt < 0 || p.dr < 0) std::abort();
        if (!in_unit(p.R_t) || !in_unit(p.R_r)) std::abort();
        if (p.collided) std::abort();  // collisions are off: nothing was swept
        all_within = all_within && p.dt <= c.pass_dt && p.dr <= c.pass_dr;
    }
    if (s.passed && !all_within) std::abort();
}

// The output line of one record as `cadmate reward` writes it: dumped (invalid UTF-8
// replaced, as the writer does), parsed back, and a bad record's reward is null.
void check_line(const RolloutRecord& rec, const RolloutResult& res, const CollisionSettings& c) {
    const std::string text =
        reward_line(rec, res, c).dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    const nlohmann::json back = nlohmann::json::parse(text);
    if (back.at("collisions") != "off") std::abort();
    if (res.ok != !back.at("reward").is_null()) std::abort();
    if (back.at("line").get<size_t>() != rec.line) std::abort();
}

void fuzz_jsonl(std::string_view body) {
    std::istringstream in{std::string(body)};
    const std::vector<RolloutRecord> records = read_rollouts(in, "<fuzz>");
    const BatchOptions o = options();
    const std::vector<RolloutResult> results = score_batch(dataset(), records, o);
    if (results.size() != records.size()) std::abort();
    for (size_t i = 0; i < records.size(); ++i) {
        if (!records[i].error.empty() && results[i].ok) std::abort();  // a bad line was scored
        check_score(records[i], results[i], o.config);
        if (!std::isfinite(results[i].advantage)) std::abort();
        check_line(records[i], results[i], o.collisions);
        // The batch scorer and the per-record scorer (the server's) agree bit for bit.
        const RolloutResult one = score_record(dataset(), records[i], o);
        if (one.ok != results[i].ok || (one.ok && one.score.reward != results[i].score.reward)) std::abort();
    }
}

void fuzz_request(std::string_view body) {
    constexpr size_t kMaxItems = 64;
    const serve::RequestParse parsed = serve::parse_reward_request(body, kMaxItems);
    if (!parsed.ok) {
        if (parsed.reason.empty() || parsed.kind.empty()) std::abort();
        return;
    }
    const serve::RewardRequest& request = parsed.request;
    if (request.records.size() > kMaxItems) std::abort();
    if (!serve::unknown_assembly_reason(request, dataset()).empty()) return;  // a 400, as the server answers
    const BatchOptions o = options();
    std::vector<RolloutResult> results = score_batch(dataset(), request.records, o);
    for (size_t i = 0; i < results.size(); ++i) {
        if (request.records[i].line != i + 1) std::abort();
        if (!request.records[i].error.empty()) {
            if (results[i].ok) std::abort();
            return;  // the server answers 400 naming the item
        }
        check_score(request.records[i], results[i], o.config);
    }
    for (const RolloutResult& r : results)
        if (!r.ok) return;
    serve::request_advantages(request, results, o.config);
    const nlohmann::ordered_json j = serve::reward_response(request, results, o.collisions);
    const std::string text = j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    const nlohmann::json back = nlohmann::json::parse(text);
    if (back.at("rewards").size() != results.size()) std::abort();
    for (size_t i = 0; i < results.size(); ++i)
        if (back.at("rewards")[i].get<double>() != results[i].score.reward || !std::isfinite(results[i].advantage))
            std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
    if (data[0] % 2 == 0) fuzz_jsonl(body);
    else fuzz_request(body);
    return 0;
}
