// The CPU building blocks of the Qwen3 forward, fp32: GEMM against HF's [out, in] weights
// (Eigen blocks spread over TBB), RMSNorm as HF computes it, NeoX RoPE, SiLU.
#pragma once

#include <array>
#include <vector>

namespace cadmate::model::cpu {

// y[r, o] = sum_i x[r, i] * w[o, i] (+ bias[o]); bias may be null.
void linear(const float* x, int rows, int in, const float* w, int out, const float* bias, float* y);
// x[r, :n] = x / sqrt(mean(x^2) + eps) * weight, for `rows` rows of length n at stride `stride`.
void rms_norm(float* x, int rows, int n, int stride, const float* weight, double eps);
void rms_norm_to(const float* x, float* y, int rows, int n, const float* weight, double eps);
// HF's inv_freq: 1 / theta^(2i / d), computed in fp32 as transformers does.
std::vector<float> rope_inv_freq(int head_dim, double theta);
// Rotates heads [n_heads][head_dim] in place at `pos` (rotate_half: halves, not pairs).
void rope(float* heads, int n_heads, int head_dim, int pos, const std::vector<float>& inv_freq);
// Qwen3-VL's interleaved MRoPE: frequency i rotates by the h position when i % 3 == 1 and
// i < 3 * section[1], by the w position when i % 3 == 2 and i < 3 * section[2], else by the
// t position (transformers' apply_interleaved_mrope); then the same rotate_half as rope().
// With pos t == h == w this is rope() bit for bit.
void mrope(float* heads, int n_heads, int head_dim, const std::array<int, 3>& pos, const std::vector<float>& inv_freq,
           const std::array<int, 3>& section);
// Which of (t, h, w) frequency i of the interleaved layout follows.
int mrope_axis(int i, const std::array<int, 3>& section);
// a[i] = silu(a[i]) * b[i]
void swiglu(float* a, const float* b, std::size_t n);

}  // namespace cadmate::model::cpu
