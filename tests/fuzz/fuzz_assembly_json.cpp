// libFuzzer target for assembly.json (SPEC 2): parse, then validate (meshes are not read:
// the mesh readers have their own target, fuzz_mesh_io). A DataError naming the file is the
// expected answer to bad input. For an assembly that validates, two independent checks:
// writing it out and reading it back gives the same JSON (the writer and the parser agree
// on every field), and its own ground truth - the order and trajectories, as plain text
// and as cot turns - executes to its final poses: passed, full format reward (SPEC 2 says
// the trajectories end at the final poses; validation is what promises it).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/assembly_json.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "data/errors.hpp"
#include "score/batch.hpp"

namespace {

using namespace cadmate;

const char* kFile = "<fuzz>/assembly.json";

void check_gt_passes(const Assembly& a) {
    if (!a.has_order) return;  // (validated: a given order lists every movable part once)
    for (const Part& p : a.parts)
        if (p.id != a.base && !p.has_trajectory) return;
    Dataset ds;
    ds.assemblies.push_back(a);
    ds.reindex();
    nlohmann::json plain = {{"assembly", a.id}, {"mode", "plain"}, {"text", gt_plain_text(a)}};
    nlohmann::json cot = {{"assembly", a.id}, {"mode", "cot"}, {"turns", gt_cot_turns(a)}};
    BatchOptions o;
    o.threads = 1;
    for (const nlohmann::json& j : {plain, cot}) {
        const RolloutRecord rec = parse_rollout_line(j.dump(), 1, "<fuzz>");
        if (!rec.error.empty()) std::abort();
        const RolloutResult res = score_record(ds, rec, o);
        if (!res.ok || !res.score.passed || res.score.format != 1.0) std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    Assembly a;
    try {
        std::string id;
        a = detail::assembly_from_json_text(text, kFile, &id);
        std::vector<std::string> warnings;
        validate_assembly(a, kFile, warnings);
    } catch (const DataError& e) {
        if (e.file() != kFile) std::abort();  // an error that does not name the file
        return 0;
    }
    const std::string once = detail::assembly_to_json(a).dump();
    std::string id2;
    const Assembly back = detail::assembly_from_json_text(once, kFile, &id2);  // must not throw
    if (detail::assembly_to_json(back).dump() != once || id2 != a.id) std::abort();
    check_gt_passes(a);
    return 0;
}
