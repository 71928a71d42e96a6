// Turning rollouts or pose lines into per-assembly candidate poses for `cadmate eval`.
#include "metrics/eval_inputs.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>

#include <optional>

#include "execute/execute.hpp"

namespace cadmate {
namespace {

// The dataset position of `id`, or the error line naming why there is none.
std::optional<size_t> resolve(const Dataset& ds, const std::string& id, size_t line, std::string& error) {
    if (const auto it = ds.index.find(id); it != ds.index.end()) return it->second;
    const auto f = ds.failed.find(id);
    error = f != ds.failed.end() ? fmt::format("line {}: assembly {} failed to load: {}", line, id, f->second)
                                 : fmt::format("line {}: unknown assembly {}", line, id);
    return std::nullopt;
}

struct Resolved {
    std::optional<size_t> assembly;
    EvalCandidate candidate;
    std::string error;
};

EvalInputs gather(const Dataset& ds, std::vector<Resolved>& resolved) {
    EvalInputs in;
    in.per_assembly.resize(ds.assemblies.size());
    for (auto& r : resolved) {
        if (r.assembly) in.per_assembly[*r.assembly].push_back(std::move(r.candidate));
        else in.bad_lines.push_back({r.candidate.line, std::move(r.error)});
    }
    return in;
}

}  // namespace

EvalInputs inputs_from_rollouts(const Dataset& ds, const std::vector<RolloutRecord>& records) {
    std::vector<Resolved> resolved(records.size());
    tbb::parallel_for(size_t(0), records.size(), [&](size_t i) {
        const RolloutRecord& rec = records[i];
        Resolved& r = resolved[i];
        r.candidate.line = rec.line;
        if (!rec.error.empty()) {
            r.error = rec.error;
            return;
        }
        r.assembly = resolve(ds, rec.assembly, rec.line, r.error);
        if (!r.assembly) return;
        Execution ex = execute_rollout(ds.assemblies[*r.assembly], parse_record(rec));
        r.candidate.poses = std::move(ex.final_poses);
        r.candidate.notes = std::move(ex.errors);
    });
    return gather(ds, resolved);
}

EvalInputs inputs_from_poses(const Dataset& ds, const std::vector<PoseRecord>& records) {
    std::vector<Resolved> resolved(records.size());
    for (size_t i = 0; i < records.size(); ++i) {
        const PoseRecord& rec = records[i];
        Resolved& r = resolved[i];
        r.candidate.line = rec.line;
        if (!rec.error.empty()) {
            r.error = rec.error;
            continue;
        }
        r.assembly = resolve(ds, rec.assembly, rec.line, r.error);
        if (!r.assembly) continue;
        const Assembly& a = ds.assemblies[*r.assembly];
        std::vector<char> given(a.parts.size(), 0);
        r.candidate.poses.resize(a.parts.size());
        for (const auto& [id, pose] : rec.poses) {
            const int p = a.part_index(id);
            if (p < 0) {
                r.error = fmt::format("line {}: poses.{}: not a part of assembly {}", rec.line, id, a.id);
                r.assembly.reset();
                break;
            }
            r.candidate.poses[size_t(p)] = pose;
            given[size_t(p)] = 1;
        }
        if (!r.assembly) continue;
        const int base = a.base_index();
        for (size_t p = 0; p < a.parts.size(); ++p) {
            if (given[p]) continue;
            if (int(p) == base) {
                r.candidate.poses[p] = a.parts[p].final_pose;
            } else {
                r.candidate.poses[p] = a.parts[p].initial_pose;
                r.candidate.notes.push_back(fmt::format("{}: no pose given; left at its initial pose", a.parts[p].id));
            }
        }
    }
    return gather(ds, resolved);
}

}  // namespace cadmate
