// What CUDA devices this process can use, for host code (no CUDA types). Safe on a machine
// without a driver or GPU: the count is 0 there, never a crash or an exception.
#pragma once

#include <cstddef>
#include <string>

namespace cadmate::gpu {

// Number of usable CUDA devices; 0 when there is no driver, no GPU or the runtime fails.
int cuda_device_count() noexcept;

struct DeviceProps {
    std::string name;
    int sm_count = 0;         // streaming multiprocessors
    int clock_khz = 0;        // SM clock the runtime reports (its maximum / boost clock)
    int major = 0, minor = 0; // compute capability
    size_t global_mem = 0;    // bytes
};

// Properties of device `index` (throws std::runtime_error when it does not exist).
DeviceProps cuda_device_props(int index = 0);

// FP32 ceiling in flop/s: SMs x 128 FP32 lanes x 2 flops per FMA lane-cycle x clock (Hopper).
double fp32_peak_flops(const DeviceProps& p);

}  // namespace cadmate::gpu
