// The CPU building blocks of the Qwen3 forward, fp32: GEMM against HF's [out, in] weights
// (Eigen blocks spread over TBB), RMSNorm as HF computes it, NeoX RoPE, SiLU.
#pragma once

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
// a[i] = silu(a[i]) * b[i]
void swiglu(float* a, const float* b, std::size_t n);

}  // namespace cadmate::model::cpu
