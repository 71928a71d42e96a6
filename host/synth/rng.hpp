// Self-contained, portable random numbers for `cadmate synth`.
// std::uniform_*_distribution are implementation-defined (libstdc++ and libc++ give
// different numbers for the same engine), so every draw here is spelled out:
// xoshiro256** (Blackman & Vigna) seeded through splitmix64, doubles from the top 53 bits,
// integers by rejection (no modulo bias). Same seed -> same numbers on every platform.
//
// Seed derivation (docs/synth.md): the stream for (seed, index, stream) starts from
//   k = mix(mix(mix(seed) ^ index) ^ stream)      mix = splitmix64 finaliser
// and the four xoshiro words are the next four splitmix64 outputs from state k.
// Each assembly draws from its own streams, so assembly i does not depend on `count`.
#pragma once

#include "core/rng.hpp"

namespace cadmate::synth {

using cadmate::mix64;
using cadmate::Rng;

// Stream ids: one per consumer so changing how one stage draws leaves the others alone.
enum : uint64_t { kStreamPlan = 1, kStreamPlacement = 2, kStreamIds = 3 };

}  // namespace cadmate::synth
