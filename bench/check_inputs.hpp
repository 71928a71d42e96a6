// Inputs shared by the sweep check programs (sweep_dense_check, sweep_gpu_check,
// sweep_gt_check): synthetic options shaped by the environment, and a dataset's assemblies
// that carry an order and trajectories.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "data/dataset_io.hpp"
#include "synth/synth.hpp"

namespace cadmate::check {

// SEED and COUNT from the command line; CADMATE_CHECK_PARTS=MIN-MAX and
// CADMATE_CHECK_SEGMENTS=K make the assemblies smaller (the logic under test does not depend
// on mesh size). Throws std::invalid_argument on a malformed CADMATE_CHECK_PARTS.
inline SynthOptions synth_options_from_env(uint64_t seed, int count) {
    SynthOptions so;
    so.seed = seed;
    so.count = count;
    if (const char* parts = std::getenv("CADMATE_CHECK_PARTS"))
        if (std::sscanf(parts, "%d-%d", &so.min_parts, &so.max_parts) != 2)
            throw std::invalid_argument(std::string("CADMATE_CHECK_PARTS must be MIN-MAX, got '") + parts + "'");
    if (const char* seg = std::getenv("CADMATE_CHECK_SEGMENTS")) so.segments = std::atoi(seg);
    return so;
}

// The assemblies of the dataset at `dir` that have an order (and so GT trajectories).
inline std::vector<Assembly> assemblies_with_order(const std::string& dir) {
    Dataset d = load_dataset(dir);
    std::vector<Assembly> kept;
    for (auto& a : d.assemblies)
        if (a.has_order) kept.push_back(std::move(a));
    return kept;
}

}  // namespace cadmate::check
