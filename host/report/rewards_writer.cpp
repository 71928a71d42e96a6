#include "report/rewards_writer.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <string>

namespace cadmate {

static void put_collisions(nlohmann::ordered_json& j, const CollisionSettings& c) {
    // SPEC 9: "on" with eps and step, or "off" - a score without sweeps is never mistaken
    // for a collision-free one.
    if (c.on) {
        j["collisions"] = "on";
        j["eps"] = c.eps;
        j["step"] = c.step;
        j["collide_with"] = c.collide_with;
    } else {
        j["collisions"] = "off";
    }
}

nlohmann::ordered_json reward_line(const RolloutRecord& rec, const RolloutResult& res, const CollisionSettings& c) {
    nlohmann::ordered_json j;
    j["assembly"] = rec.assembly;
    j["group"] = rec.group.empty() ? rec.assembly : rec.group;
    j["rollout"] = rec.rollout;
    j["line"] = rec.line;
    if (!res.ok) {
        j["reward"] = nullptr;
        j["error"] = res.error;
        j["errors"] = nlohmann::ordered_json::array({res.error});
        put_collisions(j, c);
        return j;
    }
    const RolloutScore& s = res.score;
    j["mode"] = rec.mode == ResponseMode::Cot ? "cot" : "plain";
    j["reward"] = s.reward;
    j["spatial"] = s.spatial;
    j["collision_free"] = s.collision_free;
    j["format"] = s.format;
    j["advantage"] = res.advantage;
    j["passed"] = s.passed;
    j["errors"] = res.errors;
    nlohmann::ordered_json parts = nlohmann::ordered_json::array();
    for (const PartScore& p : s.parts) {
        nlohmann::ordered_json pj = {{"id", p.id}, {"dt", p.dt}, {"dr", p.dr}, {"R_t", p.R_t}, {"R_r", p.R_r},
                             {"executed", p.executed}, {"collided", p.collided}};
        if (p.contact)
            pj["contact"] = {{"action", p.contact->action}, {"s", p.contact->s}, {"with", p.contact->with},
                             {"depth", p.contact->depth}};
        parts.push_back(std::move(pj));
    }
    j["parts"] = std::move(parts);
    put_collisions(j, c);
    for (auto it = rec.passthrough.begin(); it != rec.passthrough.end(); ++it) j[it.key()] = it.value();
    return j;
}

void write_rewards(std::ostream& out, const std::vector<RolloutRecord>& records,
                   const std::vector<RolloutResult>& results, const CollisionSettings& c) {
    // Serialise in parallel chunks, write in order.
    constexpr size_t kChunk = 4096;
    std::vector<std::string> text((records.size() + kChunk - 1) / kChunk);
    tbb::parallel_for(size_t(0), text.size(), [&](size_t chunk) {
        const size_t end = std::min(records.size(), (chunk + 1) * kChunk);
        for (size_t i = chunk * kChunk; i < end; ++i) {
            text[chunk] += reward_line(records[i], results[i], c)
                               .dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
            text[chunk] += '\n';
        }
    });
    for (const auto& t : text) out << t;
}

}  // namespace cadmate
