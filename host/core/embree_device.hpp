// The process's one Embree device, and where its builds run.
//
// Why not rtcNewDevice("threads=1"): Embree's TBB scheduler turns a thread count into a
// tbb::global_control(max_allowed_parallelism, N) that holds for the whole process while the
// device lives, so with N = 1 every parallel loop of the engine after the first BVH build ran
// on one thread (a batch's sweeps, a server's later requests). The device takes no count, and
// each build runs in a task arena of one thread instead: single-threaded as before (same
// trees, the same on every run) without capping anything else.
#pragma once

#include <embree3/rtcore.h>

#include <functional>

namespace cadmate {

// Created on first use (thread-safe); never released. Throws std::runtime_error when Embree
// cannot make one.
RTCDevice embree_device();

// Runs f (an Embree build or commit) on the calling thread alone.
void embree_single_threaded(const std::function<void()>& f);

}  // namespace cadmate
