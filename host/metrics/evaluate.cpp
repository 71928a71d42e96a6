// The dataset-level evaluation: per assembly in parallel (each independent and written to
// its own slot, so the thread count changes nothing), then MMD over all rows.
#include "metrics/evaluate.hpp"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <memory>
#include <optional>
#include <stdexcept>

namespace cadmate {
namespace {

std::vector<CloudIndex> indexed(std::vector<Cloud> clouds) {
    std::vector<CloudIndex> out;
    out.reserve(clouds.size());
    for (auto& c : clouds) out.emplace_back(std::move(c));
    return out;
}

struct Slot {
    std::optional<EvalRow> row;
    std::string skip;                     // why not, when !row and there were candidates
    std::optional<CloudIndex> gt_union, pred_union;
};

void evaluate_assembly(const Assembly& a, const std::vector<EvalCandidate>& cands, const EvalOptions& opt, Slot& slot) {
    const AssemblySamples samples = sample_assembly(a, opt.points, opt.seed);
    const std::vector<Cloud> gt_parts = place_parts_gt(samples, a);
    CloudIndex gt_union(union_of_parts(gt_parts));

    // Pick. For `best`, each candidate's CD is bounded by the best so far: a worse one stops
    // early, and a finite value is the exact CD.
    size_t picked = 0;
    std::optional<CloudIndex> pred_union;
    double best = kNoBound;
    for (size_t k = 0; k < cands.size(); ++k) {
        CloudIndex u(union_of_parts(place_parts(samples, cands[k].poses)));
        const double cd = chamfer_distance_bounded(u, gt_union, best);
        if (!pred_union || cd < best) {
            best = cd;
            picked = k;
            pred_union.emplace(std::move(u));
        }
        if (opt.pick == Pick::First) break;
    }
    const EvalCandidate& c = cands[picked];

    EvalRow row;
    row.id = a.id;
    row.parts = a.parts.size();
    row.cd = best;
    row.line = c.line;
    row.candidates = cands.size();
    row.notes = c.notes;
    row.side = samples.norm.side;
    row.poses = c.poses;
    const std::vector<double> part_cd =
        part_chamfer(indexed(gt_parts), indexed(place_parts(samples, c.poses)));
    for (size_t p = 0; p < a.parts.size(); ++p) row.part_cd.emplace_back(a.parts[p].id, part_cd[p]);
    row.pa = part_accuracy(part_cd, opt.tau);
    slot.row = std::move(row);
    slot.gt_union.emplace(std::move(gt_union));
    slot.pred_union = std::move(pred_union);
}

}  // namespace

EvalReport evaluate(const Dataset& ds, const EvalInputs& in, const EvalOptions& opt) {
    if (opt.points == 0) throw std::invalid_argument("eval: --points must be at least 1");
    if (in.per_assembly.size() != ds.assemblies.size())
        throw std::invalid_argument("eval: inputs do not match the dataset");
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(opt.threads));

    std::vector<Slot> slots(ds.assemblies.size());
    tbb::parallel_for(size_t(0), ds.assemblies.size(), [&](size_t i) {
        if (in.per_assembly[i].empty()) return;
        try {
            evaluate_assembly(ds.assemblies[i], in.per_assembly[i], opt, slots[i]);
        } catch (const std::exception& e) {
            slots[i] = Slot{};
            slots[i].skip = e.what();
        }
    });

    EvalReport rep;
    rep.bad_lines = in.bad_lines;
    std::vector<CloudIndex> gt, gen;
    for (size_t i = 0; i < slots.size(); ++i) {
        Slot& s = slots[i];
        if (s.row) {
            s.row->assembly = i;
            rep.rows.push_back(std::move(*s.row));
            gt.push_back(std::move(*s.gt_union));
            gen.push_back(std::move(*s.pred_union));
        } else {
            rep.skipped.push_back({ds.assemblies[i].id, in.per_assembly[i].empty() ? "no candidate line" : s.skip});
        }
    }
    for (const auto& [id, err] : ds.failed) rep.skipped.push_back({id, "failed to load: " + err});

    if (!rep.rows.empty()) {
        MmdOptions mo;
        mo.prune = opt.prune_mmd;
        mo.paired = true;
        const auto matches = mmd_matches(gt, gen, mo);
        for (size_t r = 0; r < rep.rows.size(); ++r) {
            rep.rows[r].mmd_cd = matches[r].cd;
            rep.rows[r].mmd_match = matches[r].index;
        }
    }
    std::vector<RowMetrics> m;
    for (const auto& r : rep.rows) m.push_back({r.parts, r.cd, r.pa, r.mmd_cd});
    rep.summary = summarise_buckets(m);
    rep.mmd = rep.summary.front().second.mmd;
    return rep;
}

RowClouds row_clouds(const Assembly& a, const EvalRow& row, const EvalOptions& opt) {
    const AssemblySamples samples = sample_assembly(a, opt.points, opt.seed);
    return {place_parts(samples, row.poses), place_parts_gt(samples, a)};
}

}  // namespace cadmate
