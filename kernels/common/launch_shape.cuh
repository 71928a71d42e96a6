// Launch helpers the row and element-wise kernels share: the engine's opaque stream handle
// (void*, so headers need no CUDA types) as a cudaStream_t, and the block count of a
// grid-stride loop over n elements (at least 1, capped where more blocks only add
// scheduling: each thread then loops).
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

namespace cadmate::gpu {

inline cudaStream_t as_stream(void* s) { return static_cast<cudaStream_t>(s); }

inline unsigned grid_for(std::size_t n, int threads) {
    const std::size_t b = (n + threads - 1) / threads;
    return static_cast<unsigned>(b < 65535 * 16 ? (b ? b : 1) : 65535 * 16);
}

}  // namespace cadmate::gpu
