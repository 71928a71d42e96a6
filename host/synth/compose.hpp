// Assembly templates of `cadmate synth`: which parts, where (in a z-up template frame,
// before the whole-assembly rotation and normalisation), which way each one goes in, and
// a ground-truth order that is valid by construction: sliding any part out along its
// direction v from its final pose meets neither the base nor a part earlier in the order
// (SPEC 5 placed-set semantics). Each template says why in its own comment.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "synth/families.hpp"
#include "synth/rng.hpp"

namespace cadmate::synth {

struct PlannedPart {
    PartSpec spec;
    std::string role;                          // "base plate", "pin", "cover", ...
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // canonical -> template (exact, det +1)
    V3 T = V3::Zero();
    V3 v = V3::Zero();                         // disassembly direction (template), 0 for base
};

// A peg (pin, rod, shaft; the base rod of rod_sleeves too) passing through hole
// `hole_index` of part `hole_part` (indices into Plan::parts and BuiltPart::holes).
struct PlannedFit {
    int peg = -1, hole_part = -1, hole_index = -1;
};

struct Plan {
    std::string template_name;
    std::vector<PlannedPart> parts;
    int base = 0;
    std::vector<int> order;  // movable parts, ground-truth assembly order
    std::vector<PlannedFit> fits;
};

// The templates, by name.
const std::vector<std::string>& template_names();

// A plan with exactly n_parts parts (2..15, base included) from template `which`
// (index into template_names()).
Plan plan_template(int which, Rng& rng, int n_parts);

}  // namespace cadmate::synth
