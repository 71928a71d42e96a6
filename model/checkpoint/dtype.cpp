#include "model/checkpoint/dtype.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace cadmate::model {

namespace {
struct Entry {
    std::string_view name;
    DType type;
    std::size_t size;
};
constexpr Entry kTypes[] = {
    {"F64", DType::F64, 8},   {"F32", DType::F32, 4},     {"F16", DType::F16, 2},
    {"BF16", DType::BF16, 2}, {"I64", DType::I64, 8},     {"I32", DType::I32, 4},
    {"I16", DType::I16, 2},   {"I8", DType::I8, 1},       {"U8", DType::U8, 1},
    {"BOOL", DType::Bool, 1}, {"F8_E4M3", DType::F8E4M3, 1}, {"F8_E5M2", DType::F8E5M2, 1},
};
}  // namespace

std::optional<DType> parse_dtype(std::string_view name) {
    for (const auto& e : kTypes)
        if (e.name == name) return e.type;
    return std::nullopt;
}

std::string_view dtype_name(DType t) {
    for (const auto& e : kTypes)
        if (e.type == t) return e.name;
    return "?";
}

std::size_t dtype_size(DType t) {
    for (const auto& e : kTypes)
        if (e.type == t) return e.size;
    return 0;
}

bool dtype_is_loadable(DType t) { return t == DType::F32 || t == DType::F16 || t == DType::BF16; }

float bf16_to_f32(std::uint16_t h) {
    const std::uint32_t bits = static_cast<std::uint32_t>(h) << 16;
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
}

float f16_to_f32(std::uint16_t h) {
    const std::uint32_t sign = (h >> 15) & 1u, exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu;
    float v;
    if (exp == 0)
        v = std::ldexp(static_cast<float>(mant), -24);  // zero and subnormals
    else if (exp == 31)
        v = mant ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
    else
        v = std::ldexp(static_cast<float>(mant | 0x400u), static_cast<int>(exp) - 25);
    return sign ? -v : v;
}

std::uint16_t f32_to_bf16(float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    if (std::isnan(f)) return 0x7fc0;
    const std::uint32_t lsb = (bits >> 16) & 1u;
    bits += 0x7fffu + lsb;
    return static_cast<std::uint16_t>(bits >> 16);
}

void convert_to_f32(DType t, const char* src, std::size_t n, float* dst) {
    if (t == DType::F32) {
        std::memcpy(dst, src, n * 4);
        return;
    }
    for (std::size_t i = 0; i < n; ++i) {
        std::uint16_t h;
        std::memcpy(&h, src + 2 * i, 2);
        dst[i] = t == DType::BF16 ? bf16_to_f32(h) : f16_to_f32(h);
    }
}

}  // namespace cadmate::model
