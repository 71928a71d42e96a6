// `--device cpu|cuda|auto` (issue 5): which device runs a command. auto = cuda when this
// build has the CUDA kernels and a GPU is present, else cpu. cuda on a build or machine
// without them is an error (the command exits 1 with the reason), never a silent fallback.
#pragma once

#include <stdexcept>
#include <string>

namespace cadmate {

enum class Device { Cpu, Cuda };

struct DeviceChoice {
    Device device = Device::Cpu;
    std::string requested;  // the flag as given
    std::string detail;     // "cpu", or "cuda:0 (NVIDIA H100 80GB HBM3, 132 SMs)"
};

struct DeviceUnavailable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

bool cuda_built();      // compiled with the CUDA kernels
int cuda_gpus();        // 0 without kernels, driver or GPU
const char* device_name(Device d);  // "cpu" | "cuda"

// Throws std::invalid_argument for a flag other than cpu|cuda|auto and DeviceUnavailable
// for cuda without kernels or GPU.
DeviceChoice select_device(const std::string& flag);

}  // namespace cadmate
