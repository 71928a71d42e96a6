// What the generator knows about an assembly beyond the dataset format: part families,
// insertion directions, pre-insertion poses, hole fits. For tests and diagnostics; the
// dataset itself is SynthDetail::assembly.
#pragma once

#include <string>
#include <vector>

#include "core/pose.hpp"
#include "synth/families.hpp"
#include "synth/synth.hpp"

namespace cadmate {

struct SynthPartInfo {
    std::string family;   // plate, bracket, frame, slat, pin, rod, tube, gear, flange
    std::string role;     // "base plate", "cover plate", "headed pin", "sleeve", ...
    Vec3 insertion = Vec3::Zero();  // world unit v: the part leaves along +v; 0 for the base
    double scale = 1.0;   // canonical (description) units -> world units
    int segments = 0;     // SynthOptions::segments-like count used for this part
    Pose pre_insertion{}; // end of the approach, start of the insertion (final for the base)
    synth::PartDescription description;  // closed-form volume data, canonical units
};

// Peg `peg` passes through hole polygon of part `hole` (indices into assembly.parts):
// n vertices, the first in direction u from the axis, edges tangent to the circle of
// radius r about the axis through `start` along `axis`, for `length` (world units).
struct SynthFit {
    int peg = -1, hole = -1;
    Vec3 start = Vec3::Zero(), axis = Vec3::UnitZ(), u = Vec3::UnitX();
    double r = 0.0;
    int n = 0;
    double length = 0.0;
};

struct SynthDetail {
    Assembly assembly;
    std::string template_name;
    std::vector<SynthPartInfo> parts;  // same indices as assembly.parts
    std::vector<SynthFit> fits;
};

// Throws std::invalid_argument naming the bad field.
void validate_synth_options(const SynthOptions& options);

SynthDetail synth_assembly_detail(const SynthOptions& options, int index);

}  // namespace cadmate
