// Skipping GPU tests where they cannot run (CI has no GPU): REQUIRE_GPU() at the top of a
// test skips it with the reason. Also what the model-kernel tests share: seeded noise, the
// largest difference, bf16 rounding and, with CUDA, host values uploaded as the model's
// storage type.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "device/device_select.hpp"
#if CADMATE_HAVE_CUDA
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

// Seeded normal noise: the kernel twins' random inputs.
inline std::vector<float> randn(std::size_t n, unsigned seed, float scale = 1.0f) {
    std::mt19937 g(seed);
    std::normal_distribution<float> d(0.0f, scale);
    std::vector<float> v(n);
    for (auto& x : v) x = d(g);
    return v;
}

// Largest |a - b| (1e300 when the sizes differ, so a size mismatch fails any tolerance).
inline double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) return 1e300;
    double m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
    return m;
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
