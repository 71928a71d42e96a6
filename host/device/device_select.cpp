// Device selection; see device_select.hpp.
#include "device/device_select.hpp"

#include <string>

#if CADMATE_HAVE_CUDA
#include "kernels/common/device_info.hpp"
#endif

namespace cadmate {

bool cuda_built() {
#if CADMATE_HAVE_CUDA
    return true;
#else
    return false;
#endif
}

int cuda_gpus() {
#if CADMATE_HAVE_CUDA
    return gpu::cuda_device_count();
#else
    return 0;
#endif
}

const char* device_name(Device d) { return d == Device::Cuda ? "cuda" : "cpu"; }

DeviceChoice select_device(const std::string& flag) {
    if (flag != "cpu" && flag != "cuda" && flag != "auto")
        throw std::invalid_argument("--device: expected cpu, cuda or auto, got '" + flag + "'");
    DeviceChoice c;
    c.requested = flag;
    c.detail = "cpu";
    if (flag == "cpu") return c;
    if (!cuda_built()) {
        if (flag == "cuda")
            throw DeviceUnavailable("--device cuda: this build has no CUDA kernels (configure with a CUDA toolkit, "
                                    "-DCADMATE_CUDA=ON; docs/gpu.md)");
        return c;
    }
    const int n = cuda_gpus();
    if (n == 0) {
        if (flag == "cuda") throw DeviceUnavailable("--device cuda: no CUDA device (no driver or no GPU on this machine)");
        return c;
    }
    c.device = Device::Cuda;
#if CADMATE_HAVE_CUDA
    const gpu::DeviceProps p = gpu::cuda_device_props(0);
    c.detail = "cuda:0 (" + p.name + ", " + std::to_string(p.sm_count) + " SMs)";
#endif
    return c;
}

}  // namespace cadmate
