// The embedded default of `cadmate reward` with no inputs (issue 2): a small built-in
// synthetic dataset plus rollouts drawn around its ground truth - exact, noisy, malformed,
// missing parts, bad lines - so a new user sees every output field move.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "parse/rollout_reader.hpp"

namespace cadmate {

struct EmbeddedDefault {
    Dataset dataset;
    std::vector<std::string> lines;       // the rollouts JSONL, one string per line
    std::vector<RolloutRecord> rollouts;  // `lines` parsed by the regular reader
};

// Deterministic: the same bytes on every run.
EmbeddedDefault make_embedded_default();

// Rollouts JSONL lines around the GT of every assembly (needs order and trajectories), in
// blocks of eight kinds: exact plain, exact cot, small noise, large noise, a bad number,
// a missing part, cot with a broken turn and a base selection, plain with chatter and a
// duplicate selection. `per_assembly` is rounded up to a multiple of 8. An assembly with no
// movable part (an empty assembly order: nothing to roll out) gets no lines.
std::vector<std::string> rollouts_around_gt(const Dataset& dataset, size_t per_assembly, uint64_t seed);

// The GT rollout of an assembly in the given mode: its order and trajectories, as text.
// cot: one turn per part; plain: one block per part. Requires has_order and trajectories.
std::string gt_plain_text(const Assembly& a);
std::vector<std::string> gt_cot_turns(const Assembly& a);

}  // namespace cadmate
