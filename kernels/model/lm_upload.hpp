// fp32 host weights -> device memory of the model's storage type (LmType), as the CUDA
// Qwen3 forward and vision encoder upload them.
#pragma once

#include <vector>

#include "kernels/common/device_buffer.hpp"
#include "kernels/model/lm_kernels.hpp"

namespace cadmate::gpu {

// A new device buffer of type t holding v (of at least 16 bytes). bf16 goes through
// `staging` (an fp32 copy on the device, grown as needed) and a conversion on the default
// stream, synchronised with the device before it returns.
DeviceBuffer upload_as(const std::vector<float>& v, LmType t, DeviceBuffer& staging);

}  // namespace cadmate::gpu
