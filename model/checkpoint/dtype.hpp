// Tensor element types of the safetensors format, and conversion of the float ones to fp32.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace cadmate::model {

enum class DType { F64, F32, F16, BF16, I64, I32, I16, I8, U8, Bool, F8E4M3, F8E5M2 };

std::optional<DType> parse_dtype(std::string_view name);
std::string_view dtype_name(DType t);
std::size_t dtype_size(DType t);
bool dtype_is_loadable(DType t);  // F32, F16, BF16: what the model path converts to fp32

float bf16_to_f32(std::uint16_t h);
float f16_to_f32(std::uint16_t h);
std::uint16_t f32_to_bf16(float f);  // round to nearest even (tests and fixtures)

// Converts n elements at src (any alignment) of a loadable dtype into dst.
void convert_to_f32(DType t, const char* src, std::size_t n, float* dst);

}  // namespace cadmate::model
