// Programmatic dependent launch (Hopper; PTX griddepcontrol), for chains of small kernels
// such as a decode step (~330 launches of a few microseconds): a kernel launched with
// launch_pdl may be scheduled while the kernel before it in the stream still runs; its
// blocks start, give the next kernel the same go-ahead (pdl_launch_dependents), do what
// does not read the previous kernel's results (e.g. prefetch constant weights) and then
// pdl_wait: it returns once the previous grid has completed and its writes are visible.
// The launch and ramp-up of each kernel so overlap the tail of the one before.
//
// Rule for every kernel launched by launch_pdl: EVERY block calls pdl_wait before it
// reads anything an earlier kernel wrote AND before it exits (a block that left early
// could let the grid complete before its predecessor, and the kernel after it would then
// wait on the wrong grid). Without the launch attribute both calls are no-ops.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

#include "kernels/common/cuda_check.cuh"

namespace cadmate::gpu {

__device__ __forceinline__ void pdl_wait() { asm volatile("griddepcontrol.wait;" ::: "memory"); }
__device__ __forceinline__ void pdl_launch_dependents() { asm volatile("griddepcontrol.launch_dependents;" ::: "memory"); }

// Whether launch_pdl sets the attribute, per host thread: a model turns it on while it
// enqueues its own kernels (PdlScope), so other callers of the same kernels launch plainly.
inline bool& pdl_flag() {
    thread_local bool on = false;
    return on;
}
struct PdlScope {
    explicit PdlScope(bool on) : before(pdl_flag()) { pdl_flag() = on; }
    ~PdlScope() { pdl_flag() = before; }
    PdlScope(const PdlScope&) = delete;
    PdlScope& operator=(const PdlScope&) = delete;
    bool before;
};

// kernel<<<grid, block, shm, s>>>(args...), with programmatic stream serialization when
// pdl_flag() is on.
template <class... P, class... A>
void launch_pdl(void (*kernel)(P...), dim3 grid, dim3 block, std::size_t shm, cudaStream_t s, A&&... args) {
    cudaLaunchAttribute attr[1];
    attr[0].id = cudaLaunchAttributeProgrammaticStreamSerialization;
    attr[0].val.programmaticStreamSerializationAllowed = 1;
    cudaLaunchConfig_t cfg = {};
    cfg.gridDim = grid;
    cfg.blockDim = block;
    cfg.dynamicSmemBytes = shm;
    cfg.stream = s;
    cfg.attrs = attr;
    cfg.numAttrs = pdl_flag() ? 1 : 0;
    CADMATE_CUDA_CHECK(cudaLaunchKernelEx(&cfg, kernel, static_cast<P>(args)...));
}

}  // namespace cadmate::gpu
