// `cadmate eval`'s computation (SPEC 7): for every assembly with candidates, pick one
// (first line, or lowest assembly CD), compute its per-part CDs, PA and assembly CD against
// the GT, then MMD of the GT set against the set of picked predictions, and the buckets.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "metrics/eval_inputs.hpp"
#include "metrics/eval_metrics.hpp"

namespace cadmate {

// first: the assembly's first candidate line in the file. best: the candidate with the
// lowest assembly CD (ties: the earlier line), an oracle best-of-K that reads the GT, the
// way pass@k does; report it as such.
enum class Pick { First, Best };

struct EvalOptions {
    size_t points = 2048;  // samples per part
    uint64_t seed = 0;
    double tau = 0.01;     // PA threshold on a part's CD
    Pick pick = Pick::First;
    int threads = 0;       // 0 = all hardware threads
    bool prune_mmd = true;
};

struct EvalRow {
    std::string id;
    size_t assembly = 0;  // index into Dataset::assemblies
    size_t parts = 0;     // base included
    double cd = 0.0;      // assembly CD (union of parts), normalised, raw (not x1000)
    double pa = 0.0;      // in [0, 1]
    std::vector<std::pair<std::string, double>> part_cd;  // Assembly::parts order
    size_t line = 0;        // the picked candidate's input line
    size_t candidates = 0;  // lines naming this assembly
    std::vector<std::string> notes;
    double mmd_cd = 0.0;    // min over the generated set of CD(this GT, s)
    size_t mmd_match = 0;   // row index of that s
    double side = 0.0;      // the normalising side
    std::vector<Pose> poses;  // the picked candidate's poses (to write its clouds again)
};

struct EvalSkip {
    std::string id;
    std::string reason;
};

struct EvalReport {
    std::vector<EvalRow> rows;        // dataset order
    std::vector<EvalSkip> skipped;    // assemblies without a usable candidate or with bad geometry
    std::vector<EvalBadLine> bad_lines;
    std::vector<std::pair<std::string, BucketSummary>> summary;  // "all", "2-5", "6-10", "11-15"
    double mmd = 0.0;                 // summary "all" MMD (NaN without rows)
};

EvalReport evaluate(const Dataset& dataset, const EvalInputs& inputs, const EvalOptions& options);

// The normalised part clouds of a row's picked candidate and its GT, exactly those the
// metrics used (sampling is deterministic): for --points-out.
struct RowClouds {
    std::vector<Cloud> pred, gt;
};
RowClouds row_clouds(const Assembly& a, const EvalRow& row, const EvalOptions& options);

}  // namespace cadmate
