// `cadmate synth`: procedural CAD-like assemblies (SPEC 2, issue 2 scope 4).
// Deterministic: assembly i of a given seed is the same bytes on every machine and run,
// whatever `count` is (each assembly draws from its own RNG stream seeded by (seed, i)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "data/assembly.hpp"

namespace cadmate {

struct SynthOptions {
    uint64_t seed = 0;
    int count = 16;
    int min_parts = 2;        // parts per assembly, base included (2..15)
    int max_parts = 15;
    int segments = 32;        // tessellation of cylinders (>= 8)
    size_t triangle_budget = 0;  // 0 = unlimited; else segments are reduced so an assembly fits
    std::string mesh_ext = "obj";  // mesh files written as parts/Part_<n>.<ext>
    // > 0: choose each part's segment count so the part has about this many triangles
    // (overrides `segments`; triangle_budget still caps). Parts without curved features
    // (frames, hole-less plates) stay below it. See docs/synth.md.
    size_t part_triangles = 0;
};

// Assembly `index` (id "synth-<seed>-<index, 6 digits>") with meshes in memory.
Assembly synth_assembly(const SynthOptions& options, int index);
std::vector<Assembly> synth_dataset(const SynthOptions& options);

}  // namespace cadmate
