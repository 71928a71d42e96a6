// The fused Chamfer kernel's host API (plain C++, no CUDA types; built only with
// CADMATE_HAVE_CUDA). One launch computes both directions of every pair of a batch:
// each block takes up to 2048 points of X in registers (16 a thread), streams Y through
// shared memory in tiles of 256, places both clouds with their poses as it loads them, and
// takes every squared distance once for X's row minimum and Y's column minimum (a warp's
// column minimum by one redux instruction). No index is output. docs/gpu.md has the design,
// the precision argument and the batch limits.
#pragma once

#include <memory>
#include <vector>

#include "kernels/chamfer/chamfer_types.hpp"

namespace cadmate::gpu {

class ChamferGpu {
public:
    ChamferGpu();
    ~ChamferGpu();
    ChamferGpu(const ChamferGpu&) = delete;
    ChamferGpu& operator=(const ChamferGpu&) = delete;

    // Uploads the batch description; the clouds' points must be device pointers that stay
    // valid until the results are read. Throws std::invalid_argument for an empty cloud, an
    // index out of range or a cloud whose transforms run past the list.
    void set(const std::vector<ChamferCloud>& clouds, const std::vector<PlaceTransform>& transforms,
             const std::vector<ChamferPair>& pairs);
    // The minima by Hopper's three-input DPX minimum (default) or by two-input ones: the
    // same results bit for bit; the switch is for bench_chamfer_gpu's A/B in one run.
    void set_dpx_minima(bool on);
    // Enqueues the kernels for the whole batch (asynchronous).
    void launch();
    // Waits and returns CD per pair (in pair order).
    std::vector<double> results();
    // Mean milliseconds per launch() over `reps` launches, timed with CUDA events (after
    // one warm-up launch).
    double time_ms(int reps);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// One-shot convenience: set, launch, results.
std::vector<double> chamfer_batch_gpu(const std::vector<ChamferCloud>& clouds,
                                      const std::vector<PlaceTransform>& transforms,
                                      const std::vector<ChamferPair>& pairs);

}  // namespace cadmate::gpu
