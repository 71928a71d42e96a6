// Error checks for CUDA runtime calls and kernel launches (.cu files only). A failure throws
// std::runtime_error naming the call, the file and the line, so a host caller reports it
// like any other engine error instead of carrying on with garbage.
#pragma once

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace cadmate::gpu {

[[noreturn]] inline void throw_cuda_error(cudaError_t e, const char* call, const char* file, int line) {
    throw std::runtime_error(std::string("CUDA error: ") + call + " at " + file + ":" + std::to_string(line) + ": " +
                             cudaGetErrorName(e) + " (" + cudaGetErrorString(e) + ")");
}

}  // namespace cadmate::gpu

#define CADMATE_CUDA_CHECK(call)                                                              \
    do {                                                                                      \
        const cudaError_t cadmate_cuda_err_ = (call);                                         \
        if (cadmate_cuda_err_ != cudaSuccess)                                                 \
            ::cadmate::gpu::throw_cuda_error(cadmate_cuda_err_, #call, __FILE__, __LINE__);   \
    } while (0)

// After a launch: configuration errors show at once, faults in the kernel at the next sync.
#define CADMATE_CUDA_CHECK_LAUNCH(name) CADMATE_CUDA_CHECK((static_cast<void>(name), cudaGetLastError()))
