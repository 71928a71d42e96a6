#include "data/embedded_default.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/rng.hpp"
#include "parse/action_format.hpp"
#include "synth/synth.hpp"

namespace cadmate {
namespace {

struct Move {
    std::string part;
    std::vector<Action> actions;
};

std::vector<Move> gt_moves(const Assembly& a) {
    std::vector<Move> moves;
    for (const auto& id : a.order) moves.push_back({id, a.parts[a.part_index(id)].trajectory});
    return moves;
}

std::string plain_text(const std::vector<Move>& moves) {
    std::string out;
    for (const auto& m : moves) out += format_plain_block(m.part, m.actions) + "\n";
    return out;
}

std::string describe(const Move& m) {
    return fmt::format("Part <|{}|> moves along its insertion axis into the sub-assembly.", m.part);
}

std::vector<std::string> cot_turns(const std::vector<Move>& moves) {
    std::vector<std::string> turns;
    for (const auto& m : moves)
        turns.push_back(format_cot_turn(m.part, m.actions, describe(m),
                                        "Its faces and holes match the placed parts, so it fits there."));
    return turns;
}

std::vector<Move> jitter(std::vector<Move> moves, Rng& rng, double sigma_t, double sigma_r) {
    for (auto& m : moves)
        for (auto& a : m.actions) {
            for (int k = 0; k < 3; ++k) a[k] += sigma_t * rng.normal();
            for (int k = 3; k < 6; ++k) a[k] += sigma_r * rng.normal();
        }
    return moves;
}

std::string line(const std::string& assembly, int rollout, const char* mode, const nlohmann::json& body) {
    nlohmann::json j = {{"assembly", assembly}, {"group", assembly}, {"rollout", rollout}, {"mode", mode}};
    j.update(body);
    return j.dump();
}

}  // namespace

std::string gt_plain_text(const Assembly& a) { return plain_text(gt_moves(a)); }
std::vector<std::string> gt_cot_turns(const Assembly& a) { return cot_turns(gt_moves(a)); }

std::vector<std::string> rollouts_around_gt(const Dataset& dataset, size_t per_assembly, uint64_t seed) {
    Rng rng(seed ^ 0x5eedULL);
    std::vector<std::string> lines;
    for (const Assembly& a : dataset.assemblies) {
        // Every kind below edits the GT's text or its first or last move.
        if (a.order.empty()) continue;
        for (size_t rep = 0; rep * 8 < per_assembly; ++rep) {
            const auto gt = gt_moves(a);
            int k = int(rep * 8);
            // 0, 1: the ground truth in both modes -> reward 1, passed.
            lines.push_back(line(a.id, k++, "plain", {{"text", plain_text(gt)}}));
            lines.push_back(line(a.id, k++, "cot", {{"turns", cot_turns(gt)}}));
            // 2: small noise -> passes with R_s a little below 1; 3: large noise -> fails.
            lines.push_back(line(a.id, k++, "plain", {{"text", plain_text(jitter(gt, rng, 0.05, 0.01))}}));
            lines.push_back(line(a.id, k++, "plain", {{"text", plain_text(jitter(gt, rng, 0.8, 0.2))}}));
            // 4: a bad number in the last block -> that part stays at its initial pose.
            {
                std::string text = plain_text(gt);
                const size_t at = text.rfind("[");
                text.replace(at, 1, "[1.2.3, ");
                lines.push_back(line(a.id, k++, "plain", {{"text", text}}));
            }
            // 5: the last part is never selected (missing block).
            {
                auto moves = gt;
                moves.pop_back();
                lines.push_back(line(a.id, k++, "plain", {{"text", plain_text(moves)}}));
            }
            // 6: cot with a missing description in the first turn and an extra turn selecting the base.
            {
                auto turns = cot_turns(gt);
                turns.front() = format_selection(gt.front().part, gt.front().actions);
                turns.push_back(format_cot_turn(a.base, {Action{0, 0, 1, 0, 0, 0}}, "The base.", "None."));
                lines.push_back(line(a.id, k++, "cot", {{"turns", turns}}));
            }
            // 7: plain with chatter around the blocks and the first part selected twice.
            {
                auto moves = gt;
                moves.push_back(moves.front());
                lines.push_back(line(a.id, k++, "plain", {{"text", "Sure! Here is the plan:\n" + plain_text(moves)}}));
            }
        }
    }
    return lines;
}

EmbeddedDefault make_embedded_default() {
    EmbeddedDefault d;
    SynthOptions so;
    so.seed = 20261214;
    so.count = 6;
    so.min_parts = 2;
    so.max_parts = 7;
    so.segments = 24;
    d.dataset.root = "<embedded>";
    d.dataset.assemblies = synth_dataset(so);
    d.dataset.reindex();

    d.lines = rollouts_around_gt(d.dataset, 8, so.seed);
    // Bad lines: scored as errors, the rest of the batch goes on.
    d.lines.push_back(R"({"assembly": "no-such-assembly", "rollout": 0, "mode": "plain", "text": ""})");
    d.lines.push_back(R"({"assembly": ")" + d.dataset.assemblies.front().id + R"(", "mode": "plain", "text": )");

    for (size_t i = 0; i < d.lines.size(); ++i)
        d.rollouts.push_back(parse_rollout_line(d.lines[i], i + 1, "<embedded>"));
    return d;
}

}  // namespace cadmate
