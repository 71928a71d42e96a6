// Skipping GPU tests where they cannot run (CI has no GPU): REQUIRE_GPU() at the top of a
// test skips it with the reason. Also what the model-kernel tests share: bf16 rounding and,
// with CUDA, host values uploaded as the model's storage type.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "device/device_select.hpp"
#if CADMATE_HAVE_CUDA
#include <algorithm>
#include <cstddef>
#include <vector>

#include "kernels/common/device_buffer.hpp"
#include "kernels/model/lm_kernels.hpp"
#endif

namespace cadmate::test {

// Why a GPU test cannot run here, or empty when it can.
inline std::string gpu_unavailable() {
    if (!cuda_built()) return "built without CUDA";
    if (cuda_gpus() == 0) return "no CUDA device";
    return "";
}

// fp32 -> the nearest bf16 (ties to even), widened back: what lm_convert_from_f32 stores.
inline float bf16_round(float x) {
    std::uint32_t u;
    std::memcpy(&u, &x, 4);
    u += 0x7fffu + ((u >> 16) & 1u);
    u &= 0xffff0000u;
    std::memcpy(&x, &u, 4);
    return x;
}

#if CADMATE_HAVE_CUDA
// Host values on the device as type t (bf16 through the engine's own conversion kernel).
inline gpu::DeviceBuffer upload_typed(const std::vector<float>& v, gpu::LmType t) {
    gpu::DeviceBuffer f = gpu::DeviceBuffer::from(v);
    if (t == gpu::LmType::f32) return f;
    gpu::DeviceBuffer out(std::max<std::size_t>(v.size() * 2, 16));
    gpu::lm_convert_from_f32(f.as<float>(), out.data(), t, v.size(), nullptr);
    return out;
}
#endif

}  // namespace cadmate::test

#define REQUIRE_GPU()                                                     \
    do {                                                                  \
        const std::string why = ::cadmate::test::gpu_unavailable();       \
        if (!why.empty()) GTEST_SKIP() << why << "; skipping";            \
    } while (0)
