// The mean time of a GPU call for the kernel benchmarks (bench_lm_kernels, bench_lm_gemm):
// one warm-up, then `reps` calls between two events on the legacy stream. CUDA builds only.
#pragma once

#include <cuda_runtime.h>

namespace cadmate::bench {

template <class F>
double mean_gpu_ms(int reps, F&& f) {
    f();  // warm-up
    cudaEvent_t e0, e1;
    cudaEventCreate(&e0);
    cudaEventCreate(&e1);
    cudaEventRecord(e0);
    for (int i = 0; i < reps; ++i) f();
    cudaEventRecord(e1);
    cudaEventSynchronize(e1);
    float ms = 0;
    cudaEventElapsedTime(&ms, e0, e1);
    cudaEventDestroy(e0);
    cudaEventDestroy(e1);
    return static_cast<double>(ms) / reps;
}

}  // namespace cadmate::bench
