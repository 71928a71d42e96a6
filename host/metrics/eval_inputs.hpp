// What `cadmate eval` scores: per assembly of the dataset, the candidate final poses of
// every input line naming it (rollouts executed as in SPEC 4, or poses given directly),
// and the lines that could not become a candidate, with the reason.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "metrics/poses_reader.hpp"
#include "parse/rollout_reader.hpp"

namespace cadmate {

struct EvalCandidate {
    size_t line = 0;                 // input line (1-based)
    std::vector<Pose> poses;         // one per part, Assembly::parts order
    std::vector<std::string> notes;  // format errors of the rollout, parts without a pose
};

struct EvalBadLine {
    size_t line = 0;
    std::string error;
};

struct EvalInputs {
    std::vector<std::vector<EvalCandidate>> per_assembly;  // parallel to Dataset::assemblies, file order
    std::vector<EvalBadLine> bad_lines;                    // in file order
};

// Rollouts: parse and execute each record (in parallel); final poses are the execution's.
EvalInputs inputs_from_rollouts(const Dataset& dataset, const std::vector<RolloutRecord>& records);

// Poses: every named part must be a part of the assembly. The base may be left out (it
// never moves: its final pose); a movable part left out stays at its initial pose, as an
// unselected part of a rollout does, with a note saying so.
EvalInputs inputs_from_poses(const Dataset& dataset, const std::vector<PoseRecord>& records);

}  // namespace cadmate
