// `cadmate eval --device cuda`: the same computation as evaluate() (evaluate.hpp) with every
// Chamfer distance on the GPU through the fused kernel (kernels/chamfer/): the assembly CD
// of the candidates, the picked candidate's per-part CDs (hence PA) and MMD over the whole
// picked set (all |rows| x |rows| pairs, brute force; no pruning is needed). Surface samples
// are drawn on the host (surface_sampling, the same points as the CPU path) and uploaded
// once per assembly into a bounded LRU cache (device/device_cache.hpp) that outlives the
// call, so a later batch over the same assemblies uploads nothing.
//
// Results match evaluate() within ~1e-6 relative (docs/gpu.md: same float clouds, float
// distances within a few ulps, double sums); a pick or MMD match between two candidates
// closer than that may differ. Built without CUDA, evaluate_gpu throws DeviceUnavailable.
#pragma once

#include <cstddef>
#include <string>

#include "data/assembly.hpp"
#include "device/device_cache.hpp"
#include "metrics/eval_inputs.hpp"
#include "metrics/evaluate.hpp"

namespace cadmate {

// One assembly's part-local samples on the device (defined in evaluate_gpu.cpp).
struct DeviceSamples;
using SampleCache = DeviceCache<DeviceSamples>;

// The default bound of the sample cache (`--gpu-cache-mb`): 1 GiB holds the samples of
// ~2,000 ten-part assemblies at 2048 points a part (24 bytes a point).
constexpr size_t kDefaultGpuCacheMb = 1024;

struct GpuEvalStats {
    size_t assemblies_uploaded = 0, cache_hits = 0;
    size_t bytes_uploaded = 0;
    size_t pairs = 0;  // Chamfer pairs computed on the GPU
    double upload_s = 0.0, chamfer_s = 0.0, mmd_s = 0.0;
};

EvalReport evaluate_gpu(const Dataset& dataset, const EvalInputs& inputs, const EvalOptions& options,
                        SampleCache& cache, GpuEvalStats* stats = nullptr);

}  // namespace cadmate
