// Chunk certificates on the CPU: the proof itself is host/sweep/hd/hd_chunk_certificate.hpp
// (one source with the GPU sweep); this adds the per-thread cache of the moving part's swept
// nodes and triangles that the CPU sweep can afford.
#pragma once

#include "sweep/hd/hd_chunk_certificate.hpp"

namespace cadmate {

using hd::ChunkMotion;
using hd::chunk_motion;
using hd::kChunkShift;

// hd::surfaces_shallow_over_chunk with this thread's SweptCache (grown to X; results are the
// same without it).
bool surfaces_shallow_over_chunk(const hd::GeomView& X, const hd::GeomView& Y, const ChunkMotion& m, double eps);

// One piece of a split certificate (hd::run_chunk_walk) with the CPU engine's compile
// options: the GPU sweep's deferred pieces.
bool chunk_walk_holds(int direction, const hd::GeomView& X, const hd::GeomView& Y, const ChunkMotion& m, double eps,
                      hd::WalkEntry from);

}  // namespace cadmate
