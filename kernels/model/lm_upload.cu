#include "kernels/model/lm_upload.hpp"

#include <cuda_runtime.h>

#include <algorithm>

#include "kernels/common/cuda_check.cuh"

namespace cadmate::gpu {

DeviceBuffer upload_as(const std::vector<float>& v, LmType t, DeviceBuffer& staging) {
    DeviceBuffer out(std::max<std::size_t>(v.size() * lm_type_bytes(t), 16));
    if (v.empty()) return out;
    if (t == LmType::f32) {
        out.upload(v.data(), v.size() * 4);
        return out;
    }
    staging.reserve(v.size() * 4);
    staging.upload(v.data(), v.size() * 4);
    lm_convert_from_f32(staging.as<float>(), out.data(), t, v.size(), nullptr);
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    return out;
}

}  // namespace cadmate::gpu
