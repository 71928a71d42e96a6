// CUDA device queries; see device_info.hpp.
#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_info.hpp"

namespace cadmate::gpu {

int cuda_device_count() noexcept {
    int n = 0;
    const cudaError_t e = cudaGetDeviceCount(&n);
    if (e != cudaSuccess) {
        (void)cudaGetLastError();  // clear the sticky "no driver" error for later calls
        return 0;
    }
    return n;
}

DeviceProps cuda_device_props(int index) {
    cudaDeviceProp p{};
    CADMATE_CUDA_CHECK(cudaGetDeviceProperties(&p, index));
    DeviceProps out;
    out.name = p.name;
    out.sm_count = p.multiProcessorCount;
    // CUDA 13 dropped cudaDeviceProp::clockRate; the attribute is the same number (kHz).
    CADMATE_CUDA_CHECK(cudaDeviceGetAttribute(&out.clock_khz, cudaDevAttrClockRate, index));
    out.major = p.major;
    out.minor = p.minor;
    out.global_mem = p.totalGlobalMem;
    return out;
}

double fp32_peak_flops(const DeviceProps& p) { return double(p.sm_count) * 128.0 * 2.0 * double(p.clock_khz) * 1e3; }

}  // namespace cadmate::gpu
